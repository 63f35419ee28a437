"""The wheel-rail side of `dampfit vehicle` (models/vehicle.py), each part against a calculation
written another way: Kalker's table and its asymptotes, the Hertz ellipse, a wheelset held by
lateral and yaw springs against its closed-form critical speed (Routh-Hurwitz), the wheel-rail
forces summed wheel by wheel, the equivalent-parameter card against its transfer function, all
unstable ranges, the flange-clearance bound of --amplitude and the sensitivity table."""
import math
from dataclasses import replace

import numpy as np
import pytest

from dampfit import vehicle as V
from dampfit.vehicle import assembly as VA


@pytest.fixture(scope="module")
def coach():
    return V.load_vehicle("coach-003")


# ---------------------------------------------------------------------------------------------
# Kalker's coefficients
# ---------------------------------------------------------------------------------------------
def test_kalker_table_values_and_interpolation():
    # table points (Kalker 1990, Table E.3, as in github.com/eve70a/CONTACT src/m_hertz.f90)
    c = V.kalker_coefficients(1.0, 0.25)
    assert (c["C11"], c["C22"], c["C23"]) == pytest.approx((4.12, 3.67, 1.47))
    c = V.kalker_coefficients(0.5, 0.5)
    assert (c["C11"], c["C22"], c["C23"]) == pytest.approx((4.83, 3.14, 1.07))
    c = V.kalker_coefficients(1 / 0.3, 0.25)                      # b/a = 0.3
    assert (c["C11"], c["C22"], c["C23"]) == pytest.approx((6.34, 6.40, 4.32))
    # the preset's contact, by hand: a/b = 1.3294 -> b/a = 0.7522, rows 0.7 and 0.8 of the
    # a > b half, then linear in nu between 0.25 and 0.5 at nu = 0.28
    g = 1 / 1.3294
    w = (g - 0.7) / 0.1
    c11_25 = 4.54 + w * (4.36 - 4.54)
    c11_50 = 5.58 + w * (5.42 - 5.58)
    c22_25 = 4.21 + w * (3.99 - 4.21)
    c22_50 = 4.67 + w * (4.39 - 4.67)
    t = (0.28 - 0.25) / 0.25
    c = V.kalker_coefficients(1.3294, 0.28)
    assert c["C11"] == pytest.approx(c11_25 + t * (c11_50 - c11_25), rel=1e-9)
    assert c["C22"] == pytest.approx(c22_25 + t * (c22_50 - c22_25), rel=1e-9)
    with pytest.raises(V.VehicleError, match=r"0\.1 <= a/b <= 10"):
        V.kalker_coefficients(0.05, 0.28)
    with pytest.raises(V.VehicleError, match=r"0 to 0\.5"):
        V.kalker_coefficients(1.0, 0.6)


def test_kalker_table_against_a_second_source():
    """Two independent checks of the transcription: (1) Kalker's asymptotes for a slender
    ellipse a/b -> 0 (Kalker 1967; the forms CONTACT uses below g = 0.1),
    C11 -> pi^2 / (4 (1 - nu)), C22 -> pi^2 / 4, within 3 % of the g = 0.1 row; (2) for
    nu = 0 the longitudinal and lateral coefficients coincide (the half-space's
    tangential compliance is isotropic when nu = 0), on every row of both halves."""
    for nu in (0.25, 0.5):
        c = V.kalker_coefficients(0.1, nu)
        assert c["C11"] == pytest.approx(math.pi ** 2 / (4 * (1 - nu)), rel=0.03)
        assert c["C22"] == pytest.approx(math.pi ** 2 / 4, rel=0.03)
    for g in np.arange(0.1, 1.01, 0.1):
        for ab in (g, 1 / g):
            c = V.kalker_coefficients(ab, 0.0)
            assert c["C11"] == pytest.approx(c["C22"], rel=1e-12)


def test_hertz_ellipse():
    E_star = 2 * 8e10 * 1.28 / (2 * (1 - 0.28 ** 2))
    # a circle: a^3 = 3 N R / (4 E*)
    a, b = V.hertz_ellipse(60e3, 1 / 0.8, 1 / 0.8, E_star)
    assert a == b == pytest.approx((3 * 60e3 * 0.4 / (4 * E_star)) ** (1 / 3), rel=1e-9)
    # nearly a circle: the limit is continuous
    a2, b2 = V.hertz_ellipse(60e3, 1 / 0.8, 1 / 0.8 * (1 + 1e-6), E_star)
    assert a2 == pytest.approx(a, rel=1e-5) and b2 == pytest.approx(a, rel=1e-5)
    # the preset's wheel on its rail: Johnson's approximations (Contact Mechanics, 1985, 4.2):
    # sqrt(ab) = (3 N R_e / (4 E*))^(1/3), R_e = 1 / (2 sqrt(A B)), within 2 %;
    # b/a = (A/B)^(2/3) within 5 %; the major axis along the smaller curvature
    A, B = 1 / (2 * 0.46), 1 / (2 * 0.3)
    a, b = V.hertz_ellipse(55.4e3, A, B, E_star)
    Re = 0.5 / math.sqrt(A * B)
    assert math.sqrt(a * b) == pytest.approx((3 * 55.4e3 * Re / (4 * E_star)) ** (1 / 3),
                                             rel=0.02)
    assert b / a == pytest.approx((A / B) ** (2 / 3), rel=0.05)
    assert a > b
    b_, a_ = V.hertz_ellipse(55.4e3, B, A, E_star)     # turned by 90 degrees
    assert (a_, b_) == pytest.approx((a, b), rel=1e-9)


def test_the_coach_takes_kalkers_coefficients_at_its_own_contact(coach):
    """The preset's creep coefficients: Kalker's table at the Hertz ellipse's a/b (1.33) and
    the contact's nu = 0.28 (they were the circle's at nu = 0.25: 4.12 and 3.67)."""
    ct = coach.contact()
    a, b = ct.info["semi_axes_m"]
    assert a / b == pytest.approx(1.33, abs=0.01)
    kal = V.kalker_coefficients(a / b, 0.28)
    assert ct.f11 == pytest.approx(8e10 * a * b * kal["C11"], rel=1e-12)
    assert ct.f22 == pytest.approx(8e10 * a * b * kal["C22"], rel=1e-12)
    assert ct.f23 == pytest.approx(8e10 * (a * b) ** 1.5 * kal["C23"], rel=1e-12)
    assert kal["C11"] == pytest.approx(4.57, abs=0.01) and kal["C22"] == pytest.approx(
        4.15, abs=0.01)


# ---------------------------------------------------------------------------------------------
# the wheelset
# ---------------------------------------------------------------------------------------------
def _closed_form_vc(m, Iz, f11, f22, b, lam, r0, k_y, k_psi):
    """Critical speed of a wheelset held by a lateral spring k_y and a yaw spring k_psi to a
    frame moving straight at V (Wickens, Fundamentals of Rail Vehicle Dynamics 2003,
    the elastically restrained wheelset; Iwnicki (ed.), Handbook of Railway Vehicle Dynamics
    2006), written here as the
    Routh-Hurwitz boundary of its characteristic polynomial: from
        m y'' + 2 f22 (y'/V - psi) + k_y y = 0,
        I psi'' + 2 f11 b (b psi'/V + lam y / r0) + k_psi psi = 0,
    (m s^2 + al s + k_y)(I s^2 + be s + k_psi) + kap = 0 with al = 2 f22 / V,
    be = 2 f11 b^2 / V, kap = 4 f11 f22 b lam / r0; the quartic a4..a0 loses stability where
    a3 a2 a1 = a4 a1^2 + a0 a3^2, which with a3 = P/V, a2 = Q + R/V^2, a1 = S/V solves to
    V^2 = P S R / (a0 P^2 + a4 S^2 - P S Q)."""
    al0, be0 = 2 * f22, 2 * f11 * b ** 2
    P = m * be0 + Iz * al0
    Q = m * k_psi + Iz * k_y
    R = al0 * be0
    S = al0 * k_psi + be0 * k_y
    a0 = k_y * k_psi + 4 * f11 * f22 * b * lam / r0
    return math.sqrt(P * S * R / (a0 * P ** 2 + m * Iz * S ** 2 - P * S * Q))


def _model_vc(veh, ct, k_y, k_psi, lo=1.0, hi=2000.0):
    def unstable(v):
        return np.linalg.eigvals(V.wheelset_matrix(veh, v, k_y, k_psi, ct)).real.max() > 0
    assert not unstable(lo) and unstable(hi)
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    return math.sqrt(lo * hi)


def test_wheelset_with_springs_hunts_at_the_closed_form_speed(coach):
    """The creep terms against the closed form: lateral force with f22, yaw moment with f11.
    The contact's f11 and f22 differ by 10 % (a/b = 1.33), so the swap the model had
    (lateral with f11, yaw with f22) moves the answer by more than the tolerance."""
    veh = replace(coach, wheel_profile_radius=None)          # no gravitational stiffness
    ct = replace(veh.contact(), f23=0.0)
    assert ct.f11 / ct.f22 == pytest.approx(1.10, abs=0.01)
    k_y, k_psi = 2e6, 2e6
    args = (veh.m_w, veh.I_w, ct.f11, ct.f22, veh.b, veh.conicity, veh.r0, k_y, k_psi)
    vc = _closed_form_vc(*args)
    assert 20 < vc < 400
    assert _model_vc(veh, ct, k_y, k_psi) == pytest.approx(vc, rel=1e-4)
    swapped = _closed_form_vc(veh.m_w, veh.I_w, ct.f22, ct.f11, *args[4:])
    assert abs(swapped / vc - 1) > 0.01


def test_gravitational_stiffness_adds_to_the_lateral_spring(coach):
    """With circular-arc profiles the wheel loads' lateral components add W eps_g to k_y:
    the closed form with k_y + W eps_g (spin left out), eps_g from the arcs' geometry written
    in its other form (b + delta0 R_w) / ((R_w - R_r)(b - delta0 r0)), and delta0 giving
    back the conicity through lambda = delta0 R_w (b + delta0 R_r) / ((R_w - R_r)(b - delta0 r0))
    (the contact search checks these in test_arc_formulas_against_the_contact_search)."""
    ct = replace(coach.contact(), f23=0.0)
    R_w, R_r, lam, b, r0 = 0.362, 0.3, coach.conicity, coach.b, coach.r0
    assert coach.wheel_profile_radius == R_w and coach.rail_radius == R_r
    d0 = coach.contact_geometry()["delta0_rad"]
    assert d0 * R_w * (b + d0 * R_r) / ((R_w - R_r) * (b - d0 * r0)) == pytest.approx(
        lam, rel=1e-12)
    eps = (b + d0 * R_w) / ((R_w - R_r) * (b - d0 * r0))
    assert ct.eps_g == pytest.approx(eps, rel=1e-12)
    W = (coach.m_c + 2 * coach.m_b + 4 * coach.m_w) * 9.80665 / 4
    assert ct.k_grav == pytest.approx(W * eps, rel=1e-12)
    # the centred contact angle the preset states: 0.025 rad (1:40)
    assert coach.contact_geometry()["delta0_rad"] == pytest.approx(0.025, abs=0.001)
    k_y, k_psi = 2e6, 2e6
    vc = _closed_form_vc(coach.m_w, coach.I_w, ct.f11, ct.f22, b, lam, r0, k_y + W * eps, k_psi)
    assert _model_vc(coach, ct, k_y, k_psi) == pytest.approx(vc, rel=1e-4)
    flat = _closed_form_vc(coach.m_w, coach.I_w, ct.f11, ct.f22, b, lam, r0, k_y, k_psi)
    assert vc > 1.05 * flat


def test_wheel_rail_forces_summed_wheel_by_wheel(coach):
    """The 2x2 stiffness and damping of the wheelset against the forces written per wheel,
    differentiated numerically: creepages of the left (+b) and right (-b) wheels,
    xi_x = -+(b psi'/V + lam y / r0), xi_y = y'/V - psi, spin phi = psi'/V -+ (delta - roll)/r0
    with delta_L,R = delta0 +- eps_g y and the arcs' roll = delta0 y / (b - delta0 r0); Kalker's
    F_x = -f11 xi_x, F_y = -f22 xi_y - f23 phi, M_z = f23 xi_y; the normal load's lateral part -N sin(delta)
    toward the track centre on each wheel (small angles, as the linear theory: cos delta0 =
    1 - 3e-4 is taken as 1)."""
    ct = coach.contact()
    lam, b, r0 = coach.conicity, coach.b, coach.r0
    N = ct.axle_load / 2
    d0 = coach.contact_geometry()["delta0_rad"]
    Vs = 40.0

    def forces(q, qd):
        y, psi = q
        yd, psid = qd
        roll = d0 * y / (b - d0 * r0)
        Fy = Mz = 0.0
        for side in (+1, -1):
            delta = d0 + side * ct.eps_g * y
            xi_x = -side * (b * psid / Vs + lam * y / r0)
            xi_y = yd / Vs - psi
            phi = psid / Vs - side * (delta - side * roll) / r0
            Fx = -ct.f11 * xi_x
            Fy += -ct.f22 * xi_y - ct.f23 * phi - side * N * delta  # sin delta = delta
            Mz += -side * b * Fx + ct.f23 * xi_y
        return np.array([Fy, Mz])

    h = 1e-7
    Kn = np.zeros((2, 2))
    Cn = np.zeros((2, 2))
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        Kn[:, j] = -(forces(e, np.zeros(2)) - forces(-e, np.zeros(2))) / (2 * h)
        Cn[:, j] = -(forces(np.zeros(2), e) - forces(np.zeros(2), -e)) / (2 * h)
    K, C = V.wheelset_terms(coach, Vs, ct)
    assert K == pytest.approx(Kn, rel=1e-5, abs=1e-7 * abs(Kn).max())
    assert C == pytest.approx(Cn, rel=1e-5, abs=1e-7 * abs(Cn).max())
    # the spin term offsets most of the gravitational stiffness on these profiles
    assert 0 < K[0, 0] < 0.5 * ct.k_grav


def test_the_coach_model_uses_the_wheelset_terms(coach):
    """Each wheelset's own rows of the 14-DOF system: the wheel-rail terms plus the primary
    springs (2 k1y laterally, 2 k1x d1^2 in yaw)."""
    ct = coach.contact()
    Vs = 50.0
    A = V.system_matrix(coach, Vs, None)
    K, C = V.wheelset_terms(coach, Vs, ct)
    K = K + np.diag([2 * coach.k1y, 2 * coach.k1x * coach.d1 ** 2])
    Mw = np.array([coach.m_w, coach.I_w])
    for i in range(4):
        ix = [VA.iyw(i), VA.ipw(i)]
        blockK = -A[np.ix_([VA.NQ + k for k in ix], ix)] * Mw[:, None]
        blockC = -A[np.ix_([VA.NQ + k for k in ix], [VA.NQ + k for k in ix])] * Mw[:, None]
        assert blockK == pytest.approx(K, rel=1e-9)
        assert blockC == pytest.approx(C, rel=1e-9)


def test_klingel_wavelength_with_gravitational_stiffness_and_spin(coach):
    """At low speed the creep forces (growing as 1/V) outweigh the gravitational and spin
    stiffness: the free wheelset still runs at Klingel's wavelength."""
    lam = np.linalg.eigvals(V.free_wheelset_matrix(coach, 2.0))
    f = lam[lam.imag > 1e-9].imag.min() / (2 * np.pi)
    assert 2.0 / f == pytest.approx(V.klingel_wavelength(coach), rel=0.01)


# ---------------------------------------------------------------------------------------------
# the equivalent-parameter card
# ---------------------------------------------------------------------------------------------
def _det_residual(coach, A, lam, kstar):
    """sigma_min / sigma_max of M lam^2 + C lam + K + n d_y^2 K*(lam) sum_j g_j g_j^T."""
    M, K, C = VA.mck(coach)
    Kc, Cc = VA._creep(coach, 50.0, coach.contact())
    D = M * lam ** 2 + (C + Cc) * lam + K + Kc
    for j in range(2):
        g = np.zeros(VA.NQ)
        g[VA.ipb(j)], g[VA.IPC] = 1.0, -1.0
        D = D + coach.n_dampers * coach.dy ** 2 * kstar(lam) * np.outer(g, g)
    s = np.linalg.svd(D, compute_uv=False)
    return s[-1] / s[0]


def test_equivalent_card_against_its_transfer_function(coach):
    """The three-element card (k in series with k_c || c; seed 002) in the 14-DOF model
    against the model written without internal states: every oscillatory eigenvalue of the
    state-space system makes the frequency-domain matrix with the element's
    K*(s) = k (k_c + c s) / (k + k_c + c s) singular.  The form the model had (k_c across the
    whole damper: K* = k c s / (k + c s) + k_c) does not."""
    k, c, kc = 25e6, 110e3, 4e6
    d = V.yaw_damper("equivalent", {"k": k, "c": c, "k_c": kc})
    assert (d.k_s, d.k_par) == (k, kc)
    A = V.system_matrix(coach, 50.0, d)
    lam = np.linalg.eigvals(A)
    osc = lam[lam.imag > 1.0]
    assert len(osc) >= 10

    def right(s):
        return k * (kc + c * s) / (k + kc + c * s)

    def wrong(s):
        return k * c * s / (k + c * s) + kc

    for s in osc:
        assert _det_residual(coach, A, s, right) < 1e-10
    assert max(_det_residual(coach, A, s, wrong) for s in osc) > 1e-6


def test_equivalent_card_critical_speeds(coach):
    """Issue #24's independent 14-DOF check of the card (on the contact the model had then:
    f22 = 8.80 MN lateral, f11 = 7.84 MN yaw, no gravity or spin): 103.4 m/s with
    k_c = 4 MN/m and 132.8 m/s with 8 MN/m (the model gave 115.3 and 180.2)."""
    old = replace(coach, wheel_profile_radius=None)
    ct = replace(old.contact(), f11=7.836e6, f22=8.797e6, f23=0.0)
    speeds = np.arange(60.0, 200.0, 2.0)
    for kc, ref in ((4e6, 103.4), (8e6, 132.8)):
        d = V.yaw_damper("equivalent", {"k": 25e6, "c": 110e3, "k_c": kc})
        assert V.stability(old, d, speeds, contact=ct).critical_speed == pytest.approx(
            ref, rel=0.003)


# ---------------------------------------------------------------------------------------------
# stability ranges, amplitude, sensitivity
# ---------------------------------------------------------------------------------------------
def test_every_unstable_range_is_reported(coach):
    """Coned wheels at conicity 0.02: the carbody hunts over a bounded range, is stable
    again, and the bogies hunt from a higher speed on; the sign of the least damped mode
    agrees with the ranges on both sides of each boundary."""
    veh = replace(coach, wheel_profile_radius=None, conicity=0.02)
    speeds = np.arange(10.0, 160.0, 2.0)
    st = V.stability(veh, None, speeds)
    r = st.ranges
    assert len(r) == 2
    assert r[0]["mode"] == "body hunting" and r[0]["to_ms"] is not None
    assert r[1]["mode"] == "bogie hunting" and r[1]["to_ms"] is None
    assert r[0]["frequency_hz"] < 1.0 < r[1]["frequency_hz"]
    assert st.critical_speed == r[0]["from_ms"]
    for edge, sign in ((r[0]["from_ms"], +1), (r[0]["to_ms"], -1), (r[1]["from_ms"], +1)):
        below = V.max_real(veh, edge - 0.05, None)[0]
        above = V.max_real(veh, edge + 0.05, None)[0]
        assert np.sign(above) == sign and np.sign(below) == -sign


# ---------------------------------------------------------------------------------------------
# the equivalent circular arcs against the exact contact search
# ---------------------------------------------------------------------------------------------
def _arc_tables(R_w, R_r, delta0, r0, b):
    """Two circular-arc profiles built as tests/models/test_wheelrail.py builds them (a
    concave tread of radius R_w; a crown of radius R_r with 1:20 flanks; upright rail),
    placed so that the centred contact is at the taping line (rolling radius r0), at +-b from
    the track centre, at the contact angle delta0: the wheel arc's centre R_w sin(delta0)
    outside the taping line, the rail's R_r sin(delta0) outside the contact, and the gauge
    chosen so that the rail's gauge point (14 mm down the flank) puts it there."""
    from dampfit.vehicle import wheelrail as W
    from tests.vehicle.test_wheelrail import FLANK, rail_arc, wheel_arc

    back = 1.360
    s_c = R_w * math.sin(delta0)
    wheel = wheel_arc(R_w, s_c)
    assert 0.5 * back - wheel.flange_back == pytest.approx(b)      # taping line at b
    Yr = b + R_r * math.sin(delta0)
    drop = R_r - math.sqrt(R_r ** 2 - FLANK ** 2)
    u_g = -FLANK - (0.014 - drop) / 20.0
    track = W.Track(2 * (Yr + u_g), back, 0.0, r0)
    tab = W.contact_tables(wheel, rail_arc(R=R_r), track, y_max=0.002, step=5e-5)
    c = tab.centred()
    assert c["half_contact_distance_m"] == pytest.approx(b, abs=1e-5)
    assert c["rolling_radius_m"] == pytest.approx(r0, abs=1e-6)
    assert c["contact_angle_rad"] == pytest.approx(delta0, rel=1e-3)
    return tab


@pytest.mark.parametrize("R_w, R_r, lam", [(None, None, None), (0.45, 0.25, 0.10)])
def test_arc_formulas_against_the_contact_search(coach, R_w, R_r, lam):
    """The closed forms of Vehicle.contact_geometry (lambda, roll phi/y, eps_g, eps_s) against
    models.wheelrail's exact contact search on two circular-arc profiles with the same
    R_w, R_r, r0, b and the delta0 the vehicle solves from its conicity, linearised at a
    small amplitude (0.2 mm): within 1 %.  The preset's arcs and one other pair.  The old
    form (roll lambda y / b, eps_g = (1 + lambda (r0 + R_w)/b)/(R_w - R_r)) is 6-13 % off in eps_g
    and 4-6 times too large in roll."""
    veh = coach if R_w is None else replace(coach, wheel_profile_radius=R_w, rail_radius=R_r,
                                            conicity=lam)
    g = veh.contact_geometry()
    tab = _arc_tables(veh.wheel_profile_radius, veh.rail_radius, g["delta0_rad"], veh.r0,
                      veh.b)
    A = 0.2e-3
    assert tab.conicity(A) == pytest.approx(veh.conicity, rel=0.01)
    assert tab.roll(A) == pytest.approx(g["roll_per_m"], rel=0.01)
    assert tab.eps_g(A) == pytest.approx(g["eps_g_per_m"], rel=0.01)
    assert tab.eps_s(A) == pytest.approx(g["eps_s_per_m"], rel=0.01)
    old = (1 + veh.conicity * (veh.r0 + veh.wheel_profile_radius) / veh.b) / (
        veh.wheel_profile_radius - veh.rail_radius)
    assert abs(old / tab.eps_g(A) - 1) > 0.05
