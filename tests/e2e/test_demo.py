"""The README's first command, run as a user runs it."""
import json
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_demo_runs_and_writes_outputs(tmp_path):
    out = tmp_path / "demo"
    p = subprocess.run([sys.executable, "-m", "fitting.cli", "demo", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "NRMSE" in p.stdout and "fsd_bypass" in p.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["tests"] == 17
    diag = summary["diagnosis"]
    assert diag["findings"][0]["effect"] == "fsd_bypass"
    t_open = diag["findings"][0]["params"]["t_open"]["value"]
    assert abs(t_open / summary["truth_hidden_from_the_diagnosis"]["t_open"] - 1) < 0.1
    assert diag["final_metrics"]["nrmse"] < 0.05 < diag["base_metrics"]["nrmse"]
    assert summary["elapsed_s"] < 120
    for f in ("bench.blf", "maxwell_card.json", "final_card.json", "report/report.html"):
        assert (out / f).stat().st_size > 1000, f
    card = json.loads((out / "final_card.json").read_text())
    assert card["schema"] == "dampfit-card/1" and card["model"] == "maxwell+fsd_bypass"
    # a second run without --force refuses and leaves the outputs alone
    p2 = subprocess.run([sys.executable, "-m", "fitting.cli", "demo", "--out", str(out)],
                        capture_output=True, text=True, timeout=600)
    assert p2.returncode == 2 and "exists already" in p2.stderr
