r"""The track's geometry: straight track, clothoids and arcs, in closed form.

A route is pieces of given length over which the curvature kappa(s) [1/m] (positive to the
left) and the cant h(s) [m] (positive with the left rail raised) move linearly from the
previous piece's end value to the piece's own: a straight is kappa = 0, a clothoid a ramp, an
arc constant.  Per piece, with u = s - s_i its arc length from the piece's start,
kappa = k_i + k'_i u, and (small angles, a fixed frame)

.. math:: \theta(s) = \theta_i + k_i u + k'_i u^2 / 2, \qquad
          Y(s) = Y_i + \theta_i u + k_i u^2 / 2 + k'_i u^3 / 6,

theta the heading and Y the lateral position, continuous from piece to piece; before the
route the track is straight and level, beyond its end it keeps its last curvature.  The one
clothoid of the vehicle: the damper through a transition (:mod:`dampfit.vehicle.curving`)
and the whole vehicle through curves and S-curves (:mod:`dampfit.vehicle.transient`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dampfit.vehicle.contact import G_ACC, RAIL_DISTANCE, VehicleError


@dataclass(frozen=True)
class Piece:
    """A piece of route: its length [m] and the curvature [1/m] (+ left) and cant [m] (+ left
    rail raised) it ends with (both move linearly from the previous piece's end)."""
    length: float
    kappa: float
    cant: float


class Route:
    """Straight, clothoid and arc pieces from s = 0 (module docstring).

    Parameters
    ----------
    pieces : list of Piece
        In order; the route starts straight and level.
    lead_in : float
        Straight track before the first piece [m].
    """

    def __init__(self, pieces: list[Piece], lead_in: float = 0.0):
        if not pieces:
            raise VehicleError("a route needs at least one piece")
        sb, kb, hb = [-lead_in], [0.0], [0.0]
        for p in pieces:
            if not p.length > 0:
                raise VehicleError(f"route piece of length {p.length!r} m: expected > 0")
            sb.append(sb[-1] + p.length)
            kb.append(p.kappa)
            hb.append(p.cant)
        self.s_b, self.k_b, self.h_b = np.array(sb), np.array(kb), np.array(hb)
        self.pieces = list(pieces)
        self.start, self.end = sb[0], sb[-1]
        # heading and lateral position at each piece's start (closed form, module docstring)
        ln = np.diff(self.s_b)
        dk = np.diff(self.k_b) / ln
        th, Y = [0.0], [0.0]
        for i in range(len(ln)):
            u, k0 = ln[i], self.k_b[i]
            Y.append(Y[-1] + th[-1] * u + k0 * u ** 2 / 2 + dk[i] * u ** 3 / 6)
            th.append(th[-1] + k0 * u + dk[i] * u ** 2 / 2)
        self._dk = np.append(dk, 0.0)   # beyond the end: the last curvature, constant
        self._th, self._Y = np.array(th), np.array(Y)

    def kappa(self, s):
        """Curvature [1/m] at s (constant beyond the ends).

        Parameters
        ----------
        s : array_like
            Arc length [m].
        """
        return np.interp(s, self.s_b, self.k_b)

    def dkappa(self, s):
        """d kappa / ds [1/m^2] at s (piecewise constant).

        Parameters
        ----------
        s : array_like
            Arc length [m].
        """
        s = np.asarray(s, dtype=float)
        i = np.clip(np.searchsorted(self.s_b, s, side="right") - 1, 0, len(self.s_b) - 2)
        out = (self.k_b[i + 1] - self.k_b[i]) / (self.s_b[i + 1] - self.s_b[i])
        return np.where((s < self.s_b[0]) | (s > self.s_b[-1]), 0.0, out)

    def cant_angle(self, s):
        """phi [rad] at s.

        Parameters
        ----------
        s : array_like
            Arc length [m].
        """
        return np.interp(s, self.s_b, self.h_b) / RAIL_DISTANCE

    def _piece(self, s):
        s = np.asarray(s, dtype=float)
        i = np.clip(np.searchsorted(self.s_b, s, side="right") - 1, 0, len(self.s_b) - 1)
        u = np.maximum(s - self.s_b[i], 0.0)   # before the start: straight, level, at 0
        return i, u

    def heading(self, s):
        """theta [rad] at s (exact for the linear curvature of each piece).

        Parameters
        ----------
        s : array_like
            Arc length [m].
        """
        i, u = self._piece(s)
        return self._th[i] + self.k_b[i] * u + self._dk[i] * u ** 2 / 2

    def lateral(self, s):
        """Y [m] at s, in the frame of the route's start (exact, as the heading).

        Parameters
        ----------
        s : array_like
            Arc length [m].
        """
        i, u = self._piece(s)
        return (self._Y[i] + self._th[i] * u + self.k_b[i] * u ** 2 / 2
                + self._dk[i] * u ** 3 / 6)


@dataclass(frozen=True)
class CurveCase:
    """One curve: radius [m], cant [m], speed [m/s] and the transition length [m] the
    dampers are driven through (default: 50 m)."""
    radius: float
    cant: float
    speed: float
    transition: float = 50.0
    reverse: bool = False     # an S-curve (the time integration's route)

    @property
    def cant_deficiency(self) -> float:
        """a_q [m/s^2]."""
        return self.speed ** 2 / self.radius - G_ACC * self.cant / RAIL_DISTANCE
