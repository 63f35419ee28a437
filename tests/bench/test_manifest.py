"""A campaign's test matrix: manifests, the lab's file names, the lab's preprocessing.

Synthetic campaigns with a known truth (a Bingham device filtered as a lab filters before
export), the manifest's and the pattern's errors, and the real Labcontrol MR damper's own
test matrix (skipped without ../shared/real-data)."""
import json
import shutil

import numpy as np
import pytest

from dampfit import models
from dampfit.bench.ingest import IngestOptions, ingest
from dampfit.bench.manifest import NamePattern, interpret, read_manifest, split_header
from dampfit.bench.record import IngestError
from dampfit.common.labfilter import LabFilter, gradient_matrix
from tests.helpers import REAL_DATA, run_cli

FS = 1000.0


# ----------------------------------------------------------------------------- lab filters
def test_moving_average_is_the_causal_mean_and_its_response():
    rng = np.random.default_rng(0)
    y = rng.normal(size=500)
    lf = LabFilter.parse("moving_average:7")
    out = lf.apply(y, FS)
    direct = np.convolve(np.concatenate([np.full(6, y[0]), y]), np.full(7, 1 / 7), "valid")
    assert np.allclose(out, direct, atol=1e-12)
    # H(f) against the DFT of its taps
    lags, taps = lf.impulse(FS)
    f = np.array([0.0, 13.0, 100.0, 333.0])
    dft = (taps[None, :] * np.exp(-2j * np.pi * f[:, None] * lags[None, :] / FS)).sum(1)
    assert np.allclose(lf.response(f, FS), dft, atol=1e-12)
    assert "delay of 3 ms" in lf.describe(FS)


def test_butterworth_forms_are_scipy_s():
    from scipy.signal import butter, filtfilt, lfilter, lfilter_zi

    rng = np.random.default_rng(1)
    y = np.cumsum(rng.normal(size=3000))
    b, a = butter(4, 20.0, fs=FS)
    lf = LabFilter.parse("butterworth:4:20")
    assert np.allclose(lf.apply(y, FS), lfilter(b, a, y, zi=lfilter_zi(b, a) * y[0])[0])
    zp = LabFilter.parse("zero_phase_butterworth:4:20")
    assert np.allclose(zp.apply(y, FS), filtfilt(b, a, y))
    # the taps reproduce the recursion (the steady start aside)
    _lags, taps = lf.impulse(FS)
    assert abs(taps.sum() - 1) < 1e-9
    conv = np.convolve(y - y[0], taps)[:len(y)] + y[0]
    assert np.max(np.abs(conv - lf.apply(y, FS))[len(taps):]) < 1e-6 * np.ptp(y)


@pytest.mark.parametrize("text", ["moving_average:100", "butterworth:2:8",
                                  "zero_phase_butterworth:4:10"])
def test_restore_gives_the_stroke_back(text):
    t = np.arange(0, 8.0, 1 / FS)
    x = 0.01 * np.sin(2 * np.pi * 1.0 * t) + 0.002 * np.sin(2 * np.pi * 3.0 * t + 0.3)
    lf = LabFilter.parse(text)
    y = lf.apply(x, FS)
    assert np.max(np.abs(y - x)) > 5e-4          # the filter did something
    back = lf.restore(y, FS)
    inner = slice(1000, -1000)
    assert np.max(np.abs(back - x)[inner]) < 2e-3 * 0.01, text


def test_matrix_is_the_filter_on_the_same_and_on_a_decimated_grid():
    t = np.arange(0, 4.0, 1 / FS)
    F = np.sign(np.cos(2 * np.pi * t)) * 300 + 2000 * 0.01 * np.cos(2 * np.pi * t)
    lf = LabFilter.parse("moving_average:50")
    W = lf.matrix(t, FS)
    assert np.allclose(W @ F, lf.apply(F, FS), atol=1e-9)
    # on a grid of every 5th sample: the taps read off the interpolant, about 1 % of the step
    idx = np.arange(0, len(t), 5)
    Fs = np.tanh(np.cos(2 * np.pi * t) / 0.05) * 300
    Wq = lf.matrix(t[idx], FS)
    err = np.abs(Wq @ Fs[idx] - lf.apply(Fs, FS)[idx])[20:]
    assert err.max() < 0.01 * 300


def test_gradient_matrix_is_numpy_s():
    rng = np.random.default_rng(2)
    t = np.cumsum(rng.uniform(0.5, 1.5, 40))
    y = rng.normal(size=40)
    assert np.allclose(gradient_matrix(t) @ y, np.gradient(y, t, edge_order=2))


@pytest.mark.parametrize("text, says", [
    ("moving_average", "moving_average:N"), ("moving_average:0", "moving_average:N"),
    ("butterworth:4", "butterworth:ORDER:HZ"), ("median:5", "moving_average:N"),
    ("butterworth:4:-3", "butterworth:ORDER:HZ")])
def test_a_preprocessing_that_cannot_be_read_says_what_is_expected(text, says):
    with pytest.raises(ValueError, match=says):
        LabFilter.parse(text)


def test_a_cut_off_above_nyquist_is_refused():
    with pytest.raises(ValueError, match="half the file's sample rate"):
        LabFilter.parse("butterworth:2:600").apply(np.zeros(10), FS)


# ------------------------------------------------------------------------------- manifests
def test_headers_with_units_in_every_way():
    assert split_header("gas pressure [bar]")[1:] == ("bar", ("pressure", 1e5, 0.0))
    assert split_header("current (mA)")[0] == "current"
    assert split_header("voltage_V")[0] == "voltage"
    assert split_header("role") == ("role", None, None)


def test_a_manifest_in_a_german_locale(tmp_path):
    man = tmp_path / "tests.csv"
    man.write_text("# runs of 2026-12-01\nDatei;Strom [mA];Temperatur [°C];Gasdruck [bar];"
                   "Seriennummer;Bemerkung\n"
                   "a.csv;750;40,5;12;SN-7;erste\n", encoding="cp1252")
    m = read_manifest(man)
    (f, ff), = m.rows
    assert f == tmp_path / "a.csv"
    assert ff.control[:2] == (pytest.approx(0.75), "current")
    assert ff.temperature_k == pytest.approx(313.65)
    assert ff.conditions["Gasdruck"]["value"] == pytest.approx(12e5)
    assert ff.conditions["Gasdruck"]["unit"] == "Pa"
    assert ff.serial == "SN-7" and ff.cells == {"Bemerkung": "erste"}
    assert ff.where == "tests.csv line 3"


def test_current_wins_over_voltage_and_the_voltage_is_kept():
    ff = interpret({"voltage [V]": "2", "current [A]": "0.4"}, "m line 2")
    assert ff.control[1] == "current" and ff.conditions["voltage"]["value"] == 2.0
    assert "current" in ff.notes[0]


@pytest.mark.parametrize("text, line, says", [
    ("run,current [A]\na.csv,0.5\n", "line 1", "no 'file' column"),
    ("file,current [A]\na.csv,0.5,7\n", "line 2", "3 cells, the header has 2"),
    ("file,current [A]\na.csv,0.5\n,0.7\n", "line 3", "no file named"),
    ("", None, "an empty manifest"),
    ("file,current [A]\n", None, "a header and no row")])
def test_a_bad_manifest_names_its_line(tmp_path, text, line, says):
    man = tmp_path / "m.csv"
    man.write_text(text)
    with pytest.raises(IngestError, match=says) as exc:
        read_manifest(man)
    assert str(man) in str(exc.value)
    if line:
        assert line in str(exc.value)


def test_an_unreadable_value_names_the_row_and_column():
    ff = interpret({"current [A]": "half"}, "tests.csv line 5")
    assert ff.error == "tests.csv line 5, column 'current [A]': 'half' is not a number"


# --------------------------------------------------------------------------- name patterns
def test_a_lab_s_own_file_names():
    pat = NamePattern.parse("MR_A{amplitude [mm]}F{frequency [Hz]:p}I{current [A]:p}")
    from pathlib import Path

    ff = pat.facts(Path("/data/MR_A5F1p5I0p75.txt"))
    assert ff.amplitude_m == pytest.approx(0.005)
    assert ff.frequency_hz == pytest.approx(1.5)
    assert ff.control[:2] == (pytest.approx(0.75), "current")
    assert pat.facts(Path("MR_A5F1p5.txt")) is None
    pat2 = NamePattern.parse("{serial}_{temperature [°C]}C_{*}")
    ff2 = pat2.facts(Path("YD-0042_-20C_run3.csv"))
    assert ff2.serial == "YD-0042" and ff2.temperature_k == pytest.approx(253.15)


@pytest.mark.parametrize("text, says", [
    ("MR_{current [A]", "unbalanced"), ("MR_{}", "empty field"), ("MR_plain", "no field"),
    ("{current [A]}_{current [A]}", "twice"), ("{current [A]:1}", "decimal mark")])
def test_a_bad_pattern_says_why(text, says):
    with pytest.raises(ValueError, match=says):
        NamePattern.parse(text)


# ------------------------------------------------------ a lab's filtered Bingham campaign
TRUTH = {"f_c": 400.0, "c0": 3000.0}
RUNS = [(0.010, 0.5), (0.010, 1.0), (0.005, 2.0), (0.020, 0.25)]


def _write_runs(folder, offset=25.0, seed=1, name=lambda k, a, f: f"run{k + 1}.csv"):
    """A Bingham device (f_c, c0 of TRUTH) at 1 kHz, both channels through the lab's causal
    moving average of a tenth of the period, noise on both; the matrix rows."""
    rng = np.random.default_rng(seed)
    rows = []
    for k, (a, f) in enumerate(RUNS):
        t = np.arange(0, 6 / f, 1 / FS)
        x = a * np.sin(2 * np.pi * f * t)
        F = models.simulate("bingham", TRUTH, t, x) + offset
        n = int(round(FS / f / 10))
        lf = LabFilter("moving_average", n=n)
        xm = lf.apply(x, FS) + rng.normal(0, 2e-6, len(t))
        Fm = lf.apply(F, FS) + rng.normal(0, 3.0, len(t))
        fn = name(k, a, f)
        np.savetxt(folder / fn, np.column_stack([t, xm * 1e3, Fm]), delimiter=",",
                   header="time [s],displacement [mm],force [N]", comments="", fmt="%.9g")
        rows.append((fn, a, f, n))
    return rows


def test_the_lab_s_filter_is_undone_and_the_device_recovered(tmp_path):
    from dampfit.fitting.identify import identify

    rows = _write_runs(tmp_path)
    (tmp_path / "tests.csv").write_text(
        "file,current [A],temperature [°C],amplitude [mm],preprocessing\n"
        + "".join(f"{fn},0.5,30,{a * 1e3:g},moving_average:{n}\n" for fn, a, f, n in rows))
    camp = ingest([tmp_path])                 # tests.csv found beside the data
    assert len(camp.tests) == 4
    for t in camp.tests:
        assert t.control.value == 0.5 and t.control.source.startswith("tests.csv line")
        assert np.allclose(t.temperature, 303.15)
        assert t.meta["lab_filter"]["text"].startswith("moving_average:")
        assert any("preprocessing" in c for c in t.conditioning)
    fit = identify(camp, "bingham")
    assert fit.values["f_c"] == pytest.approx(400.0, rel=0.02)
    assert fit.values["c0"] == pytest.approx(3000.0, rel=0.03)
    assert fit.metrics["nrmse"] < 0.03
    # the same files read without their matrix: the smeared reversals are fitted as they are
    bare = ingest(sorted(tmp_path.glob("run*.csv")))
    naive = identify(bare, "bingham")
    assert naive.metrics["nrmse"] > 4 * fit.metrics["nrmse"]
    assert abs(naive.values["f_c"] / 400.0 - 1) > 0.1


def test_the_diagnosis_says_the_lab_s_preprocessing_it_modelled(tmp_path):
    """The diagnosis JSON's lab_preprocessing (and its text line) names what the lab's
    software did and on how many fitted tests; nothing for files exported unfiltered."""
    from dampfit.fitting.diagnosis.document import lab_preprocessing
    from dampfit.fitting.identify import identify

    rows = _write_runs(tmp_path)
    (tmp_path / "tests.csv").write_text(
        "file,current [A],preprocessing\n"
        + "".join(f"{fn},0.5,moving_average:{n}\n" for fn, a, f, n in rows))
    fit = identify(ingest([tmp_path]), "bingham", progress=False)
    said = lab_preprocessing([fit, fit])           # a test in two fits is counted once
    kinds = sorted(r["preprocessing"] for r in said)
    assert kinds == sorted({f"moving_average:{n}" for *_, n in rows})
    assert sum(r["tests"] for r in said) == len(rows)
    bare = identify(ingest(sorted(tmp_path.glob("run*.csv"))), "bingham", progress=False)
    assert lab_preprocessing([bare]) == []


def test_a_folder_s_matrix_decides_what_is_read(tmp_path):
    rows = _write_runs(tmp_path)
    (tmp_path / "notes.txt").write_text("the bench was warm\n")
    (tmp_path / "tests.csv").write_text(
        "file,current [A]\n" + f"{rows[0][0]},0.5\n{rows[1][0]},lots\nmissing.csv,0.5\n"
        + f"{rows[2][0]},0.75\n")
    camp = ingest([tmp_path])
    assert [t.control.value for t in camp.tests] == [0.5, 0.75]
    text = " | ".join(camp.warnings)
    assert "not in the test matrix tests.csv, not read: notes.txt, run4.csv" in text
    assert "tests.csv line 3, column 'current [A]': 'lots' is not a number" in text
    assert "missing.csv: listed in the campaign manifest (tests.csv line 4), but missing" in text
    with pytest.raises(IngestError, match="line 3"):
        ingest([tmp_path], IngestOptions(strict=True))


def test_the_flag_wins_over_the_matrix_and_says_so(tmp_path):
    from dampfit.bench.condition import ConditionOptions

    rows = _write_runs(tmp_path)
    man = tmp_path / "runs.csv"
    man.write_text("file,voltage [V],serial\n" + "".join(f"{r[0]},1.5,SN9\n" for r in rows))
    camp = ingest([], IngestOptions(manifest=str(man),
                                    condition=ConditionOptions(control="0.2A")))
    t = camp.tests[0]
    assert t.control.value == 0.2 and t.control.source == "--control"
    assert any("runs.csv line 2 says 1.5 V" in c for c in t.conditioning)
    assert t.meta["lab"]["serial"] == "SN9"


def test_lab_names_read_by_a_pattern(tmp_path):
    def lab(k, a, f):
        return f"MR_A{a * 1e3:g}F{f:g}I0p{k + 2}".replace(".", "p") + ".txt"

    _write_runs(tmp_path, name=lab)
    (tmp_path / "MR_calibration.txt").write_text("time,force\n0,0\n")
    opts = IngestOptions(name_pattern="MR_A{amplitude [mm]}F{frequency [Hz]:p}"
                                      "I{current [A]:p}")
    camp = ingest([tmp_path], opts)
    assert sorted(t.control.value for t in camp.tests) == pytest.approx([0.2, 0.3, 0.4, 0.5])
    assert all("--name-pattern" in t.control.source for t in camp.tests)
    assert any("MR_calibration.txt" in w and "does not match --name-pattern" in w
               for w in camp.warnings)
    # a stated frequency the record does not have is said
    odd = tmp_path / "MR_A10F3I0p9.txt"
    shutil.copy(tmp_path / lab(1, 0.010, 1.0), odd)
    camp = ingest([odd], opts)
    assert any("differs from the 3 Hz" in w for w in camp.warnings)


def test_the_command_line(tmp_path):
    rows = _write_runs(tmp_path)
    man = tmp_path / "matrix.csv"
    man.write_text("file,current [A],preprocessing\n"
                   + "".join(f"{fn},0.5,moving_average:{n}\n" for fn, a, f, n in rows))
    r = run_cli(["ingest", "--manifest", man, "--json", "-"])
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert len(doc["tests"]) == 4
    assert doc["tests"][0]["lab"]["preprocessing"] == "moving_average:200"
    assert doc["tests"][0]["control"]["source"] == "matrix.csv line 2"
    r = run_cli(["fit", "--manifest", man, "--model", "bingham", "--json", "-",
                 "--card", tmp_path / "card.json"])
    assert r.returncode == 0, r.stderr
    card = json.loads((tmp_path / "card.json").read_text())
    hashed = {f["file"] for f in card["provenance"]["data"]}
    assert str(man) in hashed and len(hashed) == 5
    for args, says in ((["ingest"], "no data: give files or folders, or --manifest FILE"),
                       (["ingest", tmp_path, "--name-pattern", "A{x"], "unbalanced braces"),
                       (["ingest", "--manifest", tmp_path / "run1.csv"], "no 'file' column")):
        r = run_cli(args)
        assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr


# ----------------------------------------------------------- the real Labcontrol MR damper
@pytest.fixture
def labcontrol():
    folder = REAL_DATA / "labcontrol-mr"
    if not (folder / "test_matrix.csv").is_file():
        pytest.skip("../shared/real-data/labcontrol-mr is absent")
    return folder


def test_labcontrol_s_own_test_matrix(labcontrol):
    from dampfit.bench.condition import ConditionOptions

    opts = IngestOptions(manifest=str(labcontrol / "test_matrix.csv"),
                         condition=ConditionOptions(tolerance=0.15, amplitude_tolerance=0.08))
    camp = ingest([], opts)
    assert len({t.source for t in camp.tests}) >= 45
    for t in camp.tests:
        assert t.control.quantity == "voltage"
        assert t.control.source.startswith("test_matrix.csv line")
        # the matrix and the file's name agree on the voltage
        named = float(t.source.rsplit("/", 1)[-1].split("_")[1].rstrip("V"))
        assert t.control.value == pytest.approx(named, abs=0.006)
        assert t.meta["lab"]["cells"]["role"] in ("identification", "validation")


def test_labcontrol_renamed_the_way_another_lab_names(labcontrol, tmp_path):
    """The same files under names without the library's control token (``MR2p18V-...``):
    without the pattern no operating point; with it the voltages of the names."""
    import re

    picked = sorted(labcontrol.glob("mr_*V_ensaio*.csv"))[::6]
    for f in picked:
        m = re.match(r"mr_(\d+)\.(\d+)V_ensaio(.*)_pp.*\.csv", f.name)
        shutil.copy(f, tmp_path / f"MR{m.group(1)}p{m.group(2)}V-{m.group(3)}.csv")
    from dampfit.bench.condition import ConditionOptions

    cond = ConditionOptions(tolerance=0.15, amplitude_tolerance=0.08)
    bare = ingest([tmp_path], IngestOptions(condition=cond))
    assert all(t.control is None for t in bare.tests)
    camp = ingest([tmp_path], IngestOptions(condition=cond,
                                            name_pattern="MR{voltage [V]:p}V-{*}"))
    want = sorted({float(f.name.split("_")[1].rstrip("V")) for f in picked})
    assert sorted({round(t.control.value, 2) for t in camp.tests}) == want


def test_a_data_file_named_like_a_matrix_is_read_as_data(tmp_path):
    (fn, _a, _f, _n), = [r for r in _write_runs(tmp_path)][:1]
    (tmp_path / fn).rename(tmp_path / "tests.csv")
    for f in tmp_path.glob("run*.csv"):
        f.unlink()
    camp = ingest([tmp_path])
    assert [t.source for t in camp.tests] == [str(tmp_path / "tests.csv")]
    assert any("no 'file' column" in w and "read as data" in w for w in camp.warnings)
