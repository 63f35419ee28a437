"""The README's first command, run as a user runs it, and the shipped demo data."""
import hashlib
import json
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def readme_demo_command() -> list[str]:
    """The demo part of the README's first command (the install part is what CI does)."""
    text = (ROOT / "README.md").read_text()
    block = text.split("```bash", 1)[1].split("```", 1)[0]
    first = next(ln for ln in block.splitlines() if ln.strip() and not ln.startswith("#"))
    cmd = shlex.split(first.split("&&")[-1])
    assert cmd[0] == "dampfit" and cmd[1] == "demo", first
    exe = shutil.which("dampfit")
    return ([exe] if exe else [sys.executable, "-m", "dampfit"]) + cmd[1:]


@pytest.mark.slow
def test_readme_demo_command_runs_and_writes_outputs(tmp_path):
    cmd = readme_demo_command()
    p = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "NRMSE" in p.stdout and "fsd_bypass" in p.stdout and "Traceback" not in p.stderr
    out = tmp_path / "dampfit-demo"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["tests"] == 17
    assert summary["found"][0] == "fsd_bypass"
    diag = json.loads((out / "diagnosis.json").read_text())
    first = diag["findings"][0]
    truth = summary["truth_hidden_from_the_diagnosis"]["params"]
    assert abs(first["params"]["t_open"]["value"] / truth["t_open"] - 1) < 0.1
    assert abs(first["params"]["force_ratio"]["value"] / truth["force_ratio"] - 1) < 0.1
    assert summary["final_nrmse"] < 0.05 < summary["base_nrmse"]
    assert summary["elapsed_s"] < 120
    # what the diagnosis changed on the vehicle: the closed-valve law of the iFSD card damps
    # hunting more than the compromise Maxwell law, and its by-pass softens the curve
    diag = json.loads((out / "diagnosis.json").read_text())
    assert "do not share one damper" not in (diag["unexplained"] or "")  # one damper: iFSD
    base, final = summary["vehicle"]["cards"]
    assert summary["vehicle"]["analysis"].startswith("linear")
    assert summary["vehicle"]["contact"].startswith("equivalent circular arcs")
    assert final["critical_speed_ms"] > base["critical_speed_ms"]
    assert final["transition_end_force_n"] < base["transition_end_force_n"]
    for f in ("maxwell_card.json", "final_card.json", "final_card.dpr", "report/report.html"):
        assert (out / f).stat().st_size > 1000, f
    card = json.loads((out / "final_card.json").read_text())
    assert card["schema"] == "dampfit-card/1" and card["model"] == "maxwell+fsd_bypass"
    if shutil.which("gcc"):
        from fmpy.validation import validate_fmu

        assert "final_card.fmu" in summary["exported"]
        assert validate_fmu(str(out / "final_card.fmu")) == []
    html = (out / "report" / "report.html").read_text()
    assert "fsd_bypass" in html and "What is wrong" in html
    # the tests carry the plan's names
    assert {w["tests"][0] for w in diag["wrong"]} <= {t["name"] for t in json.loads(
        (ROOT / "src" / "dampfit" / "datasets" / "demo" / "truth.json").read_text())["tests"]}
    # a second run without --force refuses and leaves the outputs alone
    before = (out / "final_card.json").read_bytes()
    p2 = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert p2.returncode == 2 and "exists already" in p2.stderr
    assert (out / "final_card.json").read_bytes() == before


@pytest.mark.slow
def test_shipped_demo_data_is_what_its_script_makes(tmp_path):
    sys.path.insert(0, str(ROOT / "src" / "dampfit" / "datasets" / "demo"))
    from make_demo_data import make

    truth = make(tmp_path)
    shipped = ROOT / "src" / "dampfit" / "datasets" / "demo"
    assert truth["params"] == json.loads((shipped / "truth.json").read_text())["params"]
    assert (tmp_path / "yaw-damper-full.toml").read_text() == \
        (shipped / "yaw-damper-full.toml").read_text()
    a = hashlib.sha256((tmp_path / "yaw-damper-full.blf").read_bytes()).hexdigest()
    b = hashlib.sha256((shipped / "yaw-damper-full.blf").read_bytes()).hexdigest()
    if a != b:  # another zlib may compress differently: then the frames must be equal
        import can

        fa = [(m.timestamp, m.arbitration_id, bytes(m.data))
              for m in can.LogReader(str(tmp_path / "yaw-damper-full.blf"))]
        fb = [(m.timestamp, m.arbitration_id, bytes(m.data))
              for m in can.LogReader(str(shipped / "yaw-damper-full.blf"))]
        assert fa == fb
