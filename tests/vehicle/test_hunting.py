"""What a card means for the vehicle (models/vehicle.py, `dampfit vehicle`): the linear lateral
stability of seed 003's coach against closed forms and the paper, the damper's own dynamics,
and the curve transition through the nonlinear kernel."""
from dataclasses import replace

import numpy as np
import pytest

from dampfit import vehicle as V
from dampfit.vehicle import assembly as VA
from dampfit.vehicle import hunting as VS

SPEEDS = np.arange(20.0, 250.0, 2.0)
BIL = {"c1_rebound": 200e3, "v_knee_rebound": 0.1, "c2_rebound": 20e3,
       "c1_compression": 200e3, "v_knee_compression": 0.1, "c2_compression": 20e3}


@pytest.fixture(scope="module")
def coach():
    return V.load_vehicle("coach-003")


def linear(c, k_s=30e6):
    return V.yaw_damper("maxwell+linear", {"k_s": k_s, "c": c})


def vcrit(veh, damper, amplitude=None):
    return V.stability(veh, damper, SPEEDS, amplitude).critical_speed


@pytest.mark.parametrize("conicity", [0.05, 0.15, 0.3])
def test_free_wheelset_runs_at_klingels_wavelength(coach, conicity):
    veh = V.override(coach, conicity)
    for speed in (2.0, 5.0):
        lam = np.linalg.eigvals(V.free_wheelset_matrix(veh, speed))
        f = lam[lam.imag > 1e-9].imag.min() / (2 * np.pi)   # the kinematic oscillation
        assert speed / f == pytest.approx(2 * np.pi * np.sqrt(veh.b * veh.r0 / conicity),
                                          rel=0.01)


def test_coach_without_yaw_dampers_hunts_near_the_papers_speed(coach):
    # seed 003, straight track: 61.7 m/s.  It passed before with the creep coefficients
    # swapped (55.6 m/s); with them right and no gravitational stiffness the coach hunts at
    # 54.6 m/s; the preset's assumed circular-arc contact (gravitational stiffness less the
    # spin creep's offset) brings it to 61.5 m/s (61.8 with the arcs' roll taken as lambda y / b
    # and a 0.37 m tread; the arcs' own roll is delta0 y / (b - delta0 r0)).  The agreement rests
    # on that assumption (see the sensitivity table), not on the model alone.
    st = V.stability(coach, None, SPEEDS)
    assert st.critical_speed == pytest.approx(61.7, rel=0.15)
    assert st.mode == "bogie hunting"
    assert 2.5 < st.frequency < 4.5
    assert st.shares["carbody"] < 0.2
    coned = V.stability(replace(coach, wheel_profile_radius=None), None, SPEEDS)
    assert coned.critical_speed < st.critical_speed - 3.0


def test_yaw_dampers_raise_the_critical_speed_in_order(coach):
    v0 = vcrit(coach, None)
    v20 = vcrit(coach, linear(20e3))
    v200 = vcrit(coach, linear(200e3))
    assert v0 < v20 < v200
    # seed 003 reaches 118.4 m/s with its nonlinear contact and flexible track; the linear
    # model with rigid track and the assumed layout and contact gets to 87.9 m/s
    assert v200 > 1.25 * v0


def test_series_stiffness_acts_as_the_physics_says(coach):
    # the series spring adds a dynamic yaw stiffness k'(w) = k (w tau)^2 / (1 + (w tau)^2) at
    # the hunting frequency, which stabilises the bogie: a rigid rod (no spring) gives less;
    # a very soft spring transmits little of the damper and falls back towards no damper
    rigid = vcrit(coach, V.yaw_damper("dashpot", {**BIL, "v_knee_rebound": 2.0,
                                                  "v_knee_compression": 2.0}))
    k30 = vcrit(coach, linear(200e3, 30e6))
    k10 = vcrit(coach, linear(200e3, 10e6))
    soft = vcrit(coach, linear(200e3, 0.2e6))
    none = vcrit(coach, None)
    assert rigid < k30 < k10
    assert none < soft < k10
    assert soft - none < 0.5 * (k10 - none)


def test_degressive_and_linear_coincide_at_small_amplitude_and_part_at_large(coach):
    lin = linear(200e3)
    deg = V.yaw_damper("maxwell", {"k_s": 30e6, **BIL})
    assert vcrit(coach, deg) == pytest.approx(vcrit(coach, lin), rel=1e-3)
    # at the hunting amplitude the law is linearised by its describing function: below the
    # knee (0.1 m/s) the two are the same damper; beyond it the degressive one damps less
    assert vcrit(coach, deg, 0.007) == pytest.approx(vcrit(coach, lin, 0.007), rel=0.01)
    # (30 mm is beyond the flange clearance: `dampfit vehicle --amplitude` refuses it; here it
    # only shows the describing function at work)
    big_l, big_d = vcrit(coach, lin, 0.03), vcrit(coach, deg, 0.03)
    assert big_d < 0.95 * big_l
    # each limit-cycle candidate is linearised at its own amplitude: the speed falls steadily
    # with the amplitude (it stuck at 81.7 m/s from 20 to 30 mm where a carbody mode, least
    # damped at rest, was scaled instead of the bogie mode that hunts)
    assert vcrit(coach, deg, 0.02) > big_d + 3.0
    assert big_l == pytest.approx(vcrit(coach, lin), rel=1e-3)  # a linear law: no amplitude


def test_describing_function_of_a_bilinear_law():
    d = V.yaw_damper("maxwell", {"k_s": 30e6, **BIL})
    assert d.c_eq(0.05) == pytest.approx(200e3, rel=1e-6)      # below the knee
    # far above the knee: c2 + (c1 - c2) * (4 / pi) v_k / v_a, less a small correction
    va = 2.0
    approx = 20e3 + 180e3 * 0.1 * 4 / (np.pi * va)
    assert d.c_eq(va) == pytest.approx(approx, rel=0.01)


@pytest.mark.slow   # ~20 s: three limit-cycle candidates iterated at each amplitude
def test_free_play_is_a_dead_zone_in_series(coach):
    """The spring with its play: the dead-zone describing function (against the first
    harmonic computed by quadrature), nothing carried at rest, engaging with amplitude
    towards the same card without play."""
    d = V.yaw_damper("maxwell+linear+backlash", {"k_s": 30e6, "c": 200e3, "play": 1e-3})
    assert d.play == pytest.approx(1e-3)
    th = (np.arange(4096) + 0.5) * (2 * np.pi / 4096)
    for X in (1.2e-3, 2e-3, 5e-3, 50e-3):
        x = X * np.sin(th)
        f = 30e6 * np.sign(x) * np.maximum(np.abs(x) - 1e-3, 0.0)
        assert d.k_eq(X) == pytest.approx(np.mean(f * np.sin(th)) * 2 / X, rel=1e-4)
    assert d.k_eq(0.9e-3) == 0.0 and d.k_eq(2e-3) == pytest.approx(0.391 * 30e6, rel=1e-3)
    v0 = vcrit(coach, None)
    assert vcrit(coach, d) == pytest.approx(v0, abs=0.05)      # at rest: disconnected
    nop = linear(200e3)
    v_big = vcrit(coach, d, amplitude=0.2)
    # partly engaged, the play acts as a softer spring (k_eq between 0 and k_s), and a softer
    # series spring raises this coach's critical speed (as 10 MN/m does against 30 MN/m)
    st = V.stability(coach, d, SPEEDS, 0.01)
    assert 0.0 < st.k_eq < 30e6 and st.critical_speed > v0
    assert v_big == pytest.approx(vcrit(coach, nop, amplitude=0.2), rel=0.03)
    with pytest.raises(VS.ModelError, match="needs a series stiffness"):
        V.yaw_damper("dashpot+backlash", {"play": 1e-3})


def test_a_gas_spring_is_yaw_stiffness_across_the_damper(coach):
    """k_gas acts across the whole damper: n d_y^2 k_gas of yaw stiffness between frame and
    body (it was ignored); without it the same card is no yaw damper at all."""
    soft = V.yaw_damper("dashpot+linear+gas_spring", {"c": 10.0, "k_gas": 0.0, "f_gas": 0.0})
    stiff = V.yaw_damper("dashpot+linear+gas_spring", {"c": 10.0, "k_gas": 1e6, "f_gas": 0.0})
    assert stiff.k_par == 1e6 and soft.k_par == 0.0
    A0 = V.system_matrix(coach, 50.0, soft)
    A1 = V.system_matrix(coach, 50.0, stiff)
    dK = -(A1 - A0)[VA.NQ + VA.ipb(0), VA.ipb(0)] * coach.I_b   # -M^-1 K, the frame's yaw
    assert dK == pytest.approx(coach.n_dampers * coach.dy ** 2 * 1e6, rel=1e-9)
    v0 = vcrit(coach, None)
    assert vcrit(coach, soft) == pytest.approx(v0, abs=0.1)
    assert vcrit(coach, stiff) > v0 + 5.0


def test_sensitivity_and_band_follow_the_card(coach):
    d = linear(200e3)
    vc = vcrit(coach, d)
    sens = V.sensitivity(coach, d, vc, ["c", "k_s"])
    assert sens["c"] > 0            # more damping, more speed
    assert sens["k_s"] < 0          # a stiffer rod, less (see the test above)
    band = V.speed_band(vc, sens, d, {"c": 0.05 * 200e3})
    assert band[0] < vc < band[1]
    assert band[1] - vc == pytest.approx(abs(sens["c"]) * 0.05 * vc, rel=1e-6)


def test_ifsd_card_lowers_the_curve_force_at_the_same_critical_speed(coach):
    vals = {"k_s": 30e6, **{**BIL, "v_knee_rebound": 0.03, "v_knee_compression": 0.03},
            "t_open": 0.45, "force_ratio": 0.35}
    ifsd = V.yaw_damper("ifsd", vals)
    closed = V.yaw_damper("ifsd", {**vals, "force_ratio": 1.0})
    assert vcrit(coach, ifsd) == pytest.approx(vcrit(coach, closed), rel=0.02)
    a = V.curve_transition(coach, ifsd, 1500.0, 80.0, 30.0)
    b = V.curve_transition(coach, closed, 1500.0, 80.0, 30.0)
    assert a.mean_force_n < 0.9 * b.mean_force_n
    assert a.transition_end_force_n < 0.6 * b.transition_end_force_n
    assert a.peak_stroke_m == pytest.approx(coach.dy * coach.lc / 1500.0, rel=1e-3)
    assert a.peak_yaw_moment_nm == pytest.approx(
        coach.n_dampers * coach.dy * a.peak_force_n)


def test_pdyd_card_lowers_the_curve_force_once_the_stroke_passes_x_h(coach):
    vals = {"k_s": 30e6, **BIL, "x_h": 0.004, "force_ratio": 0.4}
    pdyd = V.yaw_damper("pdyd", vals)
    closed = V.yaw_damper("pdyd", {**vals, "force_ratio": 1.0})
    a = V.curve_transition(coach, pdyd, 1500.0, 80.0, 30.0)   # stroke 8.2 mm > x_h
    b = V.curve_transition(coach, closed, 1500.0, 80.0, 30.0)
    assert a.transition_end_force_n < 0.6 * b.transition_end_force_n
    c = V.curve_transition(coach, pdyd, 6000.0, 80.0, 30.0)   # stroke 2 mm < x_h
    d = V.curve_transition(coach, closed, 6000.0, 80.0, 30.0)
    assert c.transition_end_force_n == pytest.approx(d.transition_end_force_n, rel=0.02)


def test_vehicle_file_errors_are_clear(tmp_path):
    bad = tmp_path / "v.toml"
    bad.write_text("name = 'x'\n[carbody]\nmass = 3\n")
    with pytest.raises(V.VehicleError, match="mass: unknown key"):
        V.load_vehicle(str(bad))
    with pytest.raises(V.VehicleError, match="neither a vehicle preset"):
        V.load_vehicle(str(tmp_path / "nope.toml"))




def test_vehicle_terms_are_made_once_and_follow_replace(coach):
    """The contact and the suspension matrices are made once per vehicle (a sweep asks for
    them at every matrix) and are what a fresh computation gives; a changed copy of the
    vehicle gets its own; the kept matrices cannot be written into.  The damper's
    quasi-static law over an array is its law point by point, bit for bit."""
    from dampfit import models
    from dampfit.models import kernel as K
    from dampfit.models.simulation import quasi_static_force

    ct = coach.contact()
    assert coach.contact() is ct and ct == coach._contact()
    other = replace(coach, conicity=0.2)
    assert other.contact() is not ct and other.contact() == other._contact()
    M, Kx, C = VA.mck(coach)
    for kept, fresh in zip((M, Kx, C), VA._make_mck(coach)):
        assert not kept.flags.writeable and np.array_equal(kept, fresh)
    assert VA.mck(coach)[1] is Kx and VA.mck(replace(coach, k1x=20e6))[1] is not Kx
    spec = models.get_model("maxwell+friction").compile({**BIL, "k_s": 30e6, "f_c": 300.0})
    v = np.random.default_rng(1).normal(0.0, 0.2, 501)
    f = quasi_static_force(spec, v)
    point = np.array([K.law_pwl(float(x), spec.law_params)[0] for x in v])
    fr = quasi_static_force(models.get_model("maxwell").compile({**BIL, "k_s": 30e6}), v)
    assert np.array_equal(fr, point) and not np.array_equal(f, point)


def test_free_play_fixed_point_is_self_consistent(coach):
    """With free play the describing function's c_eq and k_eq depend on each other through
    the mode: the fixed point returned reproduces itself (k_eq from its own mode's stroke
    within 1e-5 of k_s, c_eq within 1e-9).  The halving iteration this replaced stopped after
    60 steps 2-15 % of k_s away at partial engagement (5 mm on a 1 mm play), which moved the
    critical speed by 0.2 % there (up to 0.8 % on other plays and laws)."""
    d = V.yaw_damper("maxwell+linear+backlash", {"k_s": 30e6, "c": 200e3, "play": 1e-3})
    amp = 0.005
    for speed in (80.0, 94.0, 100.0):
        lams = VS._modes(VA.system_matrix(coach, speed, d, None, None, 0.0))[0]
        for lam0 in lams[np.argsort(-lams.real)][:3]:
            c, k, lam, _ = VS._fixed_point(coach, speed, d, amp, None, lam0)
            lams2, vecs = VS._modes(VA.system_matrix(coach, speed, d, c, None, k))
            i = int(np.argmin(np.abs(lams2 - lam)))
            v = vecs[:, i]
            scale = amp / np.abs(v[[VA.iyw(j) for j in range(4)]]).max()
            th = v[2 * VA.NQ:2 * VA.NQ + 2]
            dpsi = v[[VA.ipb(0), VA.ipb(1)]] - v[VA.IPC]
            va = abs(lams2[i]) * coach.dy * np.abs(th).max() * scale
            k_new = d.k_eq(coach.dy * np.abs(dpsi - th).max() * scale)
            assert abs(k_new - k) < 1e-5 * d.k_s
            assert d.c_eq(va) == pytest.approx(c, rel=1e-9)
