"""The yaw dampers through a curve transition (vehicle/curving.py, `dampfit vehicle --curve
R,L,V`): the relative yaw from the track's geometry against a numerical construction written
another way, both dampers of both bogies, the steady force."""
import math

import numpy as np
import pytest

from dampfit import vehicle as V
from dampfit.vehicle.curving import track_geometry


@pytest.fixture(scope="module")
def coach():
    return V.load_vehicle("coach-003")


def _linear(c=200e3, k=30e6):
    return V.yaw_damper("maxwell", {"k_s": k, "c1_rebound": c, "c2_rebound": c,
                                    "c1_compression": c, "c2_compression": c}, "linear")


def _relative_yaw_numerically(s1, l2, R, L):
    """The leading bogie's yaw against the carbody, built another way: the track's heading
    integrated numerically from its curvature, the pivots placed in the plane with exact
    cosines and sines, the carbody's yaw the angle of the chord between them (atan2)."""
    s = np.linspace(-l2 - 1.0, s1.max() + 1.0, 400001)
    kappa = np.clip(s / L, 0.0, 1.0) / R
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * np.diff(s))])
    X = np.concatenate([[0.0], np.cumsum(0.5 * (np.cos(theta[1:]) + np.cos(theta[:-1]))
                                         * np.diff(s))])
    Y = np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(theta[1:]) + np.sin(theta[:-1]))
                                         * np.diff(s))])
    th1 = np.interp(s1, s, theta)
    x1, y1 = np.interp(s1, s, X), np.interp(s1, s, Y)
    x2, y2 = np.interp(s1 - l2, s, X), np.interp(s1 - l2, s, Y)
    return th1 - np.arctan2(y1 - y2, x1 - x2)


@pytest.mark.parametrize("R,L", [(190.0, 2.0), (1500.0, 80.0), (300.0, 19.0)])
def test_relative_yaw_follows_the_geometry(coach, R, L):
    """Transitions shorter and longer than the bogie distance: the relative yaw of the
    closed forms equals the numerical construction to 0.5 % of l / R (small angles against
    exact ones), and ends at l / R in the full curve."""
    l2 = 2 * coach.lc
    s1 = np.linspace(0.0, L + l2 + 20.0, 2001)
    th1, Y1 = track_geometry(s1, R, L)
    _, Y2 = track_geometry(s1 - l2, R, L)
    ours = th1 - (Y1 - Y2) / l2
    ref = _relative_yaw_numerically(s1, l2, R, L)
    assert np.max(np.abs(ours - ref)) < 5e-3 * coach.lc / R
    assert ours[-1] == pytest.approx(coach.lc / R, rel=1e-9)


def test_a_short_transition_is_not_a_ramp_of_the_full_relative_yaw(coach):
    """R = 190 m, L = 2 m at 12 m/s with a 200 kN s/m damper behind 30 MN/m: the relative yaw
    builds while the vehicle brings both pivots into the curve (19 m, 1.6 s), not in the
    clothoid's 0.17 s; the peak force is the geometry's, about 16 kN (a ramp over L / V gave
    25.8 kN)."""
    r = V.curve_transition(coach, _linear(), 190.0, 2.0, 12.0)
    assert 14e3 < r.peak_force_n < 17e3
    assert r.peak_relative_yaw_rad == pytest.approx(coach.lc / 190.0, rel=1e-6)


def test_both_dampers_and_the_steady_force(coach):
    """A card weaker in compression: the pair's moment is d_y (|F_extended| +
    |F_compressed|), not n d_y times one damper's; seed 002's equivalent card keeps
    k k_c / (k + k_c) d_y l / R in the steady curve and says so; a Maxwell card relaxes."""
    asym = V.yaw_damper("maxwell", {"k_s": 30e6, "c1_rebound": 200e3, "c2_rebound": 200e3,
                                    "c1_compression": 100e3, "c2_compression": 100e3}, "asym")
    r = V.curve_transition(coach, asym, 1500.0, 80.0, 30.0)
    left, right = r.dampers[0], r.dampers[1]
    assert left["peak_force_n"] == pytest.approx(2 * right["peak_force_n"], rel=0.02)
    h = r.history
    assert r.peak_yaw_moment_nm == pytest.approx(
        coach.dy * (left["peak_force_n"] + right["peak_force_n"]), rel=0.01)
    assert np.max(np.abs(h["yaw_moment_nm"])) == pytest.approx(r.peak_yaw_moment_nm)
    k, kc = 25e6, 4e6
    eq = V.curve_transition(coach, V.yaw_damper("equivalent", {"k": k, "c": 110e3, "k_c": kc}),
                            300.0, 50.0, 20.0)
    assert eq.end_force_n == pytest.approx(k * kc / (k + kc) * coach.dy * coach.lc / 300.0,
                                              rel=0.01)
    assert "static force" in eq.note
    lin = V.curve_transition(coach, _linear(), 300.0, 50.0, 20.0)
    assert lin.end_force_n < 1e-3 * lin.peak_force_n and "relax" in lin.note
    assert math.isfinite(lin.transition_end_force_n)
