"""Wheel/rail contact of the linear theory: Kalker's creepage and spin coefficients (his
Table E.3, interpolated in the semi-axis ratio and Poisson's ratio), the Hertz contact ellipse,
and the :class:`Contact` a wheelset's creep forces are computed from."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from dampfit.models.params import ModelError

G_ACC = 9.80665
RAIL_DISTANCE = 1.5   # m, 2 s: the cant's base for standard gauge (EN 13803)


class VehicleError(ModelError):
    """A vehicle file, a vehicle option or a contact input that cannot be used."""


# ---------------------------------------------------------------------------------------------
# Kalker's coefficients and the Hertz contact
# ---------------------------------------------------------------------------------------------
# Kalker's creepage and spin coefficients of the linear theory for elliptical contacts: Table E.3
# of J.J. Kalker, "Three-dimensional elastic bodies in rolling contact", Kluwer 1990 (the 1967
# thesis's table), as carried by the open-source CONTACT code of Vollebregt & Kalker
# (github.com/eve70a/CONTACT, src/m_hertz.f90, subroutine linrol).  Rows g = 0.1, 0.2, ... 1.0;
# columns nu = 0, 0.25, 0.5.  "a<b": g = a/b (a the semi-axis along the rolling direction);
# "a>b": g = b/a.  At g = 1 the two halves meet (the circle).
KALKER_G = np.round(np.arange(1, 11) * 0.1, 1)
KALKER_NU = np.array([0.0, 0.25, 0.5])
KALKER_TABLE = {
    "a<b": {
        "C11": [[2.51, 3.31, 4.85], [2.59, 3.37, 4.81], [2.68, 3.44, 4.80], [2.78, 3.53, 4.82],
                [2.88, 3.62, 4.83], [2.98, 3.72, 4.91], [3.09, 3.81, 4.97], [3.19, 3.91, 5.05],
                [3.29, 4.01, 5.12], [3.40, 4.12, 5.20]],
        "C22": [[2.51, 2.52, 2.53], [2.59, 2.63, 2.66], [2.68, 2.75, 2.81], [2.78, 2.88, 2.98],
                [2.88, 3.01, 3.14], [2.98, 3.14, 3.31], [3.09, 3.28, 3.48], [3.19, 3.41, 3.65],
                [3.29, 3.54, 3.82], [3.40, 3.67, 3.98]],
        "C23": [[0.334, 0.473, 0.731], [0.483, 0.603, 0.809], [0.607, 0.715, 0.889],
                [0.720, 0.823, 0.977], [0.827, 0.929, 1.07], [0.930, 1.03, 1.18],
                [1.03, 1.14, 1.29], [1.13, 1.25, 1.40], [1.23, 1.36, 1.51], [1.33, 1.47, 1.63]],
    },
    "a>b": {
        "C11": [[10.7, 11.7, 12.9], [6.96, 7.78, 8.82], [5.57, 6.34, 7.34], [4.84, 5.57, 6.57],
                [4.37, 5.10, 6.11], [4.06, 4.78, 5.80], [3.82, 4.54, 5.58], [3.65, 4.36, 5.42],
                [3.51, 4.22, 5.30], [3.40, 4.12, 5.20]],
        "C22": [[10.7, 12.8, 16.0], [6.96, 8.14, 9.79], [5.57, 6.40, 7.51], [4.84, 5.48, 6.31],
                [4.37, 4.90, 5.56], [4.06, 4.50, 5.04], [3.82, 4.21, 4.67], [3.65, 3.99, 4.39],
                [3.51, 3.81, 4.16], [3.40, 3.67, 3.98]],
        "C23": [[12.2, 14.6, 18.0], [5.72, 6.63, 7.89], [3.79, 4.32, 5.01], [2.88, 3.24, 3.70],
                [2.35, 2.62, 2.96], [2.01, 2.23, 2.50], [1.76, 1.95, 2.18], [1.58, 1.75, 1.94],
                [1.44, 1.59, 1.77], [1.33, 1.47, 1.63]],
    },
}


def kalker_coefficients(a_over_b: float, nu: float) -> dict:
    """Kalker's creepage and spin coefficients C11, C22, C23 of an elliptical contact.

    Interpolated in Table E.3 (``KALKER_TABLE``): linearly in g = min(a/b, b/a) between its rows
    (0.1 to 1.0) and linearly in nu between its columns (0, 0.25, 0.5), in the half of the table
    (a < b or a > b) the ratio falls in.

    Parameters
    ----------
    a_over_b : float
        Semi-axis ratio a/b of the contact ellipse, a along the rolling direction [-].
    nu : float
        Poisson's ratio [-].

    Returns
    -------
    dict
        ``{"C11": ..., "C22": ..., "C23": ...}`` [-].

    Raises
    ------
    VehicleError
        ``a_over_b`` not a positive finite number or outside 0.1 to 10, or ``nu`` outside 0 to
        0.5: the table does not reach there.
    """
    if not (a_over_b > 0 and math.isfinite(a_over_b)):
        raise VehicleError(f"contact semi-axis ratio a/b = {a_over_b}: expected a positive number")
    if not 0.0 <= nu <= 0.5:
        raise VehicleError(f"Poisson's ratio {nu}: Kalker's table covers 0 to 0.5")
    case, g = ("a<b", a_over_b) if a_over_b <= 1.0 else ("a>b", 1.0 / a_over_b)
    if g < 0.1 - 1e-12:
        raise VehicleError(f"contact semi-axis ratio a/b = {a_over_b:.3g}: Kalker's table covers "
                           "0.1 <= a/b <= 10")
    out = {}
    for name, rows in KALKER_TABLE[case].items():
        t = np.asarray(rows)
        col = [float(np.interp(g, KALKER_G, t[:, j])) for j in range(3)]
        out[name] = float(np.interp(nu, KALKER_NU, col))
    return out


def _ellip(m: float) -> tuple[float, float]:
    from scipy.special import ellipe, ellipk

    return float(ellipk(m)), float(ellipe(m))


def hertz_ellipse(N: float, A: float, B: float, E_star: float) -> tuple[float, float]:
    r"""Semi-axes (a, b) of the Hertz contact ellipse, a along the rolling direction (x).

    The relative curvatures are those of Johnson, Contact Mechanics 1985, §4.2:
    A + B = (1/R'_x + 1/R''_x + 1/R'_y + 1/R''_y) / 2, and the contact modulus
    1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2.  With the major semi-axis along the smaller
    curvature, e^2 = 1 - (minor/major)^2 solves

    .. math:: \frac{B_{max}}{A_{min}} = \frac{E(e)/(1-e^2) - K(e)}{K(e) - E(e)},
              \qquad a_{major}^3 = \frac{3 N (K(e) - E(e))}{2\pi e^2 E^* A_{min}}

    (K, E complete elliptic integrals of parameter e^2, solved by Brent's method); the circle
    (A = B) is a^3 = 3 N R / (4 E*), R = 1 / (2A).

    Parameters
    ----------
    N : float
        Normal load [N].
    A : float
        Relative curvature in the rolling direction x [1/m].
    B : float
        Relative curvature in the lateral direction y [1/m].
    E_star : float
        Contact modulus E* [Pa].

    Returns
    -------
    tuple of float
        ``(a, b)`` [m]: the semi-axis along x, then along y.

    Raises
    ------
    VehicleError
        A load, curvature or modulus that is not positive.
    """
    from scipy.optimize import brentq

    if N <= 0 or A <= 0 or B <= 0 or E_star <= 0:
        raise VehicleError("Hertz contact: load, curvatures and modulus must be positive "
                           f"(N = {N}, A = {A}, B = {B}, E* = {E_star})")
    lo, hi = min(A, B), max(A, B)
    ratio = hi / lo
    if ratio - 1.0 < 1e-9:
        r = (3 * N / (8 * E_star * lo)) ** (1 / 3)
        return r, r

    def f(m):
        K, E = _ellip(m)
        return (E / (1 - m) - K) / (K - E) - ratio

    m = brentq(f, 1e-12, 1 - 1e-14, xtol=1e-15, rtol=1e-13)
    K, E = _ellip(m)
    major = (3 * N * (K - E) / (2 * math.pi * m * E_star * lo)) ** (1 / 3)
    minor = major * math.sqrt(1 - m)
    return (major, minor) if A <= B else (minor, major)


@dataclass(frozen=True)
class Contact:
    """The linearised wheel-rail contact: creep coefficients and contact-angle parameters.

    The creep coefficients are those of one wheel; the gravitational stiffness and the spin
    coupling those of one wheelset.  Built by :meth:`dampfit.vehicle.model.Vehicle.contact`;
    the symbols are those of :mod:`dampfit.vehicle.hunting`.

    Parameters
    ----------
    f11 : float
        Longitudinal creep coefficient [N].
    f22 : float
        Lateral creep coefficient [N].
    f23 : float
        Lateral/spin creep coefficient [N m].
    eps_g : float
        Contact-angle parameter in the track frame, (delta_L - delta_R) / (2 y) [1/m].
    eps_s : float
        The same relative to the wheelset, the spin creepage's [1/m].
    axle_load : float
        W, the static load of one wheelset on the rails [N].
    info : dict
        How the values were obtained (Hertz semi-axes, Kalker coefficients, geometry).
    """
    f11: float            # longitudinal creep coefficient [N]
    f22: float            # lateral creep coefficient [N]
    f23: float            # lateral/spin creep coefficient [N m]
    eps_g: float          # (delta_L - delta_R) / (2 y), contact angles in the track frame [1/m]
    eps_s: float          # the same relative to the wheelset (spin creepage) [1/m]
    axle_load: float      # W, the static load of one wheelset on the rails [N]
    info: dict

    @property
    def k_grav(self) -> float:
        """Lateral gravitational stiffness of a wheelset, W eps_g [N/m]."""
        return self.axle_load * self.eps_g

    def scaled(self, factor: float) -> Contact:
        """The contact with its creep coefficients f11, f22, f23 times ``factor``.

        Parameters
        ----------
        factor : float
            The factor [-] (a creep factor below 1: contamination, roughness).

        Returns
        -------
        Contact
            A copy; the geometry (eps_g, eps_s, axle load) unchanged.
        """
        return replace(self, f11=self.f11 * factor, f22=self.f22 * factor,
                       f23=self.f23 * factor)


