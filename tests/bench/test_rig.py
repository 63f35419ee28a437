"""The rig's own share of a measurement (dampfit.bench.rig, ``dampfit calibrate``, ``--rig``).

A rigid-dummy record is written here from the formula alone (not through the kernel or the
virtual bench): x a sine with smooth ramps, F = k_rig x(t - tau) + m x''(t - tau) + an offset
and noise; the calibration must give k_rig, tau and m with standard errors that cover them.
The virtual bench's compliant rig (a fixed point over the whole record) is checked against the
closed form of two springs in series.  A damper measured on an 80 MN/m rig: fitted as read its
series stiffness is the two together; read with the rig file, within 5 % of its own.  Bad
calibration runs are refused naming the file."""
import json
import math

import numpy as np
import pytest

from dampfit import models
from dampfit.bench import presets, virtual
from dampfit.bench.ingest import IngestOptions, ingest
from dampfit.bench.rig import Rig, RigError, calibrate, load_rig, rig_text, save_rig

from tests.helpers import run_cli

K_RIG, TAU, MASS = 80e6, 1.5e-3, 15.0
DAMPER = {"k_s": 13.74e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
          "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3}


def _x(t, f, A, T):
    ramp = 2.0 / f
    env = np.clip(t / ramp, 0, 1) * np.clip((T - t) / ramp, 0, 1)
    return A * env * env * (3 - 2 * env) * np.sin(2 * np.pi * f * t)


def write_dummy(folder, freqs=(1.0, 3.0, 6.0, 10.0, 14.0), seed=1, k=K_RIG, tau=TAU, m=MASS,
                amplitude=0.2e-3, clip=None, loss=0.0):
    """Rigid-dummy runs as CSV (time [s], displacement [mm], force [N]) from the formula."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    for f in freqs:
        T, fs, h = 16.0 / f, 4000.0, 1e-5
        t = np.arange(0, T, 1 / fs)
        xd = _x(t - tau, f, amplitude, T)
        acc = (_x(t - tau + h, f, amplitude, T) - 2 * xd + _x(t - tau - h, f, amplitude, T)) / h ** 2
        vel = (_x(t - tau + h, f, amplitude, T) - _x(t - tau - h, f, amplitude, T)) / (2 * h)
        F = k * xd + m * acc + loss * vel + 50.0 + rng.normal(0, 5.0, len(t))
        if clip is not None:
            F = np.clip(F, -clip, clip)
        x = _x(t, f, amplitude, T) + rng.normal(0, 2e-7, len(t))
        np.savetxt(folder / f"dummy_{f:g}hz.csv", np.column_stack([t, x * 1e3, F]),
                   delimiter=",", header="time [s],displacement [mm],force [N]", comments="",
                   fmt="%.9g")
    return folder


def _runs(folder):
    o = IngestOptions()
    o.condition.sign_fix = False
    return ingest([folder], o).tests


def test_a_dummy_made_from_the_formula_gives_the_rig_back(tmp_path):
    rig = calibrate(_runs(write_dummy(tmp_path / "d")))
    se = rig.stderr
    assert rig.stiffness == pytest.approx(K_RIG, rel=1e-4)
    assert rig.delay == pytest.approx(TAU, rel=1e-3)
    assert rig.moving_mass == pytest.approx(MASS, rel=0.05)
    for key, value, truth in (("stiffness", rig.stiffness, K_RIG), ("delay", rig.delay, TAU),
                              ("moving_mass", rig.moving_mass, MASS)):
        assert se[key] is not None and abs(value - truth) < 4 * se[key], key
    assert len(rig.runs) == 5 and all(r["sha256"] for r in rig.runs)


def test_a_reference_spring_checks_the_rig(tmp_path):
    # a 20 MN/m reference spring in the dummy's place: the runs see it in series with the rig
    k_ref = 20e6
    k_series = k_ref * K_RIG / (k_ref + K_RIG)
    rig = calibrate(_runs(write_dummy(tmp_path / "r", k=k_series)), reference_stiffness=k_ref)
    assert rig.stiffness == pytest.approx(K_RIG, rel=2e-3)
    assert rig.reference["measured_n_per_m"] == pytest.approx(k_series, rel=1e-4)
    with pytest.raises(RigError, match="stiffer than the stated reference"):
        calibrate(_runs(write_dummy(tmp_path / "r2", k=k_series)), reference_stiffness=10e6)


def test_the_rig_file_round_trips_and_a_bad_one_names_its_key(tmp_path):
    rig = Rig(stiffness=8e7, delay=1.5e-3, moving_mass=15.0,
              stderr={"stiffness": 1e3, "delay": 1e-7, "moving_mass": 0.2},
              runs=[{"file": "a.csv", "frequency_hz": 3.0}], created="2026-12-25T00:00:00Z")
    p = save_rig(rig, tmp_path / "rig.toml")
    back = load_rig(p)
    assert (back.stiffness, back.delay, back.moving_mass) == (8e7, 1.5e-3, 15.0)
    assert back.stderr["moving_mass"] == 0.2 and back.runs[0]["file"] == "a.csv"
    with pytest.raises(RigError, match="exists"):
        save_rig(rig, p)
    bad = tmp_path / "bad.toml"
    bad.write_text(rig_text(rig).replace("rig_stiffness_n_per_m = 80000000.0",
                                         'rig_stiffness_n_per_m = "stiff"'))
    with pytest.raises(RigError, match=r"bad\.toml: rig_stiffness_n_per_m"):
        load_rig(bad)
    (tmp_path / "junk.toml").write_text("this is = = not toml")
    with pytest.raises(RigError, match=r"junk\.toml: not a rig file"):
        load_rig(tmp_path / "junk.toml")


def test_bad_calibration_runs_are_refused_naming_the_file(tmp_path):
    with pytest.raises(RigError, match="one frequency only"):
        calibrate(_runs(write_dummy(tmp_path / "one", freqs=(5.0,))))
    with pytest.raises(RigError, match=r"dummy_\d+hz.*clipped"):
        calibrate(_runs(write_dummy(tmp_path / "clip", clip=12e3)))
    # a damper in place of the dummy (5 MN/m with 300 kN s/m: a loss angle of 21-79 deg over
    # the runs) dissipates; a small loss proportional to the frequency cannot be told from
    # the channel's delay (said in rig.py: a dummy is taken to dissipate nothing)
    with pytest.raises(RigError, match="not a rigid dummy"):
        calibrate(_runs(write_dummy(tmp_path / "damper", k=5e6, loss=3e5, amplitude=2e-3)))
    r = run_cli(["calibrate", str(tmp_path / "one"), "--out", str(tmp_path / "x.toml")])
    assert r.returncode == 2 and "dummy_5hz" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.toml").exists()


def test_the_virtual_rig_is_two_springs_in_series():
    """A Maxwell damper on a compliant rig is the Maxwell damper with the two springs in
    series (1/k = 1/k_s + 1/k_rig) seen from the actuator: the fixed point against that."""
    m = models.get_model("maxwell")
    k_eff = DAMPER["k_s"] * K_RIG / (DAMPER["k_s"] + K_RIG)
    gaps = []
    for n in (2001, 4001):
        t = np.linspace(0.0, 2.0, n)
        x = 2e-3 * np.sin(2 * np.pi * 3.0 * t)
        got = virtual.on_compliant_rig(m, DAMPER, t, x, K_RIG).force
        ref = models.simulate("maxwell", {**DAMPER, "k_s": k_eff}, t, x)
        gaps.append(np.abs(got - ref).max() / np.abs(ref).max())
    # the same ODE sampled two ways (the kernel's input between samples is the stroke's
    # quadratic, x_d's differs from x's): apart by the discretisation only, which halves away
    assert gaps[1] < 1e-5 and gaps[1] < 0.4 * gaps[0], gaps


@pytest.mark.slow
def test_a_damper_on_a_compliant_rig_is_itself_once_the_rig_is_taken_out(tmp_path):
    from dampfit.bench.writers import write_campaign

    rigfile = tmp_path / "rig.toml"
    r = run_cli(["calibrate", str(write_dummy(tmp_path / "dummy")), "--out", str(rigfile),
                 "--quiet"])
    assert r.returncode == 0, r.stderr
    assert "rig stiffness 80" in r.stdout
    run = virtual.run_plan(presets.preset("yaw-damper-full"), "maxwell", DAMPER,
                           virtual.DAQ(seed=3),
                           virtual.BenchTerms(offset=100.0, moving_mass=MASS, delay=TAU,
                                              rig_stiffness=K_RIG))
    folder = write_campaign(run.campaign, tmp_path / "camp")
    out = {}
    for label, extra in (("as read", []), ("rig out", ["--rig", str(rigfile)])):
        js = tmp_path / f"{label}.json"
        card = tmp_path / f"{label}.card.json"
        r = run_cli(["fit", str(folder), "--json", str(js), "--card", str(card), "--quiet",
                     *extra])
        assert r.returncode == 0, r.stderr
        out[label] = (json.loads(js.read_text()), json.loads(card.read_text()), r.stdout)
    doc, card, text = out["as read"]
    # as read: the rig's spring (and its delay and mass) in the damper's series stiffness
    assert doc["params"]["k_s"]["value"] < 0.85 * DAMPER["k_s"]
    assert "calibrate the rig" in text and doc["rig"] is None
    assert "rig" not in card["provenance"]
    doc, card, text = out["rig out"]
    assert doc["params"]["k_s"]["value"] == pytest.approx(DAMPER["k_s"], rel=0.05)
    assert doc["metrics"]["nrmse"] < 0.01
    assert card["provenance"]["rig"]["rig_stiffness_n_per_m"] == pytest.approx(K_RIG, rel=1e-3)
    assert "the rig taken out of every test" in text
    assert math.isfinite(doc["rig"]["moving_mass_kg"])


def test_the_rig_file_can_declare_what_its_software_does_to_every_file(tmp_path):
    """A rig whose software smooths every export (a causal moving average of 40 samples at
    1 kHz): declared once in the rig file, the Bingham device is recovered; read without the
    declaration, it is not (tests/bench/test_manifest.py has the same per file)."""
    from dampfit.common.labfilter import LabFilter
    from dampfit.fitting.identify import identify

    truth, fs = {"f_c": 400.0, "c0": 3000.0}, 1000.0
    rng = np.random.default_rng(3)
    lf = LabFilter("moving_average", n=40)
    data = tmp_path / "runs"
    data.mkdir()
    for k, (a, f) in enumerate([(0.010, 0.5), (0.010, 1.0), (0.005, 2.0), (0.020, 0.25)]):
        t = np.arange(0, 6 / f, 1 / fs)
        x = a * np.sin(2 * np.pi * f * t)
        F = models.simulate("bingham", truth, t, x) + 25.0
        np.savetxt(data / f"run{k + 1}.csv",
                   np.column_stack([t, (lf.apply(x, fs) + rng.normal(0, 2e-6, len(t))) * 1e3,
                                    lf.apply(F, fs) + rng.normal(0, 3.0, len(t))]),
                   delimiter=",", header="time [s],displacement [mm],force [N]", comments="",
                   fmt="%.9g")
    rigfile = save_rig(Rig(preprocessing="moving_average:40"), tmp_path / "rig.toml")
    rig = load_rig(rigfile)
    assert rig.preprocessing == "moving_average:40" and math.isinf(rig.stiffness)
    declared = ingest([data], IngestOptions(rig=rig))
    assert all(t.meta["lab_filter"]["text"] == "moving_average:40" for t in declared.tests)
    assert any("rig.toml" in c for c in declared.tests[0].conditioning)
    fit = identify(declared, "bingham", progress=False)
    assert fit.values["f_c"] == pytest.approx(400.0, rel=0.02)
    assert fit.values["c0"] == pytest.approx(3000.0, rel=0.03)
    naive = identify(ingest([data]), "bingham", progress=False)
    assert naive.metrics["nrmse"] > 3 * fit.metrics["nrmse"]
    assert abs(naive.values["f_c"] / 400.0 - 1) > 0.05
    bad = tmp_path / "bad.toml"
    bad.write_text(rig_text(Rig()).replace('preprocessing = ""', 'preprocessing = "median:3"'))
    with pytest.raises(RigError, match="preprocessing"):
        load_rig(bad)
