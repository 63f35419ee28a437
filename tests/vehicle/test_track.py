"""The track's geometry (vehicle/track.py) against an independent numerical integration of its
curvature, and the clothoid of the curve transition against the textbook closed form."""
import numpy as np
from scipy.integrate import cumulative_trapezoid

from dampfit.vehicle.curving import track_geometry
from dampfit.vehicle.track import Piece, Route


def test_heading_and_position_are_the_integrals_of_the_curvature():
    # an S-curve with cant: clothoid, arc, a long reverse clothoid, arc, clothoid out
    r = Route([Piece(80.0, -1 / 900, 0.1), Piece(200.0, -1 / 900, 0.1),
               Piece(160.0, 1 / 1200, -0.08), Piece(150.0, 1 / 1200, -0.08),
               Piece(80.0, 0.0, 0.0)], lead_in=40.0)
    s = np.linspace(r.start - 30.0, r.end + 50.0, 400_001)
    th = cumulative_trapezoid(r.kappa(s), s, initial=0.0)
    Y = cumulative_trapezoid(th, s, initial=0.0)
    # halving the step must not move the integral: the reference is converged
    s2 = s[::2]
    th2 = cumulative_trapezoid(r.kappa(s2), s2, initial=0.0)
    assert np.max(np.abs(th2 - th[::2])) < 1e-9
    assert np.max(np.abs(r.heading(s) - th)) < 1e-9
    assert np.max(np.abs(r.lateral(s) - Y)) < 1e-6
    # continuous across the pieces' joints
    for sb in r.s_b:
        assert abs(r.heading(sb + 1e-9) - r.heading(sb - 1e-9)) < 1e-9
        assert abs(r.lateral(sb + 1e-9) - r.lateral(sb - 1e-9)) < 1e-9


def test_the_transition_is_the_textbook_clothoid():
    R, L = 600.0, 70.0
    s = np.linspace(-20.0, 400.0, 2001)
    th, Y = track_geometry(s, R, L)
    u, w = np.clip(s, 0.0, L), np.clip(s - L, 0.0, None)
    assert np.allclose(th, u ** 2 / (2 * R * L) + w / R, rtol=0, atol=1e-15)
    assert np.allclose(Y, u ** 3 / (6 * R * L) + L / (2 * R) * w + w ** 2 / (2 * R),
                       rtol=0, atol=1e-12)
