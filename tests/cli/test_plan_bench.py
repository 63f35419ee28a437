"""dampfit plan and dampfit bench, run as a user runs them (in this process: tests/helpers.run_cli)."""
import json

import can
import pytest

from dampfit.cli.main import main

from tests.helpers import run_cli


def run(*args, cwd=None):
    r = run_cli(args, cwd=cwd)
    return r.returncode, r.stdout, r.stderr


def test_plan_preset_json(capsys):
    assert main(["plan", "ifsd-paper", "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["plan"] == "ifsd-paper" and len(doc["tests"]) == 10
    row = doc["tests"][3]
    for key in ("amplitude_mm", "frequency_hz", "velocity_mms", "cycles", "duration_s",
                "exposes"):
        assert key in row
    assert (row["amplitude_mm"], row["frequency_hz"]) == (25.0, 0.064)
    assert doc["duration_s"] == pytest.approx(sum(r["duration_s"] for r in doc["tests"]) + 9 * 5)


def test_plan_from_flags(capsys, tmp_path):
    assert main(["plan", "--amplitude", "2.5,25", "--velocity", "10,30,100", "--json",
                 str(tmp_path / "p.json")]) == 0
    doc = json.loads((tmp_path / "p.json").read_text())
    assert len(doc["tests"]) == 6
    assert {round(r["velocity_mms"]) for r in doc["tests"]} == {10, 30, 100}
    assert main(["plan", "--velocity", "30", "--frequency", "0.5,1,2,3", "--cycles", "5",
                 "--json", "-"]) == 0
    out = capsys.readouterr().out
    doc = json.loads(out[out.index("{"):])
    assert [r["cycles"] for r in doc["tests"]] == [5] * 4
    assert [r["amplitude_mm"] for r in doc["tests"]] == pytest.approx(
        [30 / (6.283185307179586 * f) for f in (0.5, 1, 2, 3)])


def test_plan_save_reload_drive(tmp_path, capsys):
    f = tmp_path / "full.toml"
    assert main(["plan", "yaw-damper-full", "--save", str(f), "--drive", str(tmp_path / "d.csv"),
                 "--profile", str(tmp_path / "d.txt"), "--segments", str(tmp_path / "s.csv")]) == 0
    first = capsys.readouterr().out
    assert main(["plan", str(f)]) == 0
    second = capsys.readouterr().out
    assert first.splitlines()[:19] == second.splitlines()[:19]
    assert (tmp_path / "d.csv").stat().st_size > 1e6
    # refuses to overwrite without --force
    code, _out, err = run("plan", "yaw-damper-full", "--save", str(f))
    assert code == 2 and "exists already" in err


def test_plan_limits_exit_code(tmp_path):
    code, out, _err = run("plan", "yaw-damper-full", "--rig", "mts-50kn", "--stroke-mm", "40",
                         "--model", "maxwell")
    assert code == 1
    assert "stroke-50mm: stroke_mm 50 mm > limit 40 mm" in out
    code, out, _err = run("plan", "yaw-damper-full", "--rig", "mts-50kn", "--model", "ifsd")
    assert code == 0 and "within the limits" in out


@pytest.mark.parametrize("args, message", [
    (["plan", "no-such-preset"], "neither a preset"),
    (["plan"], "which plan"),
    (["plan", "--amplitude", "2.5"], "exactly two"),
    (["plan", "--amplitude", "2.5", "--velocity", "x"], "comma-separated numbers"),
    (["plan", "bad.toml"], "unknown key 'speed'"),
    (["plan", "ifsd-paper", "--rig", "nope"], "unknown rig"),
    (["bench", "ifsd-paper", "--model", "nope", "--out", "c"], "unknown model"),
])
def test_plan_bad_input(tmp_path, args, message):
    (tmp_path / "bad.toml").write_text('[[test]]\nname = "a"\namplitude_mm = 1\n'
                                       'velocity_mms = 1\nspeed = 3\n')
    code, _out, err = run(*args, cwd=tmp_path)
    assert code == 2, err
    assert message in err and "Traceback" not in err
    if "bad.toml" in args:
        assert "bad.toml" in err


def test_bench_writes_campaign_and_can(tmp_path):
    code, _out, err = run("bench", "crh380b-4hz", "--model", "maxwell", "--param", "k_s=7e6",
                         "--offset", "100", "--dialect", "de", "--out", str(tmp_path / "c"))
    assert code == 0, err
    man = json.loads((tmp_path / "c" / "manifest.json").read_text())
    assert man["dialect"] == "de" and len(man["tests"]) == 6
    assert man["meta"]["truth"]["params"]["k_s"]["value"] == 7e6
    assert man["meta"]["truth"]["bench_terms"]["offset"] == 100.0
    code, _out, err = run("bench", "crh380b-4hz", "--model", "ifsd", "--out",
                         str(tmp_path / "log.blf"))
    assert code == 0, err
    n = sum(1 for _ in can.LogReader(str(tmp_path / "log.blf")))
    man = json.loads((tmp_path / "log.blf.json").read_text())
    assert n == sum(man["frames"].values())
    code, _out, err = run("bench", "crh380b-4hz", "--model", "ifsd", "--out",
                         str(tmp_path / "log.blf"))
    assert code == 2 and "exists already" in err
