"""The README's first command, run as a user runs it."""
import json
import subprocess
import sys


def test_demo_runs_and_writes_outputs(tmp_path):
    out = tmp_path / "demo"
    p = subprocess.run([sys.executable, "-m", "fitting.cli", "demo", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "by-pass" in p.stdout
    summary = json.loads((out / "summary.json").read_text())
    rows = {(r["amplitude_mm"], r["velocity_mms"]): r for r in summary["rows"]}
    # seed 000: the by-pass opens in the long slow strokes, not in the short fast ones
    assert rows[(25.0, 10)]["bypass_opened"] and not rows[(2.5, 30)]["bypass_opened"]
    assert rows[(25.0, 10)]["peak_force_ifsd_n"] < 0.5 * rows[(25.0, 10)]["peak_force_standard_n"]
    assert (out / "loops.png").stat().st_size > 10_000
    # a second run without --force refuses and leaves the outputs alone
    p2 = subprocess.run([sys.executable, "-m", "fitting.cli", "demo", "--out", str(out)],
                        capture_output=True, text=True, timeout=600)
    assert p2.returncode == 2 and "exists already" in p2.stderr
