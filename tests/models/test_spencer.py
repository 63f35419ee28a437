"""Spencer's modified Bouc-Wen MR damper (models.elements.Spencer, kernel.sp_advance): an
analytical result (without its Bouc-Wen element the model is linear: two dashpots and a
spring, a closed-form complex stiffness), an independent scipy Radau integration in time,
convergence on halving the sample step and on halving the internal step, a pre-yield branch
a hundred times stiffer integrated at the same cost and as accurately, dissipation of the
loop, the stepper, the C port in the FMU, the Modelica text and the refusals."""
import math
import shutil
import time

import numpy as np
import pytest

from dampfit import models
from dampfit.models.card import Card
from dampfit.models.exporters import export
from dampfit.models.params import ModelError
from dampfit.models.reference import spencer_input_reference, spencer_sine_reference

# an MR damper of about 500 N: yield ~ alpha z_y = 6e4 N/m x 6.5 mm = 390 N
MR = {"alpha_sp": 6e4, "c0_sp": 2.5e3, "k0_sp": 4e3, "c1_sp": 3e4, "a_sp": 300.0,
      "gamma_sp": 3.6e6, "beta_ratio_sp": 1.0, "n_sp": 2.0, "k1": 500.0}


def radau_force(p, t, X=0.01, f=1.0):
    """F = c1 y' + k1 x for x = X sin(2 pi f t), (y, z) by solve_ivp (Radau, tight):
    :func:`dampfit.models.reference.spencer_sine_reference`, the paper's form in y."""
    return spencer_sine_reference(p, t, X, f)


def drive(fs, seconds=3.0, X=0.01, f=1.0):
    t = np.arange(0, seconds + 0.5 / fs, 1.0 / fs)
    return t, X * np.sin(2 * np.pi * f * t)


def err(F, ref, t):
    m = t > 1.0
    return float(np.sqrt(np.mean((F[m] - ref[m]) ** 2)) / np.sqrt(np.mean(ref[m] ** 2)))


def test_without_its_bouc_wen_element_it_is_the_linear_closed_form():
    """alpha = 0: F = k1 x + c1 y' with (c0 + c1) y' = c0 x' + k0 (x - y), a linear system of
    complex stiffness K*(w) = k1 + i w c1 (k0 + i w c0) / (k0 + i w (c0 + c1))."""
    p = {**MR, "alpha_sp": 0.0}
    f, X = 2.0, 0.004
    t, x = drive(2000.0, seconds=8.0, X=X, f=f)
    F = models.simulate("spencer", p, t, x)
    om = 2 * np.pi * f
    c0, c1, k0 = p["c0_sp"], p["c1_sp"], p["k0_sp"]
    K = p["k1"] + 1j * om * c1 * (k0 + 1j * om * c0) / (k0 + 1j * om * (c0 + c1))
    # the steady response (the transient decays with (c0 + c1) / k0 = 8.1 s: fitted out)
    m = t > 4.0
    tau = (c0 + c1) / k0
    basis = np.column_stack([np.sin(om * t), np.cos(om * t), np.exp(-t / tau)])[m]
    (a, b, _), *_ = np.linalg.lstsq(basis, F[m], rcond=None)
    assert a == pytest.approx(X * K.real, rel=1e-4)
    assert b == pytest.approx(X * K.imag, rel=1e-4)


@pytest.mark.parametrize("n", [1.0, 2.0])
def test_matches_radau_and_converges_on_halving_the_step(n):
    p = dict(MR, n_sp=n, gamma_sp=MR["gamma_sp"] if n == 2 else 2.3e4)
    # the sample step and the internal step (kernel.SP_H, 2.5 ms at accuracy 1) halved together
    runs = [(drive(fs), acc) for fs, acc in ((100.0, 1.0), (200.0, 0.5), (400.0, 0.25))]
    refs = [radau_force(p, t) for (t, _), _ in runs]
    errs = [err(models.simulate("spencer", p, t, x, accuracy=acc), ref, t)
            for ((t, x), acc), ref in zip(runs, refs)]
    assert errs[0] < 5e-4 and errs[-1] < 5e-5, errs
    assert errs[0] / errs[1] > 2.5 and errs[1] / errs[2] > 2.5, errs
    # at the default internal step, whatever the sample rate: within 2e-4 of the force
    t, x = runs[-1][0]
    assert err(models.simulate("spencer", p, t, x), refs[-1], t) < 2e-4


def test_the_internal_step_does_not_move_the_answer():
    for fs in (100.0, 1000.0):
        t, x = drive(fs)
        F = models.simulate("spencer", MR, t, x)
        F2 = models.simulate("spencer", MR, t, x, accuracy=0.5)
        assert float(np.max(np.abs(F2 - F))) < 1e-3 * float(np.max(np.abs(F))), fs


def test_a_hundred_times_stiffer_pre_yield_costs_the_same():
    """alpha x 100 and gamma x 1e4 (z_y / 100: the same yield force alpha z_y, a pre-yield
    branch (alpha A + k0) / (c0 + c1) a hundred times faster: 5.5e4 1/s against 550): no
    blow-up, as close to the Radau solution, the same cost."""
    stiff = {**MR, "alpha_sp": 100 * MR["alpha_sp"], "gamma_sp": 1e4 * MR["gamma_sp"]}
    t, x = drive(200.0, seconds=30.0)
    timing = {}
    for name, p in (("mr", MR), ("stiff", stiff)):
        models.simulate("spencer", p, t, x)
        runs = []
        for _ in range(5):      # the best of five: a busy machine slows some runs, not all
            t0 = time.perf_counter()
            F = models.simulate("spencer", p, t, x)
            runs.append(time.perf_counter() - t0)
        timing[name] = min(runs)
        assert np.all(np.isfinite(F))
        short = t <= 3.0
        assert err(F[short], radau_force(p, t[short]), t[short]) < 2e-3, name
    assert timing["stiff"] < 2.0 * timing["mr"] + 5e-3, timing


def test_loop_dissipates_for_valid_parameter_sets():
    rng = np.random.default_rng(11)
    t, x = drive(400.0, seconds=2.0)
    m = t >= 1.0
    for _ in range(20):
        n = float(rng.choice([1.0, 2.0, 3.0]))
        p = {"alpha_sp": 10 ** rng.uniform(3, 6), "c0_sp": 10 ** rng.uniform(2, 4),
             "k0_sp": 10 ** rng.uniform(2, 4), "c1_sp": 10 ** rng.uniform(3, 5),
             "a_sp": 10 ** rng.uniform(0, 3), "gamma_sp": 10 ** rng.uniform(2, 5) * 100 ** (n - 1),
             "beta_ratio_sp": rng.uniform(-0.99, 1), "n_sp": n, "k1": 0.0}
        F = models.simulate("spencer", p, t, x)
        assert np.all(np.isfinite(F)), p
        W = float(np.trapezoid(F[m], x[m]))
        assert W >= -1e-6 * np.ptp(F[m]) * np.ptp(x[m]), (p, W)


def test_the_quasi_static_law_is_the_loop_s_mid_stroke_force():
    """The card's F-v law (yield alpha z_y and post-yield c0 through c1's share) against the
    simulated force at mid-stroke of a long slow stroke."""
    from dampfit.models.simulation import quasi_static_force

    spec = models.get_model("spencer").compile(MR)
    t, x = drive(400.0, seconds=3.0, X=0.02, f=0.5)
    F = models.simulate("spencer", MR, t, x)
    v = np.gradient(x, t)
    mid = (np.abs(x) < 5e-4) & (t > 1.0)
    qs = quasi_static_force(spec, v[mid]) + MR["k1"] * x[mid]
    assert np.max(np.abs(F[mid] - qs)) < 0.05 * np.max(np.abs(F))


def test_invalid_parameters_and_compositions_are_refused():
    with pytest.raises(ModelError, match=r"beta_ratio_sp = -1\.5 - is outside"):
        models.get_model("spencer").compile({"beta_ratio_sp": -1.5})
    with pytest.raises(ModelError, match="rigid model"):
        models.get_model("spencer+series_stiffness")
    with pytest.raises(ModelError, match="bouc_wen and spencer each carry their own hysteretic variable"):
        models.get_model("spencer+bouc_wen").compile({})
    # Spencer is the model's law: '+linear' replaces it, as it replaces any base law
    assert [e.name for e in models.get_model("spencer+linear").elements] == [
        "linear", "parallel_stiffness"]


def test_stepper_reproduces_simulate():
    t, x = drive(500.0, seconds=1.5)
    F = models.simulate("spencer", MR, t, x)
    st = models.Stepper("spencer", MR, x0=x[0])
    G = [st.force] + [st.step(xi, dt) for xi, dt in zip(x[1:], np.diff(t))]
    np.testing.assert_allclose(G, F, rtol=0, atol=1e-9 * np.abs(F).max())
    assert abs(st.states()["hysteretic"]) > 0


def test_modelica_text_has_the_equations(tmp_path):
    from tests.models.test_exporters import modelica_ok

    card = Card.from_values("spencer", MR, characterise=False)
    text = export(card, "modelica", tmp_path / "Spencer.mo").read_text()
    assert modelica_ok(text) == "Spencer"
    assert "sp_wd = (sp_c1 * v_d - sp_alpha * sp_z - sp_k0 * sp_w) / (sp_c0 + sp_c1);" in text
    assert "f = f_damp + k_parallel * x + f_parallel + sp_c1 * (v_d - sp_wd);" in text
    assert 'parameter Real sp_gamma(unit = "") = 3600000' in text


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc on this machine")
def test_fmu_of_a_spencer_card_matches_simulate(tmp_path):
    from fmpy.validation import validate_fmu

    from tests.models.test_exporters import run_fmu_lowlevel

    card = Card.from_values("spencer", MR, characterise=False)
    p = export(card, "fmu", tmp_path / "spencer.fmu")
    assert validate_fmu(str(p)) == []
    t, x = drive(500.0, seconds=2.0)
    model, values = card.build()
    ref = models.simulate(model, values, t, x)
    got = run_fmu_lowlevel(p, t, x)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    ref2 = models.simulate(model, {**values, "alpha_sp": 9e4}, t, x)
    got2 = run_fmu_lowlevel(p, t, x, start={"alpha_sp": 9e4})
    assert math.isclose(float(np.abs(got2 - ref2).max()), 0.0, abs_tol=1e-9 * np.abs(ref2).max())


# -- the control input (the paper's form: alpha, c0, c1 affine in a filtered input) ----------
# per unit input (the paper's per volt, scaled to this damper), the filter of the paper
MRU = {**MR, "alpha_b_sp": 8e4, "c0_b_sp": 3e3, "c1_b_sp": 2e4, "eta_sp": 190.0}
# the command: 0.25, a step to 1.5 at 1.2 s and back to 0 at 2 s (ramps of 5 ms, which every
# sample rate below resolves, so that halving the step does not change the input)
CMD_T = np.array([0.0, 1.2, 1.205, 2.0, 2.005, 10.0])
CMD_V = np.array([0.25, 0.25, 1.5, 1.5, 0.0, 0.0])


def command(t):
    return np.interp(t, CMD_T, CMD_V)


def test_a_constant_input_is_the_operating_point_of_the_affine_laws():
    """At a constant input u the model is the one-point model with alpha = alpha_a + alpha_b u,
    c0 and c1 likewise (the filter at rest: u = v from the start), to rounding."""
    u = 0.8
    t, x = drive(1000.0)
    got = models.simulate("spencer", MRU, t, x, control=u)
    one = {**MR, "alpha_sp": MR["alpha_sp"] + 8e4 * u, "c0_sp": MR["c0_sp"] + 3e3 * u,
           "c1_sp": MR["c1_sp"] + 2e4 * u}
    ref = models.simulate("spencer", one, t, x)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    # and without an input the slopes are multiplied by u = 0: the model at alpha_a
    np.testing.assert_allclose(models.simulate("spencer", MRU, t, x),
                               models.simulate("spencer", MR, t, x), rtol=0, atol=1e-9 * 2e3)


@pytest.mark.slow
def test_an_input_step_through_its_filter_matches_radau_and_converges():
    """A command stepped up and down during a sine stroke: the kernel (TR-BDF2, each stage's
    coefficients at the exactly filtered input of its time) against scipy's Radau on (y, z, u)
    in the paper's form, and on halving the sample step."""
    fs = 2000.0
    t, x = drive(fs, seconds=2.5)
    got = models.simulate("spencer", MRU, t, x, control=command(t))
    ref = spencer_input_reference(MRU, t, 0.01, 1.0, command)
    m = t > 0.5       # the start: the kernel starts at rest, the sine with its full speed
    assert err(got, ref, t + 0.5) < 3e-5
    assert np.abs(got[m] - ref[m]).max() < 1e-3 * np.abs(ref).max()
    # the filtered input against its closed form: a ramp of rate s over T from u = v0 ends at
    # v1 - s (1 - e^(-eta T)) / eta, then relaxes as e^(-eta t)
    eta, s_, T = 190.0, 1.25 / 0.005, 0.005
    rec = models.simulate("spencer", MRU, t, x, control=command(t), states=True)
    i = np.searchsorted(t, 1.205)
    assert rec.control_input[i] == pytest.approx(1.5 - s_ * (-math.expm1(-eta * T)) / eta,
                                                 rel=1e-9)
    k = np.searchsorted(t, 1.205 + 0.01)
    gap = s_ * (-math.expm1(-eta * T)) / eta * math.exp(-eta * (t[k] - 1.205))
    assert rec.control_input[k] == pytest.approx(1.5 - gap, rel=1e-9)
    np.testing.assert_allclose(rec.force, got, rtol=0, atol=1e-9 * np.abs(got).max())
    t2, x2 = drive(2 * fs, seconds=2.5)
    got2 = models.simulate("spencer", MRU, t2, x2, control=command(t2))
    assert np.abs(got2[::2][m] - got[m]).max() < 2e-3 * np.abs(got).max()


def test_a_stiff_filter_costs_the_same_and_tends_to_no_filter():
    t, x = drive(2000.0, seconds=2.5)
    u = command(t)
    base = models.simulate("spencer", {**MRU, "eta_sp": 0.0}, t, x, control=u)
    times = {}
    for eta in (190.0, 1e6):
        t0 = time.perf_counter()
        for _ in range(3):
            f = models.simulate("spencer", {**MRU, "eta_sp": eta}, t, x, control=u)
        times[eta] = time.perf_counter() - t0
    assert np.all(np.isfinite(f))
    assert np.abs(f - base).max() < 2e-3 * np.abs(base).max()   # a 1 us lag
    assert times[1e6] < 3.0 * times[190.0] + 0.05


def test_the_stepper_follows_the_input_as_simulate_does():
    t, x = drive(1000.0, seconds=2.5)
    u = command(t)
    ref = models.simulate("spencer", MRU, t, x, control=u)
    st = models.Stepper("spencer", MRU, x0=x[0], control=u[0])
    got = [st.force] + [st.step(x[k], t[k] - t[k - 1], control=u[k]) for k in range(1, len(t))]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


@pytest.mark.slow
def test_the_fmu_has_the_control_input_and_matches_simulate(tmp_path):
    from fmpy import read_model_description

    from tests.models.test_exporters import run_fmu_lowlevel

    card = Card.from_values("spencer", MRU, characterise=False)
    p = export(card, "fmu", tmp_path / "spencer_u.fmu")
    md = read_model_description(str(p))
    var = {v.name: v for v in md.modelVariables}
    assert var["control_input"].causality == "input"
    t, x = drive(500.0, seconds=2.5)
    u = command(t)
    model, values = card.build()
    ref = models.simulate(model, values, t, x, control=u)
    got = run_fmu_lowlevel(p, t, x, start={"control_input": u[0]}, inputs={"control_input": u})
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_modelica_has_the_input_and_its_filter_when_the_coefficients_follow_it(tmp_path):
    from tests.models.test_exporters import modelica_ok

    card = Card.from_values("spencer", MRU, characterise=False)
    text = export(card, "modelica", tmp_path / "SpencerU.mo").read_text()
    assert modelica_ok(text) == "SpencerU"
    assert "Modelica.Blocks.Interfaces.RealInput u_cmd" in text
    assert "der(sp_u) = -sp_eta * (sp_u - u_cmd);" in text
    assert "sp_al = max(sp_alpha + sp_alpha_b * sp_u, 0);" in text
    assert "sp_wd = (sp_c1u * v_d - sp_al * sp_z - sp_k0 * sp_w) / (sp_c0u + sp_c1u);" in text
    assert "f = f_damp + k_parallel * x + f_parallel + sp_c1u * (v_d - sp_wd);" in text
    assert "parameter Real sp_eta(unit = \"1/s\") = 190" in text
    # a one-point card has no input to connect
    one = export(Card.from_values("spencer", MR, characterise=False), "modelica",
                 tmp_path / "Spencer1.mo").read_text()
    assert "u_cmd" not in one


def test_the_implicit_stage_is_the_root_of_its_residual_also_where_z_is_saturated():
    """kernel.sp_stage against scipy's brentq on its residual
    R(w) = (w - aw) / q - (c1 x' - alpha z(w) - k0 w) / (c0 + c1), z(w) by bw_stage, over
    stages drawn at random (dissipative sets, Spencer's n = 2), a third of them starting on
    the yield surface |az| = z_y and travelling further along it (the saturated hysteretic
    force, where the root lies on the bounding line and a step lands on it to within
    rounding): the same root to rounding."""
    from scipy.optimize import brentq

    from dampfit.models.kernel import bw_stage, sp_stage

    rng = np.random.default_rng(5)
    n = 2.0
    for i in range(600):
        A = 10 ** rng.uniform(1, 3)
        gam = 10 ** rng.uniform(3, 12)            # the |w'| term
        bet = gam * rng.uniform(-1, 1)            # the w' term (dissipative: gam >= |bet|)
        zy = math.sqrt(A / (gam + bet))
        al = 10 ** rng.uniform(3, 8)
        k0 = 10 ** rng.uniform(0, 4)
        dd = 10 ** rng.uniform(3, 6)
        q = 10 ** rng.uniform(-5, -3)
        aw = rng.uniform(-1, 1) * 1e-2
        c1xd = rng.uniform(-1, 1) * dd * 0.2
        az = (rng.choice([-1.0, 1.0]) * zy) if i % 3 == 0 else rng.uniform(-1, 1) * zy

        def R(w, aw=aw, az=az, q=q, c1xd=c1xd, al=al, k0=k0, dd=dd, A=A, gam=gam, bet=bet):
            b = w - aw
            z = bw_stage(az, b, 1.0 if b >= 0 else -1.0, A, gam, bet, n, az)
            return b / q - (c1xd - al * z - k0 * w) / dd

        zb = max(abs(az), zy)
        slope, base = 1.0 / q + k0 / dd, aw / q + c1xd / dd
        lo, hi = (base - al * zb / dd) / slope, (base + al * zb / dd) / slope
        span = abs(hi - lo) + 1e-12
        pad = 1e-9 * span + 1e-12 * (abs(lo) + abs(hi))   # a root on a bound, to rounding
        want = brentq(R, lo - pad, hi + pad, xtol=1e-18 * span + 1e-300, rtol=1e-15,
                      maxiter=500)
        got, _z = sp_stage(aw, az, q, c1xd, al, k0, dd, A, gam, bet, n)
        assert got == pytest.approx(want, rel=1e-11, abs=1e-12 * span), (i, A, gam, bet, az)
