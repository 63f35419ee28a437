"""Wheel/rail geometry from profiles (models/wheelrail.py, `dampfit vehicle --profiles`): the
published S1002 and 60E1 against their defining dimensions, the contact tables of two
circular arcs against an exact hand computation (the arc centres' distance, solved another
way), the equivalent conicity of a cone and of arcs against closed forms, S1002/60E1 against
a brute-force contact search written another way, grid convergence, bad point files and the
CLI end to end."""
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import fsolve

from dampfit import vehicle as V
from dampfit.vehicle import hunting as VS
from dampfit.vehicle import wheelrail as W

R0 = 0.46


@pytest.fixture(scope="module")
def s1002_60e1():
    return W.contact_tables(W.s1002(), W.rail_60e1(), W.Track())


# ---------------------------------------------------------------------------------------------
# the published profiles
# ---------------------------------------------------------------------------------------------
def test_s1002_against_its_defining_dimensions():
    """EN 13715 S1002: flange height 28 mm above the tread datum (taping line), flange
    thickness 32.5 mm measured 10 mm above it from the flange back, the taping line 70 mm
    from the flange back; the sections join without steps."""
    w = W.s1002()
    assert w.flange_back == pytest.approx(-0.070)                 # taping line 70 mm in
    F = -w.z * 1e3
    assert F.max() == pytest.approx(28.0, abs=1e-3)               # flange height
    assert w.y[np.argmax(F)] * 1e3 == pytest.approx(-55.0, abs=0.03)
    # flange thickness: where the flank passes F = 10 mm, from the back face at -70 mm
    s = np.linspace(-55.0, -30.0, 250001)
    f = W.s1002_F(s)
    s10 = s[np.argmax(f < 10.0)]
    assert s10 - (-70.0) == pytest.approx(32.5, abs=2e-3)
    assert W.s1002_F(0.0) == 0.0
    for b in W._S1002_BOUNDS[1:-1]:                               # continuity
        assert W.s1002_F(b - 1e-9) == pytest.approx(W.s1002_F(b + 1e-9), abs=2e-4)
    with pytest.raises(W.ProfileError, match="-70 <= s <= 60"):
        W.s1002_F(61.0)


def test_60e1_head_against_its_defining_dimensions():
    """EN 13674-1 60E1: head width 72 mm (taken at 14 mm below the crown, where the gauge is
    measured; the 1:20 flanks widen the head by 0.1 mm per mm of depth, so 0.05 mm is 0.5 mm
    of depth), crown radius 300 mm, the arcs tangent to each other (no kink)."""
    r = W.rail_60e1()
    u, v = r.y * 1e3, r.z * 1e3
    gauge_side = u < 0
    u14 = np.interp(-14.0, v[gauge_side], u[gauge_side])      # v increases along the flank
    assert -2 * u14 == pytest.approx(72.0, abs=0.05)
    # crown: R300 between +-10.228 mm
    m = np.abs(u) < 10.0
    assert np.allclose(v[m], -(300.0 - np.sqrt(300.0 ** 2 - u[m] ** 2)), atol=1e-9)
    # the slope has no jump anywhere on the head (tangent arcs)
    du = np.diff(u)
    ang = np.arctan2(np.diff(v), du)
    assert np.max(np.abs(np.diff(ang))) < 0.01


# ---------------------------------------------------------------------------------------------
# circular arcs: the tables against an exact hand computation
# ---------------------------------------------------------------------------------------------
RW, RR, D0 = 0.37, 0.30, 0.025
FLANK = 0.030


def rail_arc(R=RR, half=FLANK, step=2e-5, depth=0.025):
    """A circular crown of radius R to +-half, then 1:20 flanks down to ``depth``."""
    u = np.linspace(-half, half, int(round(2 * half / step)) + 1)
    v = -(R - np.sqrt(R * R - u * u))
    zz = np.arange(v[0] - 20 * step, -depth, -20 * step)
    uf = -half - (v[0] - zz) / 20.0
    return W.Profile("arc-rail", "rail", np.concatenate([uf[::-1], u, -uf]),
                     np.concatenate([zz[::-1], v, zz]))


def wheel_arc(Rw, s_c, step=2e-5):
    """A concave tread of radius Rw (centre below it) centred at s_c."""
    s = np.arange(-0.070, 0.060 + step / 2, step)
    z = -(Rw - np.sqrt(Rw * Rw - (s - s_c) ** 2))
    return W.Profile("arc-wheel", "wheel", s, z + (Rw - math.sqrt(Rw * Rw - s_c ** 2)))


def arc_setup():
    """Rail centre (track Y) found by hand: the gauge point 14 mm below the crown on the 1:20
    flank at half the gauge; the wheel arc placed so that the centred contact angle is D0."""
    drop = RR - math.sqrt(RR ** 2 - FLANK ** 2)
    u_g = -FLANK - (0.014 - drop) / 20.0
    Yr = 0.7175 - u_g
    Yw = Yr + (RW - RR) * math.sin(D0)          # the wheel arc's centre, centred wheelset
    s_c = Yw - 0.75                             # flange backs at 0.68, taping line 70 mm in
    return Yr, s_c


def arcs_by_hand(y):
    """The exact contact of two circular arcs, solved another way: both arc centres at
    R_w - R_r apart on each side, unknowns the axle's height and the roll (fsolve); the
    contact point on the line of centres."""
    Yr, s_c = arc_setup()
    Cr = np.array([Yr, -RR])                    # the crown's top at Z = 0
    Cw_w = np.array([0.75 + s_c, -(R0 + RW)])   # wheel arc centre, relative to the axle

    def centre(ys, z, phi):
        c, s = math.cos(phi), math.sin(phi)
        return np.array([ys + c * Cw_w[0] - s * Cw_w[1], z + s * Cw_w[0] + c * Cw_w[1]])

    def eqs(x):
        z, phi = x
        return [np.linalg.norm(centre(y, z, phi) - Cr) - (RW - RR),
                np.linalg.norm(centre(-y, z, -phi) - Cr) - (RW - RR)]

    z, phi = fsolve(eqs, [R0, 0.0], xtol=1e-13)
    out = {"phi": phi}
    for side, ys, ph in (("L", y, phi), ("R", -y, -phi)):
        n = (Cr - centre(ys, z, ph)) / (RW - RR)
        P = Cr + RR * n
        c, s = math.cos(ph), math.sin(ph)
        zw = -s * (P[0] - ys) + c * (P[1] - z)          # P in the wheelset frame
        out[side] = {"r": -zw, "tan": -n[0] / n[1]}
    return out


def test_arc_tables_against_a_hand_computation():
    Yr, s_c = arc_setup()
    tr = W.Track(1.435, 1.360, 0.0, R0)
    tab = W.contact_tables(wheel_arc(RW, s_c), rail_arc(), tr, y_max=0.006)
    assert W.place(wheel_arc(RW, s_c), rail_arc(), tr).rail_offset == pytest.approx(Yr,
                                                                                    abs=1e-6)
    for y in (0.0, 0.001, 0.002, 0.004, -0.003):
        i = int(np.argmin(np.abs(tab.y - y)))
        assert tab.y[i] == pytest.approx(y, abs=1e-9)
        h = arcs_by_hand(y)
        assert tab.r_left[i] == pytest.approx(h["L"]["r"], abs=2e-7)
        assert tab.r_right[i] == pytest.approx(h["R"]["r"], abs=2e-7)
        assert tab.delta_r[i] == pytest.approx(h["L"]["r"] - h["R"]["r"], abs=3e-7)
        assert tab.tan_left[i] == pytest.approx(h["L"]["tan"], abs=2e-5)
        assert tab.tan_right[i] == pytest.approx(h["R"]["tan"], abs=2e-5)
        assert tab.phi[i] == pytest.approx(h["phi"], abs=1e-7)
    # centred: the contact angle as placed, the rail contact at R_r sin(D0) inside the crown
    c = tab.centred()
    assert c["contact_angle_rad"] == pytest.approx(D0, abs=1e-5)
    assert c["rail_contact_from_head_centre_m"] == pytest.approx(-RR * math.sin(D0), abs=2e-6)


def test_arc_conicity_and_contact_angles_against_the_linear_closed_form():
    """Linearised arcs (derived for this test): the left arc centre moves against its rail's
    by y + phi (r0 + R_w), so delta_L - delta_R = 2 (y + phi (r0 + R_w)) / (R_w - R_r); the
    axle ends rise by the wheel arc centres' rise, 2 phi b_w = delta0 (delta_L - delta_R)
    (R_w - R_r) with b_w = b + R_w delta0 their lateral position, so
    phi / y = delta0 / (b - delta0 r0); the rolling radius follows the wheel-frame normal
    angle delta - phi: lambda = R_w sin(delta0) (eps_g - phi/y)."""
    _Yr, s_c = arc_setup()
    tab = W.contact_tables(wheel_arc(RW, s_c), rail_arc(), W.Track(1.435, 1.360, 0.0, R0),
                           y_max=0.004)
    b = tab.centred()["half_contact_distance_m"]
    phi = D0 / (b - D0 * R0)
    eps_g = (1 + phi * (R0 + RW)) / (RW - RR)
    lam = RW * math.sin(D0) * (eps_g - phi)
    A = 0.5e-3
    assert tab.conicity(A) == pytest.approx(lam, rel=2e-3)
    assert tab.eps_g(A) == pytest.approx(eps_g, rel=2e-3)
    assert tab.eps_s(A) == pytest.approx(eps_g - phi, rel=2e-3)
    assert tab.roll(A) == pytest.approx(phi, rel=2e-3)


def test_conicity_of_a_cone():
    """A coned wheel (slope t) on a nearly knife-edge rail (crown radius 1 mm): at the tread
    Delta r = 2 t y_tread, lambda = t.  y is the axle centre's displacement (the vehicle
    model's), and the wheelset rolls about it by phi = Delta r / (2 b) (the contacts stay on
    the rail crowns), which carries the treads by r0 phi further: Delta r = 2 t (y + r0 phi),
    so lambda_eq = t / (1 - t r0 / b) at every amplitude, and the contact angles on the
    knife edge follow the cone: eps_g = roll, eps_s = 0."""
    t = 0.05
    s = np.arange(-0.070, 0.060 + 1e-5, 2e-5)
    cone = W.Profile("cone", "wheel", s, t * s)
    knife = rail_arc(R=0.001, half=0.0009, step=2e-6)
    tab = W.contact_tables(cone, knife, W.Track(1.435, 1.360, 0.0, R0), y_max=0.006)
    b = tab.centred()["half_contact_distance_m"]
    for A in (0.001, 0.003, 0.005):
        assert tab.conicity(A) == pytest.approx(t / (1 - t * R0 / b), rel=3e-3)
        assert tab.roll(A) == pytest.approx(tab.conicity(A) / b, rel=3e-3)
        assert tab.eps_g(A) == pytest.approx(tab.roll(A), rel=0.02)
        assert abs(tab.eps_s(A)) < 0.02 * tab.eps_g(A)


# ---------------------------------------------------------------------------------------------
# S1002 on 60E1
# ---------------------------------------------------------------------------------------------
TRACK = W.Track()


def brute_force_delta_r(y, wheel_pts, rail_pts, track=TRACK):
    """Delta r of S1002/60E1 at y, written another way: both profiles as dense point sets;
    for a roll phi each wheel's vertical distance of approach is the smallest height of a
    wheel point above its nearest rail point (no interpolation, no refinement); phi by
    bisection until both wheels touch; the rolling radius is the touching wheel point's."""
    (sw, zw), (Yr, Zr) = wheel_pts, rail_pts
    Yw = sw + 0.5 * track.back_to_back + 0.070
    Zw = zw - track.r0

    def approach(ys, phi):
        c, s = math.cos(phi), math.sin(phi)
        Y = ys + c * Yw - s * Zw
        Z = s * Yw + c * Zw
        j = np.clip(np.searchsorted(Yr, Y), 1, len(Yr) - 1)
        j = np.where(np.abs(Yr[j - 1] - Y) < np.abs(Yr[j] - Y), j - 1, j)
        ok = (Y > Yr[0]) & (Y < Yr[-1])
        g = np.where(ok, Z - Zr[j], np.inf)
        i = int(np.argmin(g))
        return g[i], i

    lo, hi = -0.02, 0.02
    for _ in range(45):
        mid = 0.5 * (lo + hi)
        if approach(y, mid)[0] > approach(-y, -mid)[0]:
            hi = mid
        else:
            lo = mid
    phi = 0.5 * (lo + hi)
    iL, iR = approach(y, phi)[1], approach(-y, -phi)[1]
    return (track.r0 - zw[iL]) - (track.r0 - zw[iR])


@pytest.mark.slow
def test_s1002_60e1_conicity_against_a_brute_force_search(s1002_60e1):
    """lambda_eq(3 mm) of S1002/60E1 1:40, gauge 1435 mm, flange backs 1360 mm.  I found no
    published value I could cite and check (values of 0.15-0.2 are quoted without their
    settings), so it is checked against the brute-force search above, integrated by the
    midpoint rule over a quarter period (Delta r odd in y)."""
    s = np.arange(-70.0, 60.0 + 1e-9, 0.01)
    wheel_pts = (s * 1e-3, -W.s1002_F(s) * 1e-3)
    st = W.place(W.s1002(), W.rail_60e1(step_mm=0.005), W.Track())
    rail_pts = (st.rY, st.rZ)
    A, n = 0.003, 96
    th = (np.arange(n) + 0.5) * (0.5 * np.pi / n)
    dr = np.array([brute_force_delta_r(A * math.sin(t), wheel_pts, rail_pts) for t in th])
    lam_bf = (4.0 / (2 * np.pi * A)) * np.sum(dr * np.sin(th)) * (0.5 * np.pi / n)
    lam = s1002_60e1.conicity(A)
    assert lam == pytest.approx(lam_bf, rel=0.01)
    assert 0.15 < lam < 0.2           # within the range the literature quotes


def test_s1002_60e1_tables_converge_and_show_the_flange(s1002_60e1):
    """Halving the y-grid moves lambda_eq by less than 1 %; the profiles are symmetric; the
    contact jumps across the tread near the centre (S1002/60E1 1:40) and onto the flange
    beyond the nominal play (1435 - (1360 + 2 x 32.5)) / 2 = 5 mm."""
    fine = W.contact_tables(W.s1002(), W.rail_60e1(), W.Track(), step=0.5e-4)
    for A in (0.001, 0.003, 0.005):
        assert fine.conicity(A) == pytest.approx(s1002_60e1.conicity(A), rel=0.01)
    t = s1002_60e1
    assert np.allclose(t.delta_r, -t.delta_r[::-1], atol=1e-12)
    assert t.delta_r[t.y == 0] == pytest.approx(0.0, abs=1e-12)
    jump = np.max(np.abs(np.diff(t.s_left[(t.y > 0) & (t.y < 0.002)])))
    assert jump > 0.005                         # > 5 mm jump of the contact on the wheel
    fc = t.flange_clearance
    assert 0.005 < fc < 0.008
    i = int(np.searchsorted(t.y, fc))
    assert t.tan_left[i - 1] < 1.0 <= t.tan_left[i + 1]
    # the centred contact: on the rail's R300 crown, on S1002's tread polynomial (section B),
    # whose lateral radius there is 1 / F''(s) (F'' from the section's coefficients)
    c = t.centred()
    assert c["rail_lateral_radius_m"] == pytest.approx(0.300, rel=1e-3)
    s_mm = c["wheel_contact_from_taping_line_m"] * 1e3
    d2 = np.polynomial.polynomial.polyder(W._S1002_B, 2)
    assert c["wheel_lateral_radius_m"] * 1e3 == pytest.approx(
        1.0 / np.polynomial.polynomial.polyval(s_mm, d2), rel=1e-2)
    lin = t.linear(0.003, 2 * 55.4e3)
    assert lin["gravitational_stiffness_n_per_m"] == pytest.approx(2 * 55.4e3 * t.eps_g(0.003))
    assert lin["rolling_radius_m"] == pytest.approx(R0, abs=0.002)
    with pytest.raises(W.ProfileError, match="tables reach"):
        t.conicity(0.02)


# ---------------------------------------------------------------------------------------------
# point files
# ---------------------------------------------------------------------------------------------
def test_point_file_reads_as_the_builtin_and_bad_files_are_named(tmp_path):
    s = np.arange(-70.0, 60.0 + 1e-9, 0.05)
    f = tmp_path / "s1002.txt"
    f.write_text("# S1002, y z in mm\n" + "\n".join(f"{a:.4f}, {-b:.6f}" for a, b in
                                                   zip(s, W.s1002_F(s))) + "\n")
    w = W.get_profile(str(f), "wheel")
    tab = W.contact_tables(w, W.rail_60e1(), W.Track(), y_max=0.004, step=2e-4)
    ref = W.contact_tables(W.s1002(), W.rail_60e1(), W.Track(), y_max=0.004, step=2e-4)
    assert tab.conicity(0.003) == pytest.approx(ref.conicity(0.003), rel=0.01)
    bad = tmp_path / "bad.txt"
    bad.write_text("0 0\n1 0.1\nabc 2\n")
    with pytest.raises(W.ProfileError, match=r"bad.txt:3: expected two numbers"):
        W.read_points(bad, "rail")
    bad.write_text("0 0\n1 0.1\n1 0.2\n")
    with pytest.raises(W.ProfileError, match=r"bad.txt:3: y = 1 mm does not increase"):
        W.read_points(bad, "rail")
    bad.write_text("".join(f"{i} 0\n" for i in range(1, 20)))
    with pytest.raises(W.ProfileError, match="flange back"):
        W.read_points(bad, "wheel")
    with pytest.raises(W.ProfileError, match="is a rail profile"):
        W.get_profile("60e1", "wheel")


# ---------------------------------------------------------------------------------------------
# the vehicle
# ---------------------------------------------------------------------------------------------
def test_preset_with_profiles_takes_the_tables(s1002_60e1, tmp_path):
    v = V.load_vehicle("coach-003-s1002")
    assert v.conicity == pytest.approx(s1002_60e1.conicity(0.003))
    ct = v.contact()
    assert ct.eps_g == pytest.approx(s1002_60e1.eps_g(0.003))
    assert ct.k_grav == pytest.approx(2 * v.wheel_load * s1002_60e1.eps_g(0.003))
    assert v.flange_clearance == pytest.approx(s1002_60e1.flange_clearance)
    assert v.r0 == pytest.approx(s1002_60e1.centred()["rolling_radius_m"])
    bad = tmp_path / "veh.toml"
    text = (Path(VS.__file__).parent / "presets" / "coach-003-s1002.toml").read_text()
    bad.write_text(text.replace('rail = "60e1"', 'rails = "60e1"'))
    with pytest.raises(V.VehicleError, match=r"\[profiles\] rails: unknown key"):
        V.load_vehicle(str(bad))
    bad.write_text(text.replace('rail = "60e1"', 'rail = "nope"'))
    with pytest.raises(V.VehicleError, match="nope: neither a built-in rail profile"):
        V.load_vehicle(str(bad))
    v2, _ = V.with_profiles(v, amplitude=0.001)
    assert v2.conicity == pytest.approx(s1002_60e1.conicity(0.001))
    with pytest.raises(V.VehicleError, match="beyond the flange clearance"):
        V.with_profiles(v, amplitude=0.009)




def test_60e1_at_1_in_20_is_placed_with_its_overhang_cut():
    """At 1:20 60E1's steep gauge face hangs over below the head (not single-valued in the
    track's lateral direction): the rising stretch round the crown is kept; the tables exist,
    the flange clearance is about that at 1:40, the conicity far lower (the 'low' conicity
    seed 004 names for S1002 on 60E1 at 1:20)."""
    from dampfit.vehicle import wheelrail as WR

    w, r = WR.get_profile("s1002", "wheel"), WR.get_profile("60e1", "rail")
    t20 = WR.contact_tables(w, r, WR.Track(1.435, 1.360, 20.0, 0.46), step=1e-4)
    t40 = WR.contact_tables(w, r, WR.Track(1.435, 1.360, 40.0, 0.46), step=1e-4)
    assert t20.flange_clearance == pytest.approx(t40.flange_clearance, abs=0.5e-3)
    l20, l40 = (t.linear(3e-3, 110e3)["conicity"] for t in (t20, t40))
    assert 0.0 < l20 < 0.25 * l40
