"""Readers beyond delimited text with a header: headerless ASCII (MATLAB ``save -ascii``) with
positions or a column map, MATLAB .mat (v5 and v7.3), NI TDMS, ASAM MDF4 analog channels; each
file is written here with the field's own library, read back and compared with what was
written."""
import gc
import json

import numpy as np
import pytest

from dampfit.bench import virtual
from dampfit.bench.ingest import IngestOptions, ingest, reader_for
from dampfit.bench.plan import Cycle, Plan, TestSpec
from dampfit.bench.readers.columns import Options as TextOptions
from dampfit.bench.readers.csvtext import read_text
from dampfit.bench.record import IngestError

from tests.helpers import run_cli


@pytest.fixture(scope="module")
def run():
    tests = (TestSpec("mid", Cycle.of(amplitude=5e-3, frequency=1.0), cycles=3),
             TestSpec("fast", Cycle.of(amplitude=1e-3, frequency=5.0), cycles=5))
    plan = Plan("mini", tests, pause=1.0, sample_rate=500.0)
    return virtual.run_plan(plan, "maxwell", None, virtual.DAQ(seed=1), virtual.BenchTerms())


def _reference(run):
    """The same record as a plain CSV with a header (SI-named columns): what every other
    format must reproduce."""
    return run.t, run.x, run.force


def _check_record(rec, run, atol_x=1e-9, atol_f=1e-6):
    t, x, f = _reference(run)
    assert len(rec.t) == len(t)
    np.testing.assert_allclose(rec.t, t - t[0], atol=1e-9)
    np.testing.assert_allclose(rec.channels["displacement"], x, atol=atol_x)
    np.testing.assert_allclose(rec.channels["force"], f, atol=atol_f)


# ------------------------------------------------------------------ headerless ASCII (save -ascii)
def _save_ascii(path, run):
    """What MATLAB's ``save -ascii`` writes on Windows: blank-separated %16.7e, CRLF, no
    header; columns time [s], displacement [mm], velocity [mm/s], force [N]."""
    v = np.gradient(run.x, run.t) * 1e3
    data = np.column_stack([run.t, run.x * 1e3, v, run.force])
    with open(path, "w", newline="") as fh:
        for r in data:
            fh.write("".join(f"{c:16.7e}" for c in r) + "\r\n")
    return data


def test_headerless_ascii_needs_positions_and_says_which(tmp_path, run):
    f = tmp_path / "f.txt"
    _save_ascii(f, run)
    assert open(f, "rb").read(64).count(b"e-") + open(f, "rb").read(64).count(b"e+") >= 4
    with pytest.raises(IngestError) as e:
        read_text(f)
    msg = str(e.value)
    assert "f.txt, line 1: 4 columns of numbers without a header row" in msg
    # the first rows are shown, and the flags that read this file
    assert "0.0000000e+00" in msg
    assert ("--column time=1 --column displacement=2 --column force=4 --unit displacement=mm "
            "--unit force=N") in msg
    rec = read_text(f, TextOptions(columns={"time": "1", "displacement": "2", "force": "4"},
                                   units={"displacement": "mm", "force": "N"}))[0]
    data = np.loadtxt(f)  # an independent reading of the same file
    np.testing.assert_allclose(rec.t, data[:, 0] - data[0, 0])
    np.testing.assert_allclose(rec.channels["displacement"], data[:, 1] * 1e-3)
    np.testing.assert_allclose(rec.channels["force"], data[:, 3])
    assert "velocity" not in rec.channels
    assert any("not used: column(s) 3" in n for n in rec.notes)
    with pytest.raises(IngestError, match=r"--column force=7: there is no column 7"):
        read_text(f, TextOptions(columns={"time": "1", "displacement": "2", "force": "7"}))


def test_headerless_ascii_through_the_cli(tmp_path, run):
    f = tmp_path / "f.txt"
    _save_ascii(f, run)
    cmd = ["ingest", str(f), "--json", "-"]
    bad = run_cli(cmd)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "--column time=1" in bad.stderr
    ok = run_cli([*cmd, "--column", "time=1", "--column", "displacement=2", "--column", "force=4",
                  "--column", "velocity=3", "--unit", "displacement=mm", "--unit", "force=N",
                  "--unit", "velocity=mm/s"])
    assert ok.returncode == 0, ok.stderr
    doc = json.loads(ok.stdout)
    assert [round(t["frequency_hz"], 2) for t in doc["tests"]] == [1.0, 5.0]
    assert abs(doc["tests"][0]["amplitude_mm"] - 5.0) < 0.05


@pytest.mark.parametrize("kind", ["toml", "json", "csv"])
def test_headerless_ascii_with_a_column_map_beside_it(tmp_path, run, kind):
    f = tmp_path / "f.txt"
    _save_ascii(f, run)
    side = tmp_path / f"f.txt.columns.{kind}"
    side.write_text({
        "toml": 'time = 1\ndisplacement = {column = 2, unit = "mm"}\n'
                'force = {column = 4, unit = "N"}\n',
        "json": json.dumps({"columns": {"time": 1, "displacement": {"column": 2, "unit": "mm"},
                                        "force": {"column": 4, "unit": "N"}}}),
        "csv": "channel,column,unit\ntime,1,s\ndisplacement,2,mm\nforce,4,N\n"}[kind])
    rec = read_text(f)[0]
    _check_record(rec, run, atol_x=1e-9, atol_f=1e-6 * np.abs(run.force).max())
    assert any("column map" in n for n in rec.notes)
    # a flag wins over the map: force in kN reads 1000 times larger
    rec2 = read_text(f, TextOptions(units={"force": "kN"}))[0]
    np.testing.assert_allclose(rec2.channels["force"], rec.channels["force"] * 1e3)
    # in a folder the map is not taken for data
    camp = ingest([tmp_path])
    assert len(camp) == 2 and not camp.meta["skipped"]


def test_a_bad_column_map_is_named(tmp_path, run):
    f = tmp_path / "f.txt"
    _save_ascii(f, run)
    (tmp_path / "f.txt.columns.toml").write_text("presure = 3\n")
    with pytest.raises(IngestError, match=r"f.txt.columns.toml: unknown channel 'presure'"):
        read_text(f)
    (tmp_path / "f.txt.columns.toml").write_text("force = [1, 2]\n")
    with pytest.raises(IngestError, match=r"force: the column must be a 1-based position"):
        read_text(f)


def _two_tests(camp):
    """The virtual run's two tests, found again: 5 mm at 1 Hz, 1 mm at 5 Hz."""
    got = sorted((round(t.nominal.frequency, 2), round(t.nominal.amplitude * 1e3, 1))
                 for t in camp.tests)
    assert got == [(1.0, 5.0), (5.0, 1.0)]


# ------------------------------------------------------------------------------ MATLAB .mat
def test_mat_v5_vectors_struct_fields_and_units(tmp_path, run):
    import scipy.io

    f = tmp_path / "rig.mat"
    scipy.io.savemat(f, {"time": run.t, "Weg_mm": run.x * 1e3,
                         "Kraft": {"data": run.force / 1e3, "unit": "kN"},
                         "comment": "test rig 3", "fs": 500.0})
    assert reader_for(f)[0] == "mat"
    rec, = ingest_records(f)
    _check_record(rec, run)
    assert rec.columns["force"] == "Kraft" and rec.units == {"time": "s", "displacement": "mm",
                                                             "force": "kn"}
    _two_tests(ingest([f]))


def ingest_records(f, **kw):
    from dampfit.bench.ingest import reader_for as rf
    return rf(f)[1](f, IngestOptions(text=TextOptions(**kw)))


def test_mat_v5_matrix_named_by_a_cell_of_names_or_by_position(tmp_path, run):
    import scipy.io

    data = np.column_stack([run.t, run.x * 1e3, run.force])
    f = tmp_path / "m.mat"
    scipy.io.savemat(f, {"data": data, "names": np.array(["Zeit", "Hub", "Load"], dtype=object),
                         "units": np.array(["s", "mm", "N"], dtype=object)})
    _check_record(ingest_records(f)[0], run)
    # channels in rows (4 x N) and no names: by position, and the error says how
    g = tmp_path / "plain.mat"
    scipy.io.savemat(g, {"M": data.T})
    with pytest.raises(IngestError, match=r"plain.mat, sample 1: 3 columns of numbers without a "
                       r"header row.*--column time=1 --column displacement=2 --column force=3"):
        ingest_records(g)
    rec, = ingest_records(g, columns={"time": "1", "displacement": "2", "force": "3"},
                          units={"displacement": "mm", "force": "N"})
    _check_record(rec, run)
    assert any("channels in rows" in n for n in rec.notes)
    # two structs, one record each
    h = tmp_path / "two.mat"
    half = len(run.t) // 2
    scipy.io.savemat(h, {f"test{k + 1}": {"t": run.t[s], "displacement_mm": run.x[s] * 1e3,
                                          "force_n": run.force[s]}
                         for k, s in enumerate((slice(0, half), slice(half, None)))})
    recs = ingest_records(h)
    assert [r.source.rsplit("#", 1)[1] for r in recs] == ["test1", "test2"]
    assert sum(len(r.t) for r in recs) == len(run.t)


def _write_v73(path, variables):
    """A MAT-file the way MATLAB's ``save -v7.3`` lays it out: a 512-byte user block with the
    text header, one HDF5 dataset per variable, column-major (an N x 1 vector is a (1, N)
    dataset), a MATLAB_class attribute, structs as groups, char as uint16."""
    import h5py

    with h5py.File(path, "w", userblock_size=512) as f:
        def put(parent, name, v):
            if isinstance(v, dict):
                g = parent.create_group(name)
                g.attrs["MATLAB_class"] = np.bytes_("struct")
                for k, w in v.items():
                    put(g, k, w)
            elif isinstance(v, str):
                d = parent.create_dataset(name, data=np.array([[ord(c)] for c in v], np.uint16))
                d.attrs["MATLAB_class"] = np.bytes_("char")
            else:
                a = np.atleast_2d(np.asarray(v, float))  # a row (1, N) is MATLAB's N x 1
                d = parent.create_dataset(name, data=a)
                d.attrs["MATLAB_class"] = np.bytes_("double")
        for k, v in variables.items():
            put(f, k, v)
    head = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Wed Dec 16 19:00:00 2026 " \
           b"HDF5 schema 1.00 ."
    with open(path, "r+b") as fh:
        fh.write(head.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM")


def test_mat_v73_struct_with_units(tmp_path, run):
    f = tmp_path / "rig73.mat"
    _write_v73(f, {"run1": {"time": run.t, "Weg": {"data": run.x * 1e3, "unit": "mm"},
                            "Kraft": {"values": run.force / 1e3, "units": "kN"}}})
    assert open(f, "rb").read(10) == b"MATLAB 7.3"
    rec, = ingest_records(f)
    _check_record(rec, run)
    assert "v7.3" in rec.notes[0] and rec.units["force"] == "kn"
    _two_tests(ingest([f]))


def test_bad_mat_files_are_named(tmp_path, run):
    import scipy.io

    f = tmp_path / "cut.mat"
    scipy.io.savemat(f, {"time": run.t, "force": run.force, "disp": run.x})
    f.write_bytes(f.read_bytes()[:3000])
    with pytest.raises(IngestError, match=r"cut.mat: not a readable MATLAB .mat file .*expected"):
        ingest_records(f)
    f.write_bytes(b"MATLAB")
    with pytest.raises(IngestError, match=r"cut.mat: 6 bytes: too short for a MAT-file"):
        ingest_records(f)
    g = tmp_path / "nothing.mat"
    scipy.io.savemat(g, {"pressure": run.t, "speed": run.x})
    with pytest.raises(IngestError, match=r"nothing.mat: no variable or struct with a "
                       r"displacement and a force channel .*the file holds: variables: "
                       r"pressure, speed"):
        ingest_records(g)


# ----------------------------------------------------------------------------------- TDMS
def test_tdms_groups_channels_wf_increment_and_unit_string(tmp_path, run):
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    f = tmp_path / "rig.tdms"
    dt = float(run.t[1] - run.t[0])
    wf = {"wf_increment": dt, "wf_start_offset": 0.0,
          "wf_start_time": np.datetime64("2026-03-02T09:00:00")}
    with TdmsWriter(f) as w:
        w.write_segment([
            RootObject({"operator": "x"}), GroupObject("Setup"),
            ChannelObject("Setup", "gain", np.array([1.0])),
            GroupObject("Test 1"),
            ChannelObject("Test 1", "Weg", run.x * 1e3, properties={**wf, "unit_string": "mm"}),
            ChannelObject("Test 1", "Kraft", run.force / 1e3,
                          properties={**wf, "unit_string": "kN"}),
            ChannelObject("Test 1", "Temperatur", np.full(len(run.t), 40.0),
                          properties={**wf, "unit_string": "°C"})])
    assert reader_for(f)[0] == "tdms"
    rec, = ingest_records(f)
    np.testing.assert_allclose(rec.t, np.arange(len(run.t)) * dt)  # from wf_increment
    np.testing.assert_allclose(rec.channels["displacement"], run.x, atol=1e-12)
    np.testing.assert_allclose(rec.channels["force"], run.force, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(rec.channels["temperature"], 313.15)
    assert rec.start.isoformat().startswith("2026-03-02T09:00")
    assert rec.columns["force"] == "Test 1/Kraft"
    _two_tests(ingest([f]))


def test_tdms_group_per_test_with_a_timestamp_channel(tmp_path, run):
    from nptdms import ChannelObject, GroupObject, TdmsWriter

    f = tmp_path / "seq.tdms"
    half = len(run.t) // 2
    stamps = np.datetime64("2026-03-02T09:00:00", "us") + \
        np.round(run.t * 1e6).astype("timedelta64[us]")
    with TdmsWriter(f) as w:
        for k, s in enumerate((slice(0, half), slice(half, None))):
            g = f"Test {k + 1}"
            w.write_segment([GroupObject(g), ChannelObject(g, "Time", stamps[s]),
                             ChannelObject(g, "Position", run.x[s] * 1e3,
                                           properties={"unit_string": "mm"}),
                             ChannelObject(g, "Load", run.force[s],
                                           properties={"unit_string": "N"})])
    recs = ingest_records(f)
    assert [r.source.rsplit("#", 1)[1] for r in recs] == ["Test 1", "Test 2"]
    np.testing.assert_allclose(recs[1].t, run.t[half:] - run.t[half], atol=1e-6)
    np.testing.assert_allclose(recs[1].channels["displacement"], run.x[half:], atol=1e-12)
    assert recs[0].units["time"] == "date-time"
    assert recs[1].start.isoformat().startswith("2026-03-02T09:00")


def test_bad_tdms_files_are_named(tmp_path, run):
    from nptdms import ChannelObject, GroupObject, TdmsWriter

    f = tmp_path / "cut.tdms"
    with TdmsWriter(f) as w:
        w.write_segment([GroupObject("G"), ChannelObject("G", "Weg", run.x),
                         ChannelObject("G", "Kraft", run.force)])
    f.write_bytes(f.read_bytes()[:300])
    with pytest.raises(IngestError, match=r"cut.tdms: no group with a displacement and a force "
                       r"channel .*the file holds: G: G/Weg \(the file looks truncated"):
        ingest_records(f)
    f.write_bytes(b"not a tdms file at all" * 10)
    with pytest.raises(IngestError, match=r"cut.tdms: not a readable TDMS file"):
        ingest_records(f)


# ------------------------------------------------------------------------------------ MDF4
def test_mdf4_analog_channels_with_conversion_and_two_rasters(tmp_path, run):
    from asammdf import MDF, Signal

    f = tmp_path / "rig.mf4"
    m = MDF(version="4.10")
    raw = np.round(run.force / 0.5).astype(np.int32)  # counts of 0.5 N, converted in the file
    m.append([Signal(run.x * 1e3, run.t, name="Weg", unit="mm"),
              Signal(raw, run.t, name="Kraft", unit="N", conversion={"a": 0.5, "b": 0.0})])
    slow = run.t[::10]
    m.append([Signal(20.0 + slow, slow, name="Oil temp", unit="°C")])
    m.save(f, overwrite=True)
    assert reader_for(f)[0] == "mdf"
    rec, = ingest_records(f)
    keep = run.t <= slow[-1]
    np.testing.assert_allclose(rec.channels["displacement"], run.x[keep], atol=1e-12)
    np.testing.assert_allclose(rec.channels["force"], raw[keep] * 0.5)  # the conversion applied
    np.testing.assert_allclose(rec.channels["temperature"], 293.15 + run.t[keep], atol=1e-9)
    assert any("interpolated" in n and "Oil temp" in n for n in rec.notes)
    _two_tests(ingest([f]))


# asammdf's MDF4 object that failed to open raises in its __del__ (no file attribute): the
# reader frees it at once and swallows that one error, or "Exception ignored in ..." with a
# traceback would appear in the middle of a campaign's output
@pytest.mark.filterwarnings("error::pytest.PytestUnraisableExceptionWarning")
def test_bad_mdf_files_are_named(tmp_path, run):
    from asammdf import MDF, Signal

    f = tmp_path / "cut.mf4"
    m = MDF(version="4.10")
    m.append([Signal(run.x, run.t, name="Weg", unit="m"),
              Signal(run.force, run.t, name="Kraft", unit="N")])
    m.save(f, overwrite=True)
    f.write_bytes(f.read_bytes()[:200])
    with pytest.raises(IngestError, match=r"cut.mf4: .*(not a readable MDF|no analog channel)"
                       r".*expected"):
        ingest_records(f)
    gc.collect()  # nothing is left for a later collection to complain about
    g = tmp_path / "other.mf4"
    m = MDF(version="4.10")
    m.append([Signal(run.x, run.t, name="Pressure", unit="bar")])
    m.save(g, overwrite=True)
    with pytest.raises(IngestError, match=r"other.mf4: no channel group with a displacement and "
                       r"a force channel .*Pressure"):
        ingest_records(g)
