"""CAN bus logs (bench/readers/canlog.py, bench/writers/canwriter.py): the virtual bench's BLF and
ASC logs read back with python-can and cantools and ingested back, lost frames and gaps, bad
logs and DBC files, damaged BLF containers and headers, pauses of a continuous log, real logs
from python-can's issues, an MF4 of CAN frames."""
import datetime as dt
import json
import re

import can
import cantools
import numpy as np
import pytest

from dampfit.bench import writers
from dampfit.bench.ingest import IngestOptions, ingest, reader_for
from dampfit.bench.readers.canlog import CanOptions
from dampfit.bench.record import IngestError

from tests.bench.plans import _plan_3cycle_slow
from tests.helpers import run_cli

DBC = str(writers.BENCH_DBC)


@pytest.fixture
def run(ingest_run):
    """The three-test maxwell run of conftest.py (made once for the session)."""
    return ingest_run


@pytest.mark.parametrize("name", ["issue_1256.asc", "issue_1299.asc", "issue_1905.blf",
                                  "test_CanMessage_V1_1.trc", "test_CanFdMessage.asc",
                                  "logfile_errorframes.asc"])
def test_real_can_logs_read_without_crash(real_data, name):
    path = real_data / "can-logs" / name
    with pytest.raises(IngestError) as exc:
        ingest([path], IngestOptions(can=CanOptions(dbc=DBC)))
    msg = str(exc.value)
    assert "no DBC signal matched" in msg and "frames" in msg and name in msg
    if name == "logfile_errorframes.asc":
        assert "3 error" in msg and "2 remote" in msg and "29-bit" in msg
    if name == "issue_1905.blf":
        assert "CAN FD" in msg


@pytest.mark.parametrize("suffix", [".blf", ".asc"])
def test_can_log_ingests_back(tmp_path, run, suffix):
    path = tmp_path / f"log{suffix}"
    writers.write_can_log(run, path,
                         writers.CanSettings(force_latency=0.002))
    camp = ingest([path], IngestOptions(can=CanOptions(dbc=DBC, shifts={"force": 0.002})))
    assert len(camp) == 3
    # the absolute start: BLF epoch stamps (UTC), ASC "Begin Triggerblock" date (naive local)
    first = dt.datetime.fromisoformat(camp.tests[0].meta["start_time"]).replace(tzinfo=None)
    assert abs((first - writers.START).total_seconds()) < 0.01
    for got, want in zip(camp.tests, run.campaign.tests):
        assert got.nominal.frequency == pytest.approx(want.nominal.frequency, rel=1e-4)
        # after removing the known latency the force lines up with the displacement
        tt = got.t + got.start_s
        k = np.round(tt * 1000).astype(int)
        np.testing.assert_allclose(got.force, run.force[k], atol=0.006)
        x = got.x + got.meta["mid_position"]
        own = k % 2 == 0  # displacement frames at 500 Hz: exact there, interpolated between
        np.testing.assert_allclose(x[own], run.x[k[own]], atol=1e-7)
        np.testing.assert_allclose(x, run.x[k], atol=2e-5)


def test_can_lost_frames_and_gaps_detected(tmp_path, run):
    path = tmp_path / "lossy.blf"
    writers.write_can_log(run, path,
                         drop=lambda m, k: m == "BENCH_DISP" and (k % 997 == 0 or
                                                                  4000 <= k < 4010))
    camp = ingest([path], IngestOptions(can=CanOptions(dbc=DBC)))
    text = " ".join(camp.warnings)
    lost = int(re.search(r"BENCH_DISP: (\d+) lost frames", text).group(1))
    n_drop = sum(1 for k in range(len(run.t) // 2 + 1) if k % 997 == 0 or 4000 <= k < 4010)
    assert lost == n_drop - 1  # the very first frame has no predecessor to miss
    assert "gap" in text and "not interpolated" in text


def test_bad_can_inputs(tmp_path, run):
    path = tmp_path / "log.blf"
    writers.write_can_log(run, path)
    cut = tmp_path / "cut.blf"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 3])
    with pytest.raises(IngestError, match=r"cut\.blf"):
        ingest([cut], IngestOptions(can=CanOptions(dbc=DBC)))
    other = tmp_path / "other.dbc"
    other.write_text('VERSION ""\nBS_:\nBU_: A\nBO_ 1 X: 8 A\n SG_ Force : 0|16@1+ (1,0) '
                     '[0|1] "N" A\n SG_ Displacement : 16|16@1+ (1,0) [0|1] "mm" A\n')
    with pytest.raises(IngestError, match="no DBC signal matched"):
        ingest([path], IngestOptions(can=CanOptions(dbc=str(other))))
    with pytest.raises(IngestError, match="has no signal 'Forse'"):
        ingest([path], IngestOptions(can=CanOptions(dbc=DBC, signals={"force": "BENCH_FORCE.Forse"})))
    with pytest.raises(IngestError, match="message 'NOPE' is not in"):
        ingest([path], IngestOptions(can=CanOptions(dbc=DBC, signals={"force": "NOPE.Force"})))


@pytest.mark.parametrize("suffix", [".blf", ".asc"])
def test_can_log_reads_back_with_python_can_and_cantools(tmp_path, virtual_run, suffix):
    run = virtual_run
    path = tmp_path / f"log{suffix}"
    settings = writers.CanSettings(force_latency=0.003)
    counts = writers.write_can_log(run, path, settings)
    db = cantools.database.load_file(str(writers.BENCH_DBC))
    streams = {m.name: [] for m in db.messages}
    counters = {m.name: [] for m in db.messages}
    t0 = None
    for msg in can.LogReader(str(path)):
        if msg.is_error_frame:
            continue
        m = db.get_message_by_frame_id(msg.arbitration_id)
        assert m.is_extended_frame == msg.is_extended_id
        sig = db.decode_message(msg.arbitration_id, msg.data)
        t0 = msg.timestamp if t0 is None else t0
        name = next(k for k in sig if k != "Counter")
        streams[m.name].append((msg.timestamp - t0, sig[name]))
        counters[m.name].append(sig["Counter"])
    assert {k: len(v) for k, v in streams.items()} == counts
    for cnt in counters.values():
        assert np.all(np.diff(cnt) % 16 == 1)
    disp = np.array(streams["BENCH_DISP"])
    idx = np.round(disp[:, 0] * 1000).astype(int)
    np.testing.assert_allclose(disp[:, 1] * 1e-3, run.x[idx], atol=0.5e-7)   # 0.1 um LSB
    frc = np.array(streams["BENCH_FORCE"])
    idx = np.round((frc[:, 0] - 0.003) * 1000).astype(int)
    np.testing.assert_allclose(frc[:, 1], run.force[idx], atol=0.006)         # 0.01 N LSB
    tmp = np.array(streams["BENCH_TEMP"])
    idx = np.round(tmp[:, 0] * 1000).astype(int)
    np.testing.assert_allclose(tmp[:, 1] + 273.15, run.temperature[idx], atol=0.006)
    # different rates
    assert counts["BENCH_FORCE"] > counts["BENCH_DISP"] > counts["BENCH_TEMP"]


@pytest.fixture(scope="module")
def blf_log(tmp_path_factory, slow_run):
    path = tmp_path_factory.mktemp("blf") / "run.blf"
    r = slow_run
    writers.write_can_log(r, path)
    return path


def _blf_ingest(path):
    from dampfit.bench.readers.canlog import CanOptions

    return ingest([path], IngestOptions(can=CanOptions(dbc=str(writers.BENCH_DBC))))


@pytest.fixture(scope="module")
def blf_camp(blf_log):
    """The intact log ingested once: what the damaged copies are compared with."""
    return _blf_ingest(blf_log)


def test_blf_with_bit_errors_keeps_every_intact_container(tmp_path, blf_log, blf_camp):
    good = blf_camp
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


def test_blf_with_an_overwritten_header_is_read(tmp_path, blf_log, blf_camp):
    raw = bytearray(blf_log.read_bytes())
    raw[:144] = b"\x00" * 144
    bad = tmp_path / "head.blf"
    bad.write_bytes(bytes(raw))
    # the damaged log read once, by the command: its JSON holds the campaign's tests and
    # warnings (camp.warnings as they are)
    r = run_cli(["ingest", str(bad), "--dbc", str(writers.BENCH_DBC), "--json", "-"])
    assert r.returncode == 0 and "Traceback" not in r.stderr
    camp = json.loads(r.stdout)
    assert len(camp["tests"]) == len(blf_camp.tests)
    assert any("header is damaged" in w for w in camp["warnings"])


def test_lost_test_does_not_shift_the_names(tmp_path, blf_camp):
    """A plan's names are matched by excitation: a test lost to damage leaves the others'
    names right, and the lost one is named."""
    import copy

    from dampfit.bench.ingest import assign_names

    camp = copy.deepcopy(blf_camp)  # assign_names renames the tests in place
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
    r = run_cli(["bench", "crh380b-4hz", "--model", "maxwell", "--out", str(tmp_path / "c.blf")])
    assert r.returncode == 0, r.stderr
    r = run_cli(["ingest", str(tmp_path / "c.blf"), "--json", "-"])
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert [t["name"] for t in doc["tests"]] == [f"4hz-{v}mms" for v in (10, 20, 30, 40, 50, 60)]
    r = run_cli(["ingest", str(tmp_path / "c.blf")])
    assert r.returncode == 0 and "Traceback" not in r.stderr


def test_mf4_of_can_frames_still_goes_to_the_can_reader(tmp_path):
    import can

    f = tmp_path / "bus.mf4"
    w = can.MF4Writer(str(f))
    for i in range(20):
        w.on_message_received(can.Message(timestamp=i * 1e-3, arbitration_id=0x110,
                                          data=bytes(8), is_extended_id=False))
    w.stop()
    assert reader_for(f)[0] == "can"
