r"""Element laws: pure, vectorised functions of velocity, deflection, position or temperature.

Sign convention (ARCHITECTURE.md §3): positive velocity = rebound (extension), positive force =
tension.  Every dashpot law is odd-ish: F(0) = 0, F > 0 for v > 0, strictly increasing.

These numpy functions are the reference definitions.  The simulation kernel
(:mod:`dampfit.models.kernel`) evaluates the same laws in compiled scalar form; the tests check that
the two agree.

Units: v [m/s], F [N], c [N s/m], k [N/m], x, delta, play [m], T [K], kappa [1/K].
"""
from __future__ import annotations

import math

import numpy as np


def linear(v, c):
    r"""Linear dashpot :math:`F = c\,v`.  c [N s/m]."""
    return c * np.asarray(v, dtype=float)


def bilinear(v, c1_rebound, v_knee_rebound, c2_rebound, c1_compression, v_knee_compression,
             c2_compression):
    r"""Bilinear dashpot with blow-off, separate rebound (v > 0) and compression (v < 0) branches.

    .. math::
        F(v) = \begin{cases}
          c_{1r} v & 0 \le v \le v_{kr} \\
          c_{1r} v_{kr} + c_{2r}(v - v_{kr}) & v > v_{kr} \\
          c_{1c} v & -v_{kc} \le v < 0 \\
          -c_{1c} v_{kc} + c_{2c}(v + v_{kc}) & v < -v_{kc}
        \end{cases}

    c1 [N s/m] is the slope below the knee (valve closed), c2 [N s/m] above it (blow-off valve
    open), v_knee [m/s] > 0 the knee velocity, given as a positive number for both directions.
    """
    v = np.asarray(v, dtype=float)
    reb = np.where(v <= v_knee_rebound, c1_rebound * v,
                   c1_rebound * v_knee_rebound + c2_rebound * (v - v_knee_rebound))
    com = np.where(v >= -v_knee_compression, c1_compression * v,
                   -c1_compression * v_knee_compression + c2_compression * (v + v_knee_compression))
    return np.where(v >= 0.0, reb, com)


def smooth_bilinear(v, c1_rebound, v_knee_rebound, c2_rebound, c1_compression,
                    v_knee_compression, c2_compression):
    r"""Differentiable variant of :func:`bilinear`, per direction

    .. math:: F(v) = c_2 v + (c_1 - c_2)\,v_k \tanh(v / v_k)

    It has slope c1 at v = 0, slope c2 for |v| >> v_k and the same high-speed asymptote as the
    bilinear law (:math:`c_1 v_k + c_2 (v - v_k)`).  Same parameters and units as bilinear.
    """
    v = np.asarray(v, dtype=float)
    reb = c2_rebound * v + (c1_rebound - c2_rebound) * v_knee_rebound * np.tanh(v / v_knee_rebound)
    com = c2_compression * v + (c1_compression - c2_compression) * v_knee_compression * np.tanh(
        v / v_knee_compression)
    return np.where(v >= 0.0, reb, com)


def power_law(v, c_rebound, n_rebound, c_compression, n_compression, v_lin=1e-3):
    r"""Power-law dashpot, per direction :math:`F = \mathrm{sign}(v)\,c\,|v|^n`.

    c [N (s/m)^n], n [-] (n < 1: degressive, typical of valve dampers).  Below ``v_lin`` [m/s]
    the law is continued linearly through the origin (slope :math:`c\,v_{lin}^{n-1}`) so that
    the slope stays finite at v = 0, as it does in a real valve (laminar leak flow).
    """
    v = np.asarray(v, dtype=float)
    a = np.abs(v)
    c = np.where(v >= 0.0, c_rebound, c_compression)
    n = np.where(v >= 0.0, n_rebound, n_compression)
    big = np.sign(v) * c * np.power(np.maximum(a, v_lin), n)
    small = c * v_lin ** (n - 1.0) * v
    return np.where(a >= v_lin, big, small)


def table(v, v_points, f_points):
    r"""Piecewise-linear law through a measured F–v characteristic (v_points ascending, m/s;
    f_points N, strictly increasing), extrapolated linearly with the end segments' slopes."""
    v = np.asarray(v, dtype=float)
    vp = np.asarray(v_points, dtype=float)
    fp = np.asarray(f_points, dtype=float)
    out = np.interp(v, vp, fp)
    lo = fp[0] + (fp[1] - fp[0]) / (vp[1] - vp[0]) * (v - vp[0])
    hi = fp[-1] + (fp[-1] - fp[-2]) / (vp[-1] - vp[-2]) * (v - vp[-1])
    return np.where(v < vp[0], lo, np.where(v > vp[-1], hi, out))


FRICTION_TOL = 0.99e-3  # the interpolated sigmoid's largest error, as a fraction of f_c (0.1 %
# with a margin for rounding)
FRICTION_U_END = 200.0  # g is held at g(200) = 1 - 1.2e-5 beyond
# (the kernel compiles this table in as a constant, and numba's disk cache keys on kernel.py's
# text alone: a changed table needs kernel.DEPENDENCY_KEY changed with it, which the kernel's
# import demands)


def _chord_error(a: float, b: float) -> float:
    """Largest distance between g(u) = u / sqrt(1 + u^2) and its chord on [a, b] (0 <= a < b).
    g is concave for u > 0, so the distance is largest where g'(u) = (1 + u^2)^(-3/2) equals
    the chord's slope s: at u* = sqrt(s^(-2/3) - 1)."""
    ga, gb = a / math.sqrt(1 + a * a), b / math.sqrt(1 + b * b)
    s = (gb - ga) / (b - a)
    us = min(max(math.sqrt(max(s ** (-2.0 / 3.0) - 1.0, 0.0)), a), b)
    return us / math.sqrt(1 + us * us) - (ga + s * (us - a))


def _friction_table() -> tuple[np.ndarray, np.ndarray]:
    """Points u_j >= 0 at which the sigmoid g(u) = u / sqrt(1 + u^2) is interpolated: each
    interval as long as the chord's error allows (``FRICTION_TOL`` of f_c, reached on every
    interval but the last: the fewest points for that bound, 25), from 0 to u = 200, constant
    beyond.  (Until 2026-12-17 the intervals were bounded by |g''| over a window wider than
    themselves: 35 points, most within 0.1 % by far; every point is a piece the kernel's
    exact scheme crosses as an event.)"""
    u = [0.0]
    while _chord_error(u[-1], FRICTION_U_END) > FRICTION_TOL:
        a, lo, hi = u[-1], u[-1], FRICTION_U_END
        for _ in range(100):  # the longest interval from a within the bound (bisection)
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _chord_error(a, mid) <= FRICTION_TOL else (lo, mid)
        u.append(lo)
    u.append(FRICTION_U_END)
    # to 1e-6 (far within the bound's margin): the same table on every platform's libm, so
    # that the kernel's DEPENDENCY_KEY of it is too
    ua = np.round(np.array(u), 6)
    return ua, ua / np.sqrt(1.0 + ua * ua)


FRICTION_U, FRICTION_G = _friction_table()


def coulomb_friction(v, f_c, v_eps=1e-3, f_c_compression=None, ramp=False):
    r"""Smoothed Coulomb (seal) friction :math:`F = f_c\,g(v/v_\epsilon)`.

    f_c [N] friction level (in rebound, v > 0, when ``f_c_compression`` [N] gives another level
    for v < 0), v_eps [m/s] smoothing velocity; ``ramp``: the regularised form
    :math:`f_c\,\mathrm{sat}(v/v_\epsilon)` instead (linear up to v_eps, the level beyond).
    Otherwise g is the algebraic sigmoid :math:`u/\sqrt{1 + u^2}` (the force reaches 71 % of
    f_c at v = v_eps), interpolated linearly between the fixed points ``FRICTION_U`` (within
    0.1 % of f_c; constant at 1 - 1.2e-5 beyond u = 200).  Piecewise linear, like every
    dashpot law the kernel sees: a Maxwell model with friction stays exactly integrable between
    breakpoints (a smooth sigmoid would make the force a nonlinear function of the piston speed
    there)."""
    v = np.asarray(v, dtype=float)
    u = np.abs(v) / v_eps
    level = f_c if f_c_compression is None else np.where(v >= 0, f_c, f_c_compression)
    if ramp:  # regularised Coulomb: linear up to v_eps, the level beyond
        return level * np.sign(v) * np.minimum(u, 1.0)
    return level * np.sign(v) * np.interp(u, FRICTION_U, FRICTION_G)


def gas_spring(x, f_gas, k_gas):
    r"""Gas spring :math:`F = f_{gas} + k_{gas} x`: preload f_gas [N] at mid position (x = 0)
    plus stiffness k_gas [N/m].  Positive force = tension, so a gas force pushing the rod out
    is negative (compressive) in this convention."""
    return f_gas + k_gas * np.asarray(x, dtype=float)


def series_spring(delta, k_t, k_c, play=0.0):
    r"""Series stiffness with optional tension/compression asymmetry and free play.

    .. math::
        F(\delta) = \begin{cases}
            k_t (\delta - p) & \delta > p \\
            0 & |\delta| \le p \\
            k_c (\delta + p) & \delta < -p
        \end{cases}

    delta [m] spring deflection (positive = stretched), k_t, k_c [N/m] tension and compression
    stiffness (k_t = k_c: symmetric), play p [m] half-width of the free play.
    """
    d = np.asarray(delta, dtype=float)
    return np.where(d > play, k_t * (d - play), np.where(d < -play, k_c * (d + play), 0.0))


def thermal_scale(T, kappa, t_ref):
    r"""Damping scale factor with oil temperature :math:`s = \max(1 - \kappa (T - T_{ref}), 0.05)`.
    T, t_ref [K], kappa [1/K] (damping falls by kappa per kelvin above t_ref)."""
    return np.maximum(1.0 - kappa * (np.asarray(T, dtype=float) - t_ref), 0.05)


def position_valve_opening(x, x_h, x_width):
    r"""Opening (0..1) of a position-dependent by-pass: a smoothstep of |x| across the port,
    centred on x_h [m] with width x_width [m]:
    :math:`u = \mathrm{clip}((|x| - x_h)/w + 1/2, 0, 1)`, opening :math:`3u^2 - 2u^3`."""
    u = np.clip((np.abs(np.asarray(x, dtype=float)) - x_h) / x_width + 0.5, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)
