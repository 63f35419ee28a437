"""The main valve's lag (element valve_lag): tau c' = c_F(c v) - c, F = c v.

Checked against an independent integration of that scalar equation (speed imposed through a
stiff series spring), the limits tau -> 0 (the law) and a linear law (no lag at all), the
loop shape (branches part above the knee only), convergence when the sub-step is halved, and
that the cost does not depend on how stiff the damper is."""
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dampfit import models
from dampfit.models.params import ModelError

from tests.helpers import sine

LAW = {"c1_rebound": 250e3, "v_knee_rebound": 0.03, "c2_rebound": 20e3,
       "c1_compression": 250e3, "v_knee_compression": 0.03, "c2_compression": 20e3}


def _bilinear_v(F):
    """The speed at which the law gives F (rebound side)."""
    fk = LAW["c1_rebound"] * LAW["v_knee_rebound"]
    return F / LAW["c1_rebound"] if F <= fk else LAW["v_knee_rebound"] + (F - fk) / LAW["c2_rebound"]


def _law_v(F):
    return np.sign(F) * _bilinear_v(abs(F))


@pytest.mark.parametrize("k_s", [1e8, 1e10])
def test_against_an_independent_integration_of_the_equations(k_s):
    # the speed ramps up smoothly to v and stays; the states are the spring deflection d and
    # the valve coefficient c:  d' = u - k d / c,  tau c' = c_F(k d) - c,  F = k d
    tau, v, tr = 0.02, 0.1, 0.005
    m = models.get_model("maxwell+valve_lag")
    t = np.arange(0.0, 0.15, 1e-4)
    s = np.clip(t / tr, 0, 1)
    x = np.where(t < tr, v * tr * (s ** 3 - 0.5 * s ** 4), v * (t - 0.5 * tr))
    F = models.simulate(m, {**LAW, "k_s": k_s, "tau_lag": tau}, t, x)

    def u(tt):
        q = min(tt / tr, 1.0)
        return v * (3 * q * q - 2 * q ** 3)

    def rhs(tt, y):
        d, c = y
        f = k_s * d
        cf = LAW["c1_rebound"] if abs(f) < 1e-6 else f / _law_v(f)
        return [u(tt) - f / c, (cf - c) / tau]

    ref = solve_ivp(rhs, (0, t[-1]), [0.0, LAW["c1_rebound"]], t_eval=t, method="Radau",
                    rtol=1e-10, atol=[1e-14, 1e-6], max_step=1e-4)
    Fref = k_s * ref.y[0]
    assert np.max(np.abs(F - Fref)) < 3e-3 * Fref.max()
    # it overshoots the law and settles on it
    law_force = LAW["c1_rebound"] * 0.03 + LAW["c2_rebound"] * (v - 0.03)
    assert F.max() > 1.3 * law_force
    assert F[-1] == pytest.approx(law_force, rel=2e-3)


def test_a_linear_law_shows_no_lag_and_a_short_lag_vanishes():
    t, x = sine(0.02, 1.0, cycles=3, points_per_cycle=1000)
    lin = models.get_model("maxwell+linear")
    vals = {"k_s": 1e7, "c": 120e3}
    f0 = models.simulate(lin, vals, t, x)
    f1 = models.simulate(lin.extend("valve_lag"), {**vals, "tau_lag": 0.05}, t, x)
    np.testing.assert_allclose(f1, f0, rtol=0, atol=1e-8 * np.abs(f0).max())
    base = models.get_model("maxwell")
    fb = models.simulate(base, {**LAW, "k_s": 1e7}, t, x)
    errs = []
    for tau in (4e-4, 2e-4, 1e-4):
        fl = models.simulate(base.extend("valve_lag"), {**LAW, "k_s": 1e7, "tau_lag": tau}, t, x)
        errs.append(np.max(np.abs(fl - fb)) / np.abs(fb).max())
    assert errs[-1] < 5e-3
    assert errs[0] > errs[1] > errs[2]  # the lag's effect shrinks with its time constant


def test_branches_part_above_the_knee_only():
    # at one speed the accelerating branch carries more force than the decelerating one
    # above the knee (valve still closed / still open); below it the lag adds little to the
    # parting the series spring makes (of the opposite sign)
    t, x = sine(0.006, 4.0, cycles=3, points_per_cycle=2000)
    last = t >= t[-1] - 0.25
    v = np.gradient(x, t)[last]
    a = np.gradient(v, t[last])

    def parting(model, extra):
        F = models.simulate(models.get_model(model), {**LAW, "k_s": 1e9, **extra}, t, x)[last]
        def at(speed, rising):
            sel = (v > 0) & ((a > 0) if rising else (a < 0))
            order = np.argsort(v[sel])
            return np.interp(speed, v[sel][order], F[sel][order])
        return {s: at(s, True) - at(s, False) for s in (0.01, 0.05)}, at(0.05, False)

    lag, f05 = parting("maxwell+valve_lag", {"tau_lag": 0.01})
    base, _ = parting("maxwell", {})
    added_above = lag[0.05] - base[0.05]
    added_below = lag[0.01] - base[0.01]
    assert added_above > 0.1 * f05
    assert abs(added_below) < 0.25 * added_above


def test_halving_the_sub_step_does_not_move_the_answer():
    t, x = sine(0.02, 1.0, cycles=3, points_per_cycle=1000)
    m = models.get_model("maxwell+valve_lag")
    tau = 0.01
    vals = {**LAW, "k_s": 1e7, "tau_lag": tau}
    f1 = models.simulate(m, vals, t, x)
    f2 = models.simulate(m, vals, t, x, h_max=tau / 20)
    f3 = models.simulate(m, vals, t, x, h_max=tau / 40)
    scale = np.sqrt(np.mean(f3 ** 2))
    assert np.sqrt(np.mean((f1 - f3) ** 2)) / scale < 1e-3
    assert np.sqrt(np.mean((f2 - f3) ** 2)) / scale < 1e-3
    # with an internal mass (the trapezoidal branch) too
    mm = models.get_model("maxwell_mass").extend("valve_lag")
    vm = {**mm.defaults(), "tau_lag": tau}
    g1 = models.simulate(mm, vm, t, x)
    g3 = models.simulate(mm, vm, t, x, accuracy=0.25)
    assert np.sqrt(np.mean((g1 - g3) ** 2)) / np.sqrt(np.mean(g3 ** 2)) < 2e-3


def test_cost_does_not_depend_on_stiffness():
    t, x = sine(0.02, 1.0, cycles=10, points_per_cycle=1000)
    m = models.get_model("maxwell+valve_lag")
    times = []
    for k in (1e6, 1e10):
        vals = {**LAW, "k_s": k, "tau_lag": 0.01}
        models.simulate(m, vals, t[:100], x[:100])
        t0 = time.perf_counter()
        models.simulate(m, vals, t, x)
        times.append(time.perf_counter() - t0)
    assert max(times) < 3 * min(times) + 0.05


def test_valve_lag_needs_a_series_spring():
    with pytest.raises(ModelError, match="series stiffness"):
        models.get_model("dashpot").extend("valve_lag").compile()


def test_a_lag_far_shorter_than_the_samples_is_not_resolved_in_time_and_stays_accurate():
    """A fit that drives tau_lag to its lower bound (0.1 ms) once paid for sub-steps of
    33 us over every slow test; the sub-step now stops at H_LAG_MIN.  The force stays within
    5e-4 (RMS, each test) of a step of tau / 30 at 0.1, 1 and 15 Hz, 100 points per cycle (the
    prepared tests of a fit): less than a third of what a third of the time constant gives at
    tau = 3 ms on the 15 Hz test, where the floor does not act."""
    from dampfit.models.simulation import H_LAG_MIN, compiled, internal_step
    m = models.get_model("maxwell+valve_lag")

    def error(vals, t, x):
        ref = models.simulate(m, vals, t, x, h_max=vals["tau_lag"] / 30)
        F = models.simulate(m, vals, t, x)
        return np.sqrt(np.mean((F - ref) ** 2)) / np.sqrt(np.mean(ref ** 2))

    fast = sine(0.002, 15.0, cycles=3, points_per_cycle=100)
    for tau in (1e-4, 3e-4):
        vals = {**LAW, "k_s": 1e7, "tau_lag": tau}
        assert internal_step(compiled(m, vals)) == H_LAG_MIN
        assert internal_step(compiled(m, vals), accuracy=0.5) == 0.5 * H_LAG_MIN
        for amp, f in ((0.05, 0.1), (0.02, 1.0)):
            assert error(vals, *sine(amp, f, cycles=3, points_per_cycle=100)) < 1e-4, (tau, f)
        assert error(vals, *fast) < 5e-4, tau
    # a longer lag keeps a third of its time constant, and its error on the fast test is
    # the scheme's own (2.5e-3)
    vals = {**LAW, "k_s": 1e7, "tau_lag": 3e-3}
    assert internal_step(compiled(m, vals)) == pytest.approx(1e-3)
    assert error(vals, *fast) > 3 * 5e-4
