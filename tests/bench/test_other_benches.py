"""Campaigns recorded elsewhere: short slow tests, records that start or end mid-cycle,
channel dropouts, one bad file among good ones, --strict."""
import json

import numpy as np
import pytest

from dampfit.bench import writers
from dampfit.bench.ingest import IngestOptions, ingest
from dampfit.bench.record import IngestError

from tests.helpers import run_cli


def test_three_cycle_slow_tests_are_evaluated(tmp_path, slow_run):
    folder = writers.write_campaign(slow_run.campaign, tmp_path / "c", "de", continuous=(
        slow_run.t, slow_run.x, slow_run.force, slow_run.temperature))
    camp = ingest([folder])
    assert [t.name for t in camp.tests] == [t.name for t in slow_run.campaign.tests]
    by = {t.name: t for t in camp.tests}
    for name in ("A25-v10", "A50-v30"):
        assert by[name].meta["cycles"] == 1
        assert "1 evaluated cycle" in by[name].quality
    # the ordinary tests keep the cycles the plan evaluates (3), the settle cycle counted
    # from the end of the ramp
    for name in ("A25-v100", "v30-f2", "fast"):
        assert by[name].meta["cycles"] == 3, name
        assert by[name].quality == []
    # the same programme as one continuous log: all five tests
    cont = ingest([folder / "continuous.csv"])
    assert [t.meta["cycles"] for t in cont.tests] == [1, 1, 3, 3, 3]
    for a, b in zip(cont.tests, camp.tests):
        assert a.nominal.frequency == pytest.approx(b.nominal.frequency, rel=1e-3)


def test_record_that_starts_and_ends_mid_cycle_keeps_its_whole_cycles(tmp_path):
    f, A = 1.0, 5e-3
    t = np.arange(0, 6.37, 0.002)  # starts at phase 0.3 rad and ends mid-cycle
    x = A * np.sin(2 * np.pi * f * t + 0.3)
    force = 2e5 * np.gradient(x, t)
    p = tmp_path / "mid.csv"
    np.savetxt(p, np.column_stack([t, x * 1e3, force]), delimiter=",", fmt="%.6f",
               header="time_s,displacement_mm,force_n", comments="")
    camp = ingest([p])
    (test,) = camp.tests
    # reversals at 0.202 + k/2 s: 6 whole cycles between the first (0.202 s) and the last
    # (6.202 s); the half cycles at the ends are lost; 1 settle cycle
    assert test.meta["cycles"] == 5
    assert test.start_s + test.evaluated[1] == pytest.approx(6.202, abs=0.003)
    assert test.nominal.frequency == pytest.approx(1.0, rel=1e-4)
    a, b = test.evaluated
    assert test.t[0] <= a and b <= test.t[-1]


def _dropout_file(path, n_bad=50, where=3000):
    t = np.arange(0, 12, 0.001)
    x = 10 * np.sin(2 * np.pi * 0.5 * t)
    force = 3000 * np.cos(2 * np.pi * 0.5 * t) + 0.1 * x
    lines = ["time_s,displacement_mm,force_n"]
    lines += [f"{a:.3f},{b:.5f},{c:.2f}" for a, b, c in zip(t, x, force)]
    for k in range(where, where + n_bad):
        lines[k + 1] = "nan,nan,nan"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_dropout_rows_cut_the_record_and_are_named(tmp_path):
    p = _dropout_file(tmp_path / "drop.csv")
    camp = ingest([p])
    assert any("lines 3002-3051" in w for w in camp.warnings)
    ev = [(t.start_s + t.evaluated[0], t.start_s + t.evaluated[1]) for t in camp.tests]
    # nothing evaluated across the dropout (2.999 .. 3.050 s), cycles on both sides are
    for a, b in ev:
        assert b <= 3.0 or a >= 3.05
    cycles = sum(t.meta["cycles"] for t in camp.tests)
    assert cycles >= 3


def test_dropout_through_the_cli(tmp_path):
    p = _dropout_file(tmp_path / "drop.csv", n_bad=5, where=7000)
    r = run_cli(["ingest", str(p), "--json", "-"])
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    doc = json.loads(r.stdout)
    assert any("lines 7002-7006" in w for w in doc["warnings"])


def test_one_bad_file_does_not_sink_the_campaign(tmp_path, slow_run):
    folder = writers.write_campaign(slow_run.campaign, tmp_path / "c", "plain")
    files = sorted(folder.glob("*.csv"))
    (folder / "zz_empty.csv").write_text("")
    broken = folder / "zz_broken.csv"
    broken.write_text("time_s,displacement_mm,force_n\n0,1,2\n0.1,abc,3\n")
    camp = ingest([*files, folder / "zz_empty.csv", broken])
    assert len(camp.tests) == len(files)
    skipped = {s["file"]: s["reason"] for s in camp.meta["skipped"]}
    assert set(skipped) == {str(folder / "zz_empty.csv"), str(broken)}
    assert "empty" in skipped[str(folder / "zz_empty.csv")]
    assert "line 3" in skipped[str(broken)]
    assert sum("skipped" in w for w in camp.warnings) == 2
    with pytest.raises(IngestError, match=r"zz_empty\.csv"):
        ingest([*files, folder / "zz_empty.csv"], IngestOptions(strict=True))
    with pytest.raises(IngestError, match="no test in any of the 2 inputs"):
        ingest([folder / "zz_empty.csv", broken])


def test_bad_file_in_a_folder_through_the_cli(tmp_path, slow_run):
    folder = writers.write_campaign(slow_run.campaign, tmp_path / "c", "plain")
    (folder / "manifest.json").unlink()
    (folder / "notes.txt").write_text("operator: the rig stopped twice\n")
    cmd = ["ingest", str(folder)]
    r = run_cli([*cmd, "--json", "-"])
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert len(doc["tests"]) == 5
    assert [s["file"] for s in doc["skipped"]] == [str(folder / "notes.txt")]
    assert any("notes.txt" in w for w in doc["warnings"])
    r = run_cli([*cmd, "--strict"])
    assert r.returncode == 2 and "notes.txt" in r.stderr and "Traceback" not in r.stderr


def test_long_record_gives_the_frequency_and_cycles_of_its_parts(tmp_path):
    """An exact 0.5 Hz sine for 600 s at 1 kHz: the same frequency as its first 100 s, and
    every whole cycle counted (a search over +-3 % of the frequency found a side lobe)."""
    t = np.arange(0, 600, 0.001)
    x = 25 * np.sin(2 * np.pi * 0.5 * t)
    force = 3000 * np.cos(2 * np.pi * 0.5 * t)
    p, q = tmp_path / "long.csv", tmp_path / "part.csv"
    body = np.column_stack([t, x, force])
    for path, rows in ((p, body), (q, body[:100_000])):
        np.savetxt(path, rows, delimiter=",", fmt=["%.3f", "%.5f", "%.2f"],
                   header="time_s,displacement_mm,force_n", comments="")
    (long,) = ingest([p]).tests
    (part,) = ingest([q]).tests
    assert long.nominal.frequency == pytest.approx(0.5, rel=1e-6)
    assert part.nominal.frequency == pytest.approx(0.5, rel=1e-5)
    # 300 cycles recorded: the first reversal at 0.5 s, the last at 599.5 s (299 cycles
    # between them), 1 settle cycle
    assert long.meta["cycles"] == 298
    assert part.meta["cycles"] == 48


