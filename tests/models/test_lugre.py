"""LuGre friction through a free play (models.elements.LuGre, kernel.lg_advance): against an
independent scipy integration in time (the bristle equation with the contact's opening and
closing found as events), Dahl's closed-form loop, convergence on halving the sample step, no
blow-up nor extra cost when the bristles are extremely stiff, dissipation, the stepper, the
Modelica text, the FMU's C port, the card's quasi-static law and a fit that recovers it."""
import math
import shutil
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from dampfit import models
from dampfit.models.card import Card
from dampfit.models.exporters import export
from dampfit.models.params import ModelError

DEV = {"sigma0_lg": 2e6, "fc_lg": 1000.0, "fs_lg": 1600.0, "vs_lg": 0.01, "play_lg": 1e-3,
       "sigma2": 500.0}


def level(p, v):
    e = np.exp(-(v / p["vs_lg"]) ** 2)
    g = p["fc_lg"] + (p["fs_lg"] - p["fc_lg"]) * e
    if "fc_lg_compression" in p:
        gc = p["fc_lg_compression"] + (p["fs_lg_compression"] - p["fc_lg_compression"]) * e
        g = np.where(np.asarray(v) < 0, gc, g)
    return g


def reference_force(p, t, X, f):
    """F = sigma0 z + sigma2 x' for x = X sin(2 pi f t), integrated in time by scipy (LSODA,
    tight tolerances) piece by piece: in contact z' = x' - sigma0 |x'| z / g(x') with the
    slider following the rod, the contact opening where z crosses zero against the motion; in
    the gap z = 0 and the slider at rest until |x - s| reaches the play.  Returns the force at
    the sample times ``t``."""
    w = 2 * np.pi * f
    s0, b = p["sigma0_lg"], p.get("play_lg", 0.0)

    def x_of(tt):
        return X * np.sin(w * tt)

    def v_of(tt):
        return X * w * np.cos(w * tt)

    out = np.zeros_like(t)
    t0, side, z, s = 0.0, 0.0, 0.0, 0.0     # slider centred in its play, at rest
    end = t[-1]
    while t0 < end:
        if side == 0.0:
            # the gap: the first time |x - s| reaches b on either side (bracketed on a fine
            # grid, then solved by brentq)
            grid = np.linspace(t0, end, 2 + int((end - t0) * 4000))
            cands = []
            for sgn in (1.0, -1.0):
                def hit(tt, sgn=sgn, s=s):
                    return sgn * (x_of(tt) - s) - b
                vals = hit(grid)
                after = np.nonzero(vals[1:] > 0)[0]
                if after.size:
                    i = after[0] + 1
                    lo, hi = grid[i - 1], grid[i]
                    cands.append((lo if hit(lo) >= 0 else brentq(hit, lo, hi, xtol=1e-15), sgn))
            t1, new_side = min(cands) if cands else (end, 0.0)
            m = (t >= t0) & (t <= t1)
            out[m] = p["sigma2"] * v_of(t[m])
            t0, side, z = t1, new_side, 0.0
            continue

        def rhs(tt, y):
            v = v_of(tt)
            return [v - s0 * abs(v) * y[0] / level(p, v)]

        def opens(tt, y):
            return y[0]
        opens.terminal = True
        opens.direction = -side
        sol = solve_ivp(rhs, (t0, end), [z + 1e-300 * side], method="LSODA", rtol=1e-11,
                        atol=1e-15, dense_output=True, events=opens, max_step=1e-3)
        t1 = sol.t_events[0][0] if sol.t_events[0].size else end
        m = (t >= t0) & (t <= t1)
        out[m] = s0 * sol.sol(t[m])[0] + p["sigma2"] * v_of(t[m])
        s = x_of(t1) - side * b      # the slider rests where the rod leaves it
        t0, side, z = t1, 0.0, 0.0
    return out


def drive(fs, seconds=2.5, X=0.01, f=1.0):
    t = np.arange(0, seconds + 0.5 / fs, 1.0 / fs)
    return t, X * np.sin(2 * np.pi * f * t)


def rel(F, ref, t):
    m = t > 0.5
    return float(np.sqrt(np.mean((F[m] - ref[m]) ** 2)) / np.sqrt(np.mean(ref[m] ** 2)))


@pytest.mark.parametrize("play", [0.0, 1e-3])
def test_matches_an_independent_integration_and_converges_on_halving_the_step(play):
    p = dict(DEV, play_lg=play)
    errs = []
    for fs in (250.0, 500.0, 1000.0):
        t, x = drive(fs)
        F = models.simulate("lugre_play", p, t, x)
        errs.append(rel(F, reference_force(p, t, 0.01, 1.0), t))
    assert errs[-1] < 2e-3, errs
    # second order: each halving cuts the error by about four (never by less than 2.5)
    assert errs[0] / errs[1] > 2.5 and errs[1] / errs[2] > 2.5, errs


def test_dahl_loop_in_closed_form():
    # F_s = F_c: Dahl's model, exponent 1; through the play the steady loop of x = X sin is,
    # on the way down from x = X: the bristles unload from z_top over the travel
    # d* = z_g ln(1 + z_top / z_g), the rod crosses 2 p at zero force, then
    # z = -z_g (1 - exp(-(x_c - x) / z_g)) with x_c = X - d* - 2 p (z_g = F_c / sigma0)
    p = dict(DEV, fs_lg=1000.0, sigma2=10.0)   # (the law's least slope: taken off below)
    X, b, zg = 0.01, p["play_lg"], p["fc_lg"] / p["sigma0_lg"]
    t, x = drive(4000.0, seconds=3.0)
    F = models.simulate("lugre_play", p, t, x) - 10.0 * X * 2 * np.pi * np.cos(2 * np.pi * t)
    # the top of the loop, loaded from the contact on the way up (x_c' = -x_c, by symmetry):
    # z_top = z_g (1 - exp(-(X + x_c) / z_g)), implicit through d*: a fixed point
    z_top = zg
    for _ in range(50):
        z_top = zg * (1 - math.exp(-(2 * X - 2 * b - zg * math.log1p(z_top / zg)) / zg))
    d_star = zg * math.log1p(z_top / zg)
    x_c = X - d_star - 2 * b
    down = (t > 2.25) & (t < 2.75)          # x from X to -X
    xx = x[down]
    expect = np.where(xx > X - d_star,
                      p["sigma0_lg"] * (-zg + (z_top + zg) * np.exp(-(X - xx) / zg)),
                      np.where(xx > x_c, 0.0,
                               -p["fc_lg"] * (1 - np.exp(-(x_c - xx) / zg))))
    assert np.abs(F[down] - expect).max() < 2e-3 * p["fc_lg"]
    assert abs(F[down].max() - p["sigma0_lg"] * z_top) < 1e-3 * p["fc_lg"]


def test_stiff_bristles_neither_blow_up_nor_cost_more():
    t, x = drive(1000.0)
    models.simulate("lugre_play", DEV, t, x)  # compiled
    stiff = dict(DEV, sigma0_lg=1e12)
    t0 = time.perf_counter()
    for _ in range(5):
        models.simulate("lugre_play", DEV, t, x)
    mild = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(5):
        F = models.simulate("lugre_play", stiff, t, x)
    hard = time.perf_counter() - t0
    assert np.all(np.isfinite(F))
    v = np.gradient(x, t)
    # rigid bristles: the friction is the Stribeck level at once after the contact
    assert np.abs(F).max() <= DEV["fs_lg"] * (1 + 1e-9) + 1.01 * DEV["sigma2"] * np.abs(v).max()
    assert hard < 3.0 * mild + 0.05, (hard, mild)


def test_loop_dissipates_for_random_parameter_sets():
    rng = np.random.default_rng(11)
    t, x = drive(1000.0, seconds=2.0)
    m = t >= 1.0
    for _ in range(25):
        fc = 10 ** rng.uniform(1, 4)
        p = {"sigma0_lg": 10 ** rng.uniform(4, 9), "fc_lg": fc, "fs_lg": fc * rng.uniform(1, 3),
             "vs_lg": 10 ** rng.uniform(-4, -1), "play_lg": rng.uniform(0, 3e-3),
             "sigma2": 10 ** rng.uniform(1, 3)}
        F = models.simulate("lugre_play", p, t, x)
        W = float(np.trapezoid(F[m], x[m]))
        assert W >= -1e-6 * np.ptp(F[m]) * np.ptp(x[m]), (p, W)


def test_the_quasi_static_law_is_the_stribeck_curve():
    model = models.get_model("lugre_play")
    spec = model.compile(DEV)
    v = np.array([-0.2, -0.01, -1e-4, 1e-4, 0.005, 0.01, 0.2])
    from dampfit.models.simulation import quasi_static_force

    expect = np.sign(v) * level(DEV, v) + DEV["sigma2"] * v
    np.testing.assert_allclose(quasi_static_force(spec, v), expect, rtol=1e-12)


def test_invalid_compositions_are_refused():
    with pytest.raises(ModelError, match="rigid model"):
        models.get_model("maxwell+lugre")
    with pytest.raises(ModelError, match="own hysteretic variable"):
        models.get_model("bouc_wen+lugre").compile({})


def test_stepper_reproduces_simulate():
    t, x = drive(1000.0, seconds=1.5)
    F = models.simulate("lugre_play", DEV, t, x)
    st = models.Stepper("lugre_play", DEV, x0=x[0])
    G = [st.force] + [st.step(xi, dt) for xi, dt in zip(x[1:], np.diff(t))]
    np.testing.assert_allclose(G, F, rtol=0, atol=1e-9 * np.abs(F).max())


def test_modelica_text_has_the_element(tmp_path):
    from tests.models.test_exporters import modelica_ok

    card = Card.from_values("lugre_play", DEV, characterise=False)
    text = export(card, "modelica", tmp_path / "FD.mo").read_text()
    assert modelica_ok(text) == "FD"
    assert "der(lg_z) = if lg_side <> 0 then v_d - lg_sigma0 * abs(v_d) * lg_z / lg_g" in text
    assert "reinit(lg_z, 0);" in text and "reinit(lg_e, -lg_play);" in text
    assert "f = f_damp + k_parallel * x + f_parallel + lg_sigma0 * lg_z;" in text
    assert 'parameter Real lg_play(unit = "m") = 0.001' in text


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc on this machine")
def test_fmu_of_a_lugre_card_matches_simulate(tmp_path):
    from fmpy.validation import validate_fmu

    from tests.models.test_exporters import run_fmu_lowlevel

    card = Card.from_values("lugre_play", DEV, characterise=False)
    p = export(card, "fmu", tmp_path / "fd.fmu")
    assert validate_fmu(str(p)) == []
    t, x = drive(1000.0, seconds=2.0)
    model, values = card.build()
    ref = models.simulate(model, values, t, x)
    got = run_fmu_lowlevel(p, t, x)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    ref2 = models.simulate(model, {**values, "play_lg": 2e-3}, t, x)
    got2 = run_fmu_lowlevel(p, t, x, start={"play_lg": 2e-3})
    assert float(np.abs(got2 - ref2).max()) <= 1e-9 * np.abs(ref2).max()


def test_a_fit_recovers_the_device_from_independently_made_loops():
    """Loops made by the scipy reference (not the kernel) at two amplitudes and two
    frequencies, with noise and a load-cell offset: ``lugre_play`` recovers every parameter."""
    from dampfit.bench.campaign import Campaign, Excitation, Test
    from dampfit.fitting.identify import identify

    truth = {"sigma0_lg": 3e6, "fc_lg": 2000.0, "fs_lg": 2800.0, "vs_lg": 0.004,
             "play_lg": 0.5e-3, "sigma2": 2000.0}
    rng = np.random.default_rng(5)
    tests = []
    for X, f in ((0.004, 0.5), (0.01, 0.5), (0.004, 2.0), (0.01, 1.0)):
        t = np.arange(0.0, 3.0 / f, 1.0 / 500.0)
        ref = reference_force(truth, t, X, f)
        force = ref + 150.0 + rng.normal(0.0, 20.0, t.size)
        x = X * np.sin(2 * np.pi * f * t) + rng.normal(0.0, 2e-6, t.size)
        tests.append(Test(f"x{X * 1e3:g}mm-{f:g}hz", t, x, force,
                          nominal=Excitation(X, f, 2 * np.pi * f * X, 0.0),
                          evaluated=(1.0 / f, t[-1])))
    fit = identify(Campaign(tests), "lugre_play", progress=False)
    assert fit.metrics["nrmse"] < 0.02
    for k, v in truth.items():
        tol = 0.10 if k == "vs_lg" else 0.05
        assert fit.values[k] == pytest.approx(v, rel=tol), (k, fit.values[k])


def test_on_the_vehicle_it_is_its_bristles_behind_its_play():
    """In the linear vehicle a LuGre device is, in small motion, its bristle spring sigma0
    behind its free play (its friction locked at rest), as a friction damper on its series
    spring is."""
    from dampfit.vehicle.model import yaw_damper

    d = yaw_damper("lugre_play", DEV, "fd")
    assert d.k_s == DEV["sigma0_lg"] and d.play == DEV["play_lg"]
    assert d.c0 > 1e3 * DEV["sigma2"]          # locked: the sliding law's step at rest


ASYM = {**DEV, "fc_lg_compression": 700.0, "fs_lg_compression": 1100.0}


def test_levels_per_direction_match_the_independent_integration_and_converge():
    errs = []
    for fs in (250.0, 500.0, 1000.0):
        t, x = drive(fs)
        F = models.simulate("lugre_play_asymmetric", ASYM, t, x)
        errs.append(rel(F, reference_force(ASYM, t, 0.01, 1.0), t))
    assert errs[-1] < 2e-3, errs
    assert errs[0] / errs[1] > 2.5 and errs[1] / errs[2] > 2.5, errs
    from dampfit.models.simulation import quasi_static_force

    spec = models.get_model("lugre_play_asymmetric").compile(ASYM)
    v = np.array([-0.1, -0.005, 0.005, 0.1])
    np.testing.assert_allclose(quasi_static_force(spec, v),
                               np.sign(v) * level(ASYM, v) + ASYM["sigma2"] * v, rtol=1e-12)
    with pytest.raises(ModelError, match="goes with lugre"):
        models.get_model("bingham+lugre_asymmetry").compile({})


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc on this machine")
def test_fmu_and_modelica_of_the_levels_per_direction(tmp_path):
    from tests.models.test_exporters import modelica_ok, run_fmu_lowlevel

    card = Card.from_values("lugre_play_asymmetric", ASYM, characterise=False)
    text = export(card, "modelica", tmp_path / "FA.mo").read_text()
    assert modelica_ok(text) == "FA" and "else lg_fc_c + (lg_fs_c - lg_fc_c)" in text
    p = export(card, "fmu", tmp_path / "fa.fmu")
    t, x = drive(1000.0, seconds=2.0)
    model, values = card.build()
    ref = models.simulate(model, values, t, x)
    got = run_fmu_lowlevel(p, t, x)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
