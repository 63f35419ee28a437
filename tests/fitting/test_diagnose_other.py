"""Diagnosis of campaigns made differently from ours: other delays and masses, slow tests of
three cycles, a dry-friction device with free play, a broken file among good ones; each in at
most a minute on two cores."""
import dataclasses
import json
import time

import numpy as np
import pytest

from dampfit.bench import writers, presets, virtual
from dampfit.bench.condition import condition_records
from dampfit.bench.plan import Cycle, Plan, TestSpec
from dampfit.bench.record import RawRecord
from dampfit.fitting.diagnosis import diagnose, diagnosis_document

from tests.fitting.test_diagnose import BASE
from tests.helpers import run_cli

LIMIT_S = 60.0


def _campaign(plan, model, truth, seed, offset=120.0):
    known = __import__("dampfit.models", fromlist=["x"]).get_model(model).params
    r = virtual.run_plan(plan, model, {k: v for k, v in {**BASE, **truth}.items() if k in known},
                         virtual.DAQ(seed=seed), virtual.BenchTerms(offset=offset))
    return condition_records([RawRecord("virtual", r.t, {"displacement": r.x, "force": r.force,
                                                         "temperature": r.temperature})])


def _diagnose(camp):
    t0 = time.perf_counter()
    d = diagnosis_document(diagnose(camp, progress=False))
    return d, time.perf_counter() - t0


@pytest.mark.slow
@pytest.mark.parametrize("effect, model, name, lo, hi, seed", [
    ("channel_delay", "maxwell+channel_delay", "delay", 5e-3, 15e-3, 1),
    ("channel_delay", "maxwell+channel_delay", "delay", 5e-3, 15e-3, 2),
    ("inertia", "maxwell+inertia", "mass", 30.0, 80.0, 3),
    ("inertia", "maxwell+inertia", "mass", 30.0, 80.0, 4)])
def test_effects_at_other_sizes(effect, model, name, lo, hi, seed):
    """Delays of 5-15 ms (a CAN message every 10 ms and a filter) and masses of 30-80 kg are
    found, each within 10 %, in under a minute."""
    value = float(np.random.default_rng(seed).uniform(lo, hi))
    d, el = _diagnose(_campaign(presets.preset("yaw-damper-full"), model, {name: value}, seed))
    first = d["findings"][0]
    assert first["effect"] == effect, [f["effect"] for f in d["findings"]]
    assert first["params"][name]["value"] == pytest.approx(value, rel=0.10)
    assert el < LIMIT_S
    # no rig file: the rig's share and the damper's are not told apart, and it says so
    assert any("dampfit calibrate" in c for c in first["caveats"]), first["caveats"]


@pytest.mark.slow
def test_three_cycle_slow_tests_are_diagnosed():
    """The yaw-damper programme with every slow test (below 0.35 Hz) run for 3 cycles, the
    first a ramp: every test is evaluated (one cycle each for the slow ones) and the hidden
    by-pass is found."""
    plan = presets.preset("yaw-damper-full")
    short = tuple(dataclasses.replace(t, cycles=2, ramp_cycles=1, settle_cycles=0)
                  if t.cycle.frequency < 0.35 else t for t in plan.tests)
    plan = dataclasses.replace(plan, tests=short)
    camp = _campaign(plan, "ifsd", {"t_open": 0.45, "force_ratio": 0.4}, 8)
    assert len(camp.tests) == len(plan.tests)
    slow = [t for t in camp.tests if t.nominal.frequency < 0.35]
    assert slow and all(t.meta["cycles"] == 1 for t in slow)
    d, el = _diagnose(camp)
    first = d["findings"][0]
    assert first["effect"] == "fsd_bypass"
    assert first["params"]["t_open"]["value"] == pytest.approx(0.45, rel=0.1)
    assert el < LIMIT_S


def friction_device_campaign(seed=4):
    tests = tuple(TestSpec(f"A{a}-f{f}", Cycle.of(amplitude=a * 1e-3, frequency=f), cycles=3)
                  for a, f in [(10, 0.5), (10, 1.0), (25, 0.2), (25, 0.5), (25, 1.0),
                               (40, 0.1), (40, 0.5), (15, 2.0)])
    plan = Plan("friction-device", tests, pause=1.0, sample_rate=500.0)
    truth = {"k_s": 2e6, "c1_rebound": 200.0, "c2_rebound": 200.0, "c1_compression": 200.0,
             "c2_compression": 200.0, "v_knee_rebound": 0.05, "v_knee_compression": 0.05,
             "f_c": 3000.0, "play": 2e-3}
    return _campaign(plan, "maxwell+friction+backlash", truth, seed, offset=50.0), truth


@pytest.mark.slow
def test_dry_friction_device_with_play_is_named():
    """No viscous law, 3 kN of dry friction, 2 mm of play either side: the base law turns into
    a step, which is said; friction replaces it and backlash follows, with their sizes, and
    the device is named as what it is."""
    camp, truth = friction_device_campaign()
    d, el = _diagnose(camp)
    assert any("law_step" in w and "dry friction" in w["text"] for w in d["wrong"])
    effects = [f["effect"] for f in d["findings"]]
    assert effects[:2] == ["friction", "backlash"], effects
    fp = d["final_params"]
    assert fp["f_c"]["value"] == pytest.approx(truth["f_c"], rel=0.10)
    assert fp["play"]["value"] == pytest.approx(truth["play"], rel=0.10)
    said = d["device"]["summary"]
    assert said.startswith("not a hydraulic damper") and "no viscous law" in said
    assert d["final_metrics"]["holdout_nrmse"] < 0.02
    assert el < LIMIT_S


@pytest.mark.slow
def test_time_budget_stops_cleanly():
    camp, _ = friction_device_campaign()
    t0 = time.perf_counter()
    d = diagnosis_document(diagnose(camp, progress=False, time_budget=1.0))
    assert time.perf_counter() - t0 < 30
    assert d["stopped"] and "time budget" in d["stopped"] and "not tried" in d["stopped"]


@pytest.mark.slow
def test_diagnose_cli_with_a_broken_file_among_good_ones(tmp_path):
    plan = presets.preset("crh380b-4hz")
    r = virtual.run_plan(plan, "maxwell", BASE, virtual.DAQ(seed=2), virtual.BenchTerms(offset=20))
    folder = writers.write_campaign(r.campaign, tmp_path / "c")
    broken = tmp_path / "zz_broken.csv"
    broken.write_text("time_s,displacement_mm,force_n\n0,0.1,2\n")
    p = run_cli(["diagnose", str(folder), str(broken), "--json", "-", "--quiet"])
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert any("zz_broken.csv" in w for w in doc["warnings"])
    p = run_cli(["diagnose", str(folder), str(broken), "--strict", "--quiet"])
    assert p.returncode == 2 and "zz_broken.csv" in p.stderr and "Traceback" not in p.stderr


def test_an_elastic_element_is_said_and_fitted_as_a_spring():
    """A spring on the rig (the rig's calibration, a bushing without loss), recorded with an
    offset and noise: nothing dissipates, so friction or a locked dashpot would "explain"
    it.  The diagnosis says what it is, fits it as a spring, and looks for no damper effect."""
    t = np.arange(0, 24.0, 1e-3)
    rng = np.random.default_rng(8)
    pieces = []
    for A, f, t0 in ((10e-3, 0.5, 0.0), (5e-3, 2.0, 8.0), (2e-3, 5.0, 16.0)):
        sel = (t >= t0) & (t < t0 + 8.0)
        pieces.append(np.where(sel, A * np.sin(2 * np.pi * f * (t - t0)), 0.0))
    x = np.sum(pieces, axis=0)
    force = 2.5e6 * x + 40.0 + rng.normal(0, 5.0, len(t))
    camp = condition_records([RawRecord("spring", t, {"displacement": x, "force": force})])
    assert len(camp.tests) == 3
    d, el = _diagnose(camp)
    assert d["device"]["summary"].startswith("not a damper: an elastic element")
    assert d["findings"] == [] and "elastic element" in d["stopped"]
    assert d["final_model"] == "dashpot+linear+gas_spring"
    assert d["final_params"]["k_gas"]["value"] == pytest.approx(2.5e6, rel=0.01)
    assert el < LIMIT_S
    # a damper with a little loss is not taken for one: the loops enclose area
    damped = _campaign(presets.preset("yaw-damper-full"), "maxwell", {}, seed=2)
    from dampfit.fitting.diagnosis import elastic_summary
    assert elastic_summary(damped) is None


def test_tests_that_do_not_cover_each_other_are_said_to_be_the_programme():
    """Three constant-velocity (triangle) tests at 20, 60 and 100 mm/s of a plain Maxwell
    damper: each covers its own speed, so a held-out test is an extrapolation.  The large
    held-out error is put down to the programme, not to an effect the model lacks."""
    t = np.arange(0, 24.0, 1e-3)
    rng = np.random.default_rng(9)
    tests = []
    for A, f in ((0.02, 0.25), (0.02, 0.75), (0.01, 2.5)):
        tt = t[t < 6.0 / f]
        ph = (f * tt + 0.25) % 1.0
        x = A * (4 * np.abs(ph - 0.5) - 1)
        F = (__import__("dampfit.models", fromlist=["x"]).simulate("maxwell", None, tt, x)
             + rng.normal(0, 5, len(tt)))
        tests += condition_records([RawRecord(f"tri{f:g}", tt, {"displacement": x,
                                                                 "force": F})]).tests
    from dampfit.bench.campaign import Campaign
    # "tri0.25" and "tri0.75" both name a test "tri0": numbered, not merged (merged, the two
    # shared one load-cell offset and a position by-pass was "found")
    camp = Campaign(tests)
    assert camp.names() == ["tri0#1", "tri0#2", "tri2"] and "more than once" in camp.warnings[0]
    d, el = _diagnose(camp)
    # the strokes' corners resolved (four times the points per cycle: 1.5 % -> 0.15 %)
    assert d["final_metrics"]["nrmse"] < 0.005 and d["findings"] == []
    assert d["final_metrics"]["holdout_nrmse"] > 0.05
    assert "measures the test programme" in d["unexplained"]
    assert "% of the residual is in" not in d["unexplained"]
    assert el < LIMIT_S
