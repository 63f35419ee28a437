"""Campaigns recorded elsewhere: short slow tests, records that start or end mid-cycle,
channel dropouts, one bad file among good ones, --strict."""
import json
import subprocess
import sys

import numpy as np
import pytest

from dampfit.bench import writers, virtual
from dampfit.bench.ingest import IngestOptions, ingest
from dampfit.bench.plan import Cycle, Plan, TestSpec
from dampfit.bench.record import IngestError


def _plan_3cycle_slow():
    """Slow tests recorded for 3 cycles in all, the first a cosine ramp (what a lab does when
    a cycle takes 16 s), beside ordinary faster tests."""
    slow = dict(cycles=2, ramp_cycles=1, settle_cycles=0)
    tests = (TestSpec("A25-v10", Cycle.of(amplitude=25e-3, velocity=10e-3), **slow),
             TestSpec("A50-v30", Cycle.of(amplitude=50e-3, velocity=30e-3), **slow),
             TestSpec("A25-v100", Cycle.of(amplitude=25e-3, velocity=100e-3)),
             TestSpec("v30-f2", Cycle.of(frequency=2.0, velocity=30e-3)),
             TestSpec("fast", Cycle.of(amplitude=0.5e-3, frequency=10.0)))
    return Plan("slow3", tests, pause=2.0, sample_rate=500.0)


@pytest.fixture(scope="module")
def slow_run():
    return virtual.run_plan(_plan_3cycle_slow(), "maxwell", None, virtual.DAQ(seed=3),
                            virtual.BenchTerms(offset=40.0))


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
    r = subprocess.run([sys.executable, "-m", "dampfit", "ingest", str(p), "--json", "-"],
                       capture_output=True, text=True)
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
    camp = ingest(files + [folder / "zz_empty.csv", broken])
    assert len(camp.tests) == len(files)
    skipped = {s["file"]: s["reason"] for s in camp.meta["skipped"]}
    assert set(skipped) == {str(folder / "zz_empty.csv"), str(broken)}
    assert "empty" in skipped[str(folder / "zz_empty.csv")]
    assert "line 3" in skipped[str(broken)]
    assert sum("skipped" in w for w in camp.warnings) == 2
    with pytest.raises(IngestError, match="zz_empty.csv"):
        ingest(files + [folder / "zz_empty.csv"], IngestOptions(strict=True))
    with pytest.raises(IngestError, match="no test in any of the 2 inputs"):
        ingest([folder / "zz_empty.csv", broken])


def test_bad_file_in_a_folder_through_the_cli(tmp_path, slow_run):
    folder = writers.write_campaign(slow_run.campaign, tmp_path / "c", "plain")
    (folder / "manifest.json").unlink()
    (folder / "notes.txt").write_text("operator: the rig stopped twice\n")
    cmd = [sys.executable, "-m", "dampfit", "ingest", str(folder)]
    r = subprocess.run(cmd + ["--json", "-"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert len(doc["tests"]) == 5
    assert [s["file"] for s in doc["skipped"]] == [str(folder / "notes.txt")]
    assert any("notes.txt" in w for w in doc["warnings"])
    r = subprocess.run(cmd + ["--strict"], capture_output=True, text=True)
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


@pytest.fixture(scope="module")
def blf_log(tmp_path_factory, slow_run):
    path = tmp_path_factory.mktemp("blf") / "run.blf"
    r = slow_run
    writers.write_can_log(r.t, r.x, r.force, r.temperature, path)
    return path


def _blf_ingest(path):
    from dampfit.bench.readers.canlog import CanOptions

    return ingest([path], IngestOptions(can=CanOptions(dbc=str(writers.BENCH_DBC))))


def test_blf_with_bit_errors_keeps_every_intact_container(tmp_path, blf_log):
    good = _blf_ingest(blf_log)
    raw = bytearray(blf_log.read_bytes())
    mid = len(raw) // 2
    for i in range(mid, mid + 300, 7):  # bit errors in the middle of the file
        raw[i] ^= 0x5A
    bad = tmp_path / "bits.blf"
    bad.write_bytes(bytes(raw))
    camp = _blf_ingest(bad)
    lost = [w for w in camp.warnings if "damaged container" in w]
    assert len(lost) == 1 and "are lost" in lost[0]
    a, b = map(float, __import__("re").search(r"from ([\d.]+) s to ([\d.]+) s", lost[0]).groups())
    assert 0 < a < b and b - a < 10.0
    # the frames before and after the damage are kept: the tests outside the lost span are
    # there with the same excitation as from the intact log
    kept = [t for t in good.tests if t.start_s + t.duration < a or t.start_s > b]
    assert len(kept) >= 3
    for t in kept:
        match = [u for u in camp.tests if abs(u.start_s - t.start_s) < 0.5]
        assert match and match[0].nominal.frequency == pytest.approx(t.nominal.frequency,
                                                                     rel=1e-3)
    assert len(camp.tests) < len(good.tests) + 1


def test_blf_with_an_overwritten_header_is_read(tmp_path, blf_log):
    raw = bytearray(blf_log.read_bytes())
    raw[:144] = b"\x00" * 144
    bad = tmp_path / "head.blf"
    bad.write_bytes(bytes(raw))
    camp = _blf_ingest(bad)
    assert len(camp.tests) == len(_blf_ingest(blf_log).tests)
    assert any("header is damaged" in w for w in camp.warnings)
    r = subprocess.run([sys.executable, "-m", "dampfit", "ingest", str(bad), "--dbc",
                        str(writers.BENCH_DBC), "--json", "-"], capture_output=True, text=True)
    assert r.returncode == 0 and "Traceback" not in r.stderr


def test_lost_test_does_not_shift_the_names(tmp_path, blf_log):
    """A plan's names are matched by excitation: a test lost to damage leaves the others'
    names right, and the lost one is named."""
    from dampfit.bench.ingest import assign_names

    camp = _blf_ingest(blf_log)
    plan = _plan_3cycle_slow()
    entries = [{"name": t.name, "amplitude_mm": t.cycle.amplitude * 1e3,
                "frequency_hz": t.cycle.frequency} for t in plan.tests]
    tests = [t for i, t in enumerate(camp.tests) if i != 1]
    notes = assign_names(tests, entries, "log")
    assert [t.name for t in tests] == [t.name for i, t in enumerate(plan.tests) if i != 1]
    assert any("A50-v30" in n and "not found" in n for n in notes)


def test_pauses_of_a_continuous_can_log_are_no_tests(tmp_path):
    """A CAN log with pauses between tests (the displacement held between frames, quantised):
    the noise in a pause forms 'periodic' half-cycles of a few micrometres at a few samples
    each; with one evaluated cycle enough for a test they must still not become tests."""
    r = subprocess.run([sys.executable, "-m", "dampfit", "bench", "crh380b-4hz", "--model",
                        "maxwell", "--out", str(tmp_path / "c.blf")], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-m", "dampfit", "ingest", str(tmp_path / "c.blf"),
                        "--json", "-"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert [t["name"] for t in doc["tests"]] == [f"4hz-{v}mms" for v in (10, 20, 30, 40, 50, 60)]
    r = subprocess.run([sys.executable, "-m", "dampfit", "ingest", str(tmp_path / "c.blf")],
                       capture_output=True, text=True)
    assert r.returncode == 0 and "Traceback" not in r.stderr
