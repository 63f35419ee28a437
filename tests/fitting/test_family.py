"""The device family chosen before the effects (fitting.diagnosis.family): the yield force
comparable across families, an MR device (Spencer's model, made by the virtual bench) named
MR with its yield where the hydraulic law would have stood, a hydraulic damper left
hydraulic without the others tried, and the JSON of the diagnosis."""
import numpy as np
import pytest

from dampfit import models
from dampfit.bench import presets, virtual
from dampfit.bench.condition import condition_records
from dampfit.bench.record import RawRecord
from dampfit.fitting.bycontrol import fit_from_data
from dampfit.fitting.diagnosis import diagnose
from dampfit.fitting.diagnosis.family import first_knee
from dampfit.fitting.identify import identify
from tests.fitting.test_diagnose import hidden_campaign

SPENCER = {"alpha_sp": 5e4, "c0_sp": 2e3, "k0_sp": 3e3, "c1_sp": 6e4, "a_sp": 300.0,
           "gamma_sp": 3.6e6, "beta_ratio_sp": 1.0, "n_sp": 2.0, "k1": 400.0}


def campaign(model, truth, seed=5, noise=3.0, current=None):
    """The virtual bench's campaign; with ``current`` [A] a coil-current channel (an MR
    damper's bench logs it)."""
    plan = presets.from_lists(amplitudes_mm=[5, 15], frequencies_hz=[0.7, 1.5], name="mr")
    r = virtual.run_plan(plan, model, truth, virtual.DAQ(seed=seed, force_noise=noise),
                         virtual.BenchTerms(offset=60.0))
    ch = {"displacement": r.x, "force": r.force}
    units = {}
    if current is not None:
        ch["control"] = np.full(len(r.t), float(current))
        units["control"] = "A"
    return condition_records([RawRecord("virtual", r.t, ch, units=units)])


@pytest.fixture(scope="module")
def bingham_camp():
    return campaign("bingham", {"f_c": 300.0, "c0": 2000.0})


def test_the_yield_force_is_the_same_whichever_family_fits_it(bingham_camp):
    """A Bingham device (300 N, 2 kN s/m): its yield from Bingham, Bouc-Wen, Spencer and a
    Maxwell law with its knee at the yield."""
    got = {}
    for name in ("bingham", "bouc_wen", "spencer"):
        m = models.get_model(name)
        got[name] = fit_from_data(bingham_camp, m, bingham_camp.tests,
                                  progress=False).yield_force()
    mx = identify(bingham_camp, "maxwell", progress=False)
    assert first_knee(mx) < 0.010
    got["maxwell"] = mx.yield_force()
    assert got["bingham"] == pytest.approx(300.0, rel=0.02), got
    for k in ("bouc_wen", "spencer", "maxwell"):
        assert got[k] == pytest.approx(300.0, rel=0.08), got


@pytest.mark.slow
def test_an_mr_device_is_named_mr_with_its_yield():
    camp = campaign("spencer", SPENCER, current=0.5)
    assert all(t.control is not None for t in camp.tests)
    d = diagnose(camp, progress=False).to_dict()
    dev = d["device"]
    assert dev["family"] == "mr", dev["why"]
    rows = {r["model"]: r for r in dev["families"]}
    assert set(rows) >= {"maxwell", "bouc_wen", "spencer"}
    assert all(r["holdout_nrmse"] is not None for r in rows.values())
    # Spencer predicts its own device's held-out cycles best, to about the noise
    assert rows["spencer"]["holdout_nrmse"] == min(r["holdout_nrmse"] for r in rows.values())
    assert rows["spencer"]["holdout_nrmse"] < 0.03
    assert dev["model"] == "spencer" and d["base_model"] == "spencer"
    zy = (SPENCER["a_sp"] / (2 * SPENCER["gamma_sp"])) ** 0.5
    fy = SPENCER["c1_sp"] * SPENCER["alpha_sp"] * zy / (SPENCER["c0_sp"] + SPENCER["c1_sp"])
    assert rows["spencer"]["yield_force_n"] == pytest.approx(fy, rel=0.05)
    assert "yield" in dev["why"] and "spencer predicts the held-out cycles" in dev["why"]


@pytest.mark.slow
def test_a_hydraulic_damper_stays_hydraulic_without_the_others_tried():
    camp = hidden_campaign("maxwell", {}, seed=3)
    d = diagnose(camp, progress=False).to_dict()
    dev = d["device"]
    assert dev["family"] == "hydraulic"
    assert [r["model"] for r in dev["families"]] == ["maxwell"]
    assert "no yield" in dev["why"] and "not tried" in dev["why"]
    assert dev["summary"] is None
    assert np.isfinite(dev["families"][0]["holdout_nrmse"])
