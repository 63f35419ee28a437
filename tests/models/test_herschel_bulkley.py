"""The Herschel-Bulkley model of an MR device (Bingham with a concave post-yield branch,
F = f_c sign(v) + c |v|^m sign(v) per direction): the force at the stroke's top speed against
the closed form in both directions, and a fit that recovers a concave branch a Bingham line
cannot follow (made with the exponent drawn at random)."""
import numpy as np
import pytest

from dampfit import models
from dampfit.bench.campaign import Campaign
from dampfit.bench.condition import condition_records
from dampfit.bench.record import RawRecord
from dampfit.fitting.bycontrol import start_values
from dampfit.fitting.identify import identify

P = {"f_c": 300.0, "c_hb_rebound": 2000.0, "m_hb_rebound": 0.6, "c_hb_compression": 1500.0,
     "m_hb_compression": 0.8}


def test_the_force_at_the_top_speed_is_the_closed_form():
    X, f = 0.01, 1.0
    t = np.linspace(0.0, 2.0, 8001)
    x = X * np.sin(2 * np.pi * f * t)
    F = models.simulate("herschel_bulkley", P, t, x)
    v = 2 * np.pi * f * X
    i_up = np.searchsorted(t, 1.0)          # x' = +v: rebound (extension)
    i_dn = np.searchsorted(t, 1.5)          # x' = -v: compression
    assert F[i_up] == pytest.approx(P["f_c"] + P["c_hb_rebound"] * v ** P["m_hb_rebound"],
                                    rel=2e-3)
    assert F[i_dn] == pytest.approx(-(P["f_c"] + P["c_hb_compression"]
                                      * v ** P["m_hb_compression"]), rel=2e-3)


@pytest.mark.parametrize("seed", [11, 12])
def test_a_fit_recovers_a_concave_post_yield_branch(seed):
    rng = np.random.default_rng(seed)
    m_true = float(rng.uniform(0.45, 0.85))
    truth = {"f_c": float(rng.uniform(150, 500)), "c_hb_rebound": float(rng.uniform(1e3, 4e3)),
             "m_hb_rebound": m_true, "c_hb_compression": float(rng.uniform(1e3, 4e3)),
             "m_hb_compression": m_true}
    recs = []
    for k, (amp, fr) in enumerate([(0.005, 0.5), (0.01, 1.0), (0.015, 2.0), (0.02, 3.0)]):
        t = np.arange(0.0, 4.0 / fr, 1.0 / (200 * fr))
        x = amp * np.sin(2 * np.pi * fr * t)
        F = models.simulate("herschel_bulkley", truth, t, x) + 40.0
        F = F + rng.normal(0.0, 3.0, len(t))
        recs.append(RawRecord(f"t{k}", t, {"displacement": x, "force": F}))
    camp = condition_records(recs)
    m = models.get_model("herschel_bulkley")
    res = identify(camp, m, start=start_values(m, camp.tests), progress=False)
    for k in ("m_hb_rebound", "m_hb_compression"):
        assert res.values[k] == pytest.approx(m_true, abs=0.03), (seed, k)
    assert res.values["f_c"] == pytest.approx(truth["f_c"], rel=0.05), seed
    bing = identify(Campaign(list(camp.tests)), "bingham",
                    start=start_values(models.get_model("bingham"), camp.tests), progress=False)
    assert res.metrics["nrmse"] < 0.5 * bing.metrics["nrmse"]
