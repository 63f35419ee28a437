r"""Wheel/rail contact across the whole lateral range: up to three contact points per wheel
(tread and flange; the conformal treads of 1:20 rails carry two near the centre), each
carrying a normal force from the elastic (Hertz) contact, on rails
that yield laterally; tabulated over the wheelset's lateral displacement for the time
integration (:mod:`dampfit.vehicle.nonlinear`).

**Geometry** (frames of :mod:`dampfit.vehicle.wheelrail`: each side in its own frame, the
right one mirrored).  For a wheelset displaced by y_s towards its rail and rolled by phi_s
(the side's), the vertical gap between the wheel and the rail, g(Y) along the rail, has its
local minima at the candidate contact points (minima less than 1 mm apart on the rail are
one).  Lowered from first touch by h, the wheel penetrates each candidate i (gap g_i above
the lowest, contact angle gamma_i from the rail's slope there) by the normal approach

.. math:: \delta_i = \max(h - (g_i - g_{min}), 0)\,\cos\gamma_i,

and carries the Hertz normal force N_i = (delta_i / D_i)^{3/2}, D_i the approach of a unit
load (Johnson, Contact Mechanics 1985, §4.2: delta = 3 N K(e) / (2 pi a_maj E*) with
a_maj^3 = 3 N (K(e) - E(e)) / (2 pi e^2 E* A_min), e from the ratio of the relative
curvatures; the rolling-direction curvature of the wheel cos(gamma_i) / r_i (Meusnier), the
lateral ones those of the profiles at the point, measured along the arc).  Each wheel carries
its load Q vertically,

.. math:: \sum_i N_i \cos\gamma_i = Q,

which fixes its h; the roll phi is where both wheels' drops (g_min + h) are equal, the axle
being rigid (Brent).  The creep forces' vertical parts and the load transfer are left out of
this equilibrium (the tables are made at the static wheel load Q0; the integration scales the
normal forces with the wheel's load).

**Rail.**  Each rail yields laterally under the lateral part of its normal forces beyond the
centred running's, k_r u_s = Q0 (sum_i n_i sin gamma_i - that at y = 0), a massless rail on a
lateral spring k_r (14.6 MN/m by default, the rail lateral stiffness of Cooperrider, ASME
J. Eng. Ind. 94 (1972) 752-762, which the single-point model put at the flange alone); the
wheelset's displacement relative to the rail is then y - u_L on the left, -y - u_R on the
right.  The creep forces' lateral parts do not deflect it here (an approximation: at the flange
the creep force is mostly vertical).

**Tables.**  For y >= 0 the left wheel is the flanging one.  Every ``ROW_Y`` of the
wheelset's absolute displacement y its own displacement towards the left rail y_L solves
y_L + (Q0 (sum n sin gamma)_L(y_L) - that at 0) / k_r = y (Brent, bracketed from the row
before), the right rail deflected as in the row before; the rows are resampled on a grid of
``GRID`` and mirrored.  Newton's method on (y_L, phi) from the predicted row does most
rows.  Where the lateral load jumps (a contact moving at once across a nearly conformal
stretch: y_L leaping by more than ``SNAP``, or the bracket closing on a jump, not a root) a
row is placed where its own load puts it, so that every row balances its rail (``jumps_m``:
those stretches).  Where no y_L gives y the lateral force falls as the wheel is pushed on,
the flange climbing the rail (its contact moving to the flange's rounded top), and the
tables end there (``flange_climbs_at_m``).  Per wheel
and point (``NPT`` columns: a point keeps the column of its nearest neighbour on the wheel
in the row before; in the first row, field side first): the share of the wheel load n_i =
N_i / Q0, the contact angle gamma_i (track frame, + when the normal points to the track
centre), its angle to the wheelset delta_i = gamma_i - phi_s, the rolling radius r_i, the Hertz
semi-axes per N^(1/3) and Kalker's coefficients (his Table E.3 at the point's a/b) per
N^(2/3) (C11, C22) and per N (C23).  The two-point contact is where column 1 first carries
load.  With k_r large and the Hertz contact stiff, the tables tend to the rigid ones of
:func:`dampfit.vehicle.wheelrail.contact_tables` (tested).

**Cache.**  Tables take some seconds; they are kept in the user's cache folder
(``$XDG_CACHE_HOME/dampfit/contact`` or ``~/.cache/dampfit/contact``), keyed by the
profiles' points and every setting, written atomically, and recomputed when absent or
unreadable.
"""
from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dampfit.vehicle import wheelrail as WR
from dampfit.vehicle.contact import kalker_coefficients

GRID = 2e-5                     # uniform spacing of the resampled tables [m]
RAIL_LATERAL_STIFFNESS = 14.6e6  # N/m per rail, Cooperrider 1972
SEPARATION = 1e-3               # candidate minima closer than this on the rail are one [m]
WINDOW = 1e-3                   # candidates within this of the lowest gap [m]
Y_MAX = 0.02                    # tables to this absolute displacement [m]
ROW_Y = 2 * GRID                # spacing of the rows solved [m]
SNAP = 2e-4                     # the wheel's own displacement leaping more: a snap [m]
FLANGE_TAN = 1.0                # a point at 45 degrees or more is on the flange
NPT = 3                         # contact points tabulated per wheel (the columns)
COLUMNS = ("share", "gamma", "delta", "r", "a1", "b1", "k11", "k22", "k23", "s_wheel")
VERSION = 18


# ---------------------------------------------------------------------------------------------
# Hertz
# ---------------------------------------------------------------------------------------------
def _shape_table(_cache: dict = {}):  # noqa: B006 (a cache on purpose)
    """e^2 of the Hertz ellipse against log(B_max / A_min) (Johnson 1985, §4.2)."""
    if "t" not in _cache:
        from scipy.optimize import brentq
        from scipy.special import ellipe, ellipk

        lr = np.linspace(0.0, math.log(1e4), 400)
        ms = [0.0]
        for ratio in np.exp(lr[1:]):
            ms.append(brentq(lambda m, q=ratio: (ellipe(m) / (1 - m) - ellipk(m))
                             / (ellipk(m) - ellipe(m)) - q, 1e-6, 1 - 1e-15,
                             xtol=1e-16, rtol=1e-14))
        _cache["t"] = (lr, np.array(ms))
    return _cache["t"]


def hertz_unit(A: float, B: float, E_star: float) -> tuple[float, float, float]:
    """The Hertz contact of a unit normal load: semi-axes a (rolling direction), b and the
    normal approach, per N^(1/3), N^(1/3) and N^(2/3) (module docstring).

    Parameters
    ----------
    A, B : float
        Relative curvatures in the rolling and the lateral direction [1/m], positive.
    E_star : float
        Contact modulus [Pa].

    Returns
    -------
    tuple of float
        ``(a1, b1, d1)``: a = a1 N^(1/3), b = b1 N^(1/3) [m], delta = d1 N^(2/3) [m].
    """
    from scipy.special import ellipe, ellipk

    lo, hi = min(A, B), max(A, B)
    lr, ms = _shape_table()
    m = float(np.interp(math.log(hi / lo), lr, ms))
    K = float(ellipk(m))
    if m < 1e-12:
        major = (3.0 / (8.0 * E_star * lo)) ** (1 / 3)
    else:
        major = (3.0 * (K - float(ellipe(m))) / (2 * math.pi * m * E_star * lo)) ** (1 / 3)
    minor = major * math.sqrt(1.0 - m)
    d1 = 3.0 * K / (2 * math.pi * major * E_star)
    a, b = (major, minor) if A <= B else (minor, major)
    return a, b, d1


# ---------------------------------------------------------------------------------------------
# one side
# ---------------------------------------------------------------------------------------------
def _curvature(x: np.ndarray, z: np.ndarray, half: float = 5e-4) -> np.ndarray:
    """Curvature z'' / (1 + z'^2)^1.5 along a profile sampled at even steps, the derivatives
    from a local cubic over +-half (Savitzky-Golay) [1/m]."""
    from scipy.signal import savgol_filter

    h = float(np.mean(np.diff(x)))
    w = max(int(round(half / h)), 3) * 2 + 1
    d1 = savgol_filter(z, w, 3, deriv=1, delta=h)
    d2 = savgol_filter(z, w, 3, deriv=2, delta=h)
    return d2 / (1.0 + d1 * d1) ** 1.5


@dataclass
class _Side:
    """The placed profiles with what the elastic contact needs along them."""
    st: WR.Setup
    kw: np.ndarray        # wheel curvature along st.wY (+ convex towards the rail) [1/m]
    ru: np.ndarray        # the rail on an even grid of Y
    kr: np.ndarray        # rail curvature there (+ convex) [1/m]
    z_taping: float       # wheel height at its taping line
    E_star: float
    G: float
    nu: float
    order: int            # the minima's neighbourhood in rail samples


def _side(wheel: WR.Profile, rail: WR.Profile, track: WR.Track, G: float, nu: float) -> _Side:
    st = WR.place(wheel, rail, track)
    kw = _curvature(st.wY, st.wZ)
    ru = np.linspace(st.rY[0], st.rY[-1], len(st.rY))
    kr = -_curvature(ru, np.interp(ru, st.rY, st.rZ))
    E = 2 * G * (1 + nu)
    h = float(np.mean(np.diff(st.rY)))
    return _Side(st, kw, ru, kr, float(wheel.height(0.0)), E / (2 * (1 - nu ** 2)), G, nu,
                 max(int(round(0.5 * SEPARATION / h)), 1))


def _candidates(sd: _Side, ys: float, phi: float) -> list[dict]:
    """The local minima of the vertical gap (within ``WINDOW`` of the lowest), each with its
    rail Y, contact angle, wheel coordinate, rolling radius and Hertz unit contact."""
    from scipy.ndimage import minimum_filter1d

    st = sd.st
    c, s = math.cos(phi), math.sin(phi)
    rY, g = WR.gap_along_rail(st, ys, phi)
    gmin = float(g.min())

    n = len(g)
    k = sd.order
    local = (g == minimum_filter1d(g, 2 * k + 1, mode="nearest")) & (g <= gmin + WINDOW)
    local[1:] &= g[1:] != g[:-1]              # a flat stretch once
    out = []
    for i in np.flatnonzero(local):
        gi, Yi = float(g[i]), float(rY[i])
        if 0 < i < n - 1:
            g0, g1, g2 = g[i - 1], g[i], g[i + 1]
            den = g0 - 2 * g1 + g2
            if den > 0:
                t = 0.5 * (g0 - g2) / den
                if abs(t) < 1:
                    gi = float(g1 - 0.25 * (g0 - g2) * t)
                    Yi = float(rY[i] + t * (rY[i + 1] - rY[i]))
        if out and abs(Yi - out[-1]["Y"]) < SEPARATION:
            if gi < out[-1]["g"]:
                out[-1] = {"g": gi, "Y": Yi}
            continue
        out.append({"g": gi, "Y": Yi})
    for p in out:
        tg = float(np.interp(p["Y"], st.rY, st.rslope))
        gam = math.atan(tg)
        Zc = float(np.interp(p["Y"], st.rY, st.rZ))
        dY, dZ = p["Y"] - ys, Zc + p["g"]      # the axle centre at -g when touching here
        sw = c * dY + s * dZ                   # wheelset-frame Y of the point
        zw = float(np.interp(sw, st.wY, st.wZ)) + st.track.r0     # height over the taping
        r = st.track.r0 - zw                                      # rolling radius
        kw = float(np.interp(sw, st.wY, sd.kw))
        kr = float(np.interp(p["Y"], sd.ru, sd.kr))
        A = math.cos(gam) / (2.0 * r)
        B = max(0.5 * (kw + kr), A / 20.0)     # conformal: held at a/b of about 1/6
        a1, b1, d1 = hertz_unit(A, B, sd.E_star)
        p.update(gamma=gam, s_wheel=sw - st.s_offset, r=r, a1=a1, b1=b1, d1=d1)
    return out


def _load(points: list[dict], Q: float) -> float:
    """The drop h below first touch at which the wheel carries Q vertically; sets each
    point's normal force ``N``."""
    from scipy.optimize import brentq

    gmin = min(p["g"] for p in points)

    def vertical(h):
        tot = 0.0
        for p in points:
            dn = (h - (p["g"] - gmin)) * math.cos(p["gamma"])
            p["N"] = (dn / p["d1"]) ** 1.5 if dn > 0 else 0.0
            tot += p["N"] * math.cos(p["gamma"])
        return tot - Q

    p0 = min(points, key=lambda p: p["g"])
    cg = math.cos(p0["gamma"])
    hi = p0["d1"] * (Q / cg) ** (2 / 3) / cg * 1.0001
    if len(points) == 1:
        vertical(hi / 1.0001)
        return hi / 1.0001
    h = brentq(vertical, 0.0, hi, xtol=1e-13, rtol=1e-12)
    vertical(h)
    return h


def _drop(sd: _Side, ys: float, phi: float, Q: float):
    pts = _candidates(sd, ys, phi)
    h = _load(pts, Q)
    return min(p["g"] for p in pts) + h, pts


def _row(sd: _Side, ysl: float, ysr: float, Q: float, guess: float | None = None) -> dict:
    """The wheelset with the left wheel ysl and the right ysr towards their rails: roll and
    both wheels' loaded points (the roll bracketed about ``guess`` when given)."""
    from scipy.optimize import brentq

    def f(phi):
        return _drop(sd, ysl, phi, Q)[0] - _drop(sd, ysr, -phi, Q)[0]

    lo, hi = -0.05, 0.05
    if guess is not None:
        # secant steps from the guess (f is nearly linear in the roll), then a bracket
        p0, f0 = guess, f(guess)
        p1 = guess + (1e-5 if f0 > 0 else -1e-5)
        f1 = f(p1)
        for _ in range(3):
            if f0 * f1 <= 0:
                lo, hi = min(p0, p1), max(p0, p1)
                break
            p2 = p1 - f1 * (p1 - p0) / (f1 - f0) if f1 != f0 else p1 + (p1 - p0)
            p2 = min(max(p2, -0.05), 0.05)
            p0, f0, p1, f1 = p1, f1, p2, f(p2)
        else:
            if f0 * f1 <= 0:
                lo, hi = min(p0, p1), max(p0, p1)
    phi = brentq(f, lo, hi, xtol=1e-9, rtol=1e-9, maxiter=200)
    out = {"phi": phi}
    for side, ys, ph in (("L", ysl, phi), ("R", ysr, -phi)):
        _h, pts = _drop(sd, ys, ph, Q)
        pts = [p for p in pts if p["N"] > 0]
        out[side] = {"points": pts, "lateral": sum(p["N"] * math.sin(p["gamma"]) for p in pts),
                     "ph": ph}
    return out


@dataclass(frozen=True)
class _Sweep:
    """What stays fixed along one sweep of the tables: the wheel load Q [N], the centred
    running's lateral load H0 of the left wheel [N] and the rails' lateral stiffness kr [N/m]."""

    Q: float
    H0: float
    kr: float


def _newton(sd: _Side, sw: _Sweep, y: float, ys: float, phi: float, uR: float):
    """Newton's method on (ys, phi) together from the predicted row (most rows): the two
    wheels' drops equal and ys + (H_L - H0) / k_r = y, the Jacobian by differences.  None
    when it does not converge in 8 steps (a contact taking or losing load: the bracketed
    search of :func:`_at` then)."""
    Q, H0, kr = sw.Q, sw.H0, sw.kr

    def res(a, b):
        dl, pl = _drop(sd, a, b, Q)
        dr, _pr = _drop(sd, -y - uR, -b, Q)
        hl = sum(p["N"] * math.sin(p["gamma"]) for p in pl)
        return np.array([dl - dr, a + (hl - H0) / kr - y])

    h = 1e-9
    for _ in range(8):
        f = res(ys, phi)
        if abs(f[0]) < 1e-11 and abs(f[1]) < 1e-10:
            break
        J = np.column_stack([(res(ys + h, phi) - f) / h, (res(ys, phi + h) - f) / h])
        try:
            d = np.linalg.solve(J, -f)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(d)) or abs(d[0]) > 1e-3 or abs(d[1]) > 1e-2:
            return None
        ys, phi = ys + d[0], phi + d[1]
    else:
        return None
    out = {"phi": phi}
    for side, s_, ph in (("L", ys, phi), ("R", -y - uR, -phi)):
        _d, pts = _drop(sd, s_, ph, Q)
        pts = [p for p in pts if p["N"] > 0]
        out[side] = {"points": pts, "lateral": sum(p["N"] * math.sin(p["gamma"]) for p in pts),
                     "ph": ph}
    return out, ys


def _at(sd: _Side, sw: _Sweep, y: float, ys0: float, guess: float, uR: float, phi: float):
    """The row at the wheelset's absolute displacement y: the left wheel's displacement
    towards its rail ys solves ys + (H_L(ys) - H0) / k_r = y (its rail deflected by its own
    lateral load), bracketed from ``guess`` outwards within 1 mm below ``ys0`` (the row
    before) and 3 mm above, the right rail deflected by uR (the row before's: its wheel is on
    its tread, and it moves little from row to row).  Returns (row, ys, the right rail's
    deflection now), or None when no ys gives y: the flange climbs."""
    from scipy.optimize import brentq

    Q, H0, kr = sw.Q, sw.H0, sw.kr
    quick = _newton(sd, sw, y, guess, phi, uR)
    if quick is not None and abs(quick[1] - guess) < SNAP:
        r, root = quick
        r["u"] = (y - root, uR)
        r["y"] = y
        return r, root, (r["R"]["lateral"] - H0) / kr
    memo: dict = {}

    def g(s):
        r = _row(sd, s, -y - uR, Q, phi)
        memo[s] = r
        return s + (r["L"]["lateral"] - H0) / kr - y

    a = min(max(guess, ys0 - 1e-3), y)
    fa = g(a)
    w = max(0.2 * abs(guess - ys0), 1e-8)
    b = a + (w if fa < 0 else -w)
    fb = g(b)
    if fa * fb > 0 and fa != fb:       # a secant step from the two, then the bracket
        c = b - fb * (b - a) / (fb - fa)
        if ys0 - 1e-3 <= c <= ys0 + 3e-3:
            fc = g(c)
            if fc * fb <= 0:
                a, fa = b, fb
            b, fb = c, fc
    while fa * fb > 0:
        w *= 2
        a, fa = b, fb
        b = a + (w if fa < 0 else -w)
        if not ys0 - 1e-3 <= b <= ys0 + 3e-3:
            return None
        fb = g(b)
    root = brentq(g, min(a, b), max(a, b), xtol=2e-9, rtol=1e-9)
    r = memo.get(root) or _row(sd, root, -y - uR, Q, phi)
    # where the lateral load jumps (a contact moving at once across a nearly conformal
    # stretch) the bracket closes on the jump, not a root: the row is placed where its own
    # load puts it, its rail deflected by that load
    uL = (r["L"]["lateral"] - H0) / kr
    r["u"] = (uL, uR)
    r["y"] = root + uL
    return r, root, (r["R"]["lateral"] - H0) / kr


def _columns(side: dict, Q: float, prev: list | None) -> tuple[np.ndarray, list]:
    """The side's ``NPT`` columns (``COLUMNS``) from its loaded points, each point kept in
    the column whose point of the row before (``prev``: the wheel coordinates of that row's
    columns, None where empty) lay nearest on the wheel, so that a point moving across the
    profile stays in its column (the assignment of least total distance; a column empty
    before costs ``SEPARATION`` x 20); in a first row, field side first.  More loaded points
    than columns: the lightest are left out and the others carry the wheel's load.  Returns
    the columns and this row's coordinates."""
    from itertools import permutations

    pts = sorted(side["points"], key=lambda p: -p["N"])[:NPT]
    kept = sum(p["N"] * math.cos(p["gamma"]) for p in pts)
    scale = Q / kept if kept > 0 else 1.0
    cols = np.zeros((NPT, len(COLUMNS)))
    if prev is None or all(v is None for v in prev):
        pts.sort(key=lambda p: -p["s_wheel"])       # field side first
        slots = list(range(len(pts)))
    else:
        def cost(perm):
            return sum(20 * SEPARATION if prev[j] is None else abs(p["s_wheel"] - prev[j])
                       for p, j in zip(pts, perm, strict=True))
        slots = list(min(permutations(range(NPT), len(pts)), key=cost))
    now: list = [None] * NPT
    for p, j in zip(pts, slots, strict=True):
        cols[j] = [p["N"] * scale / Q, p["gamma"], p["gamma"] - side["ph"], p["r"], p["a1"],
                   p["b1"], 0.0, 0.0, 0.0, p["s_wheel"]]
        now[j] = p["s_wheel"]
    return cols, now


def _filled(c: np.ndarray) -> np.ndarray:
    """Rows where a column carries no load take its geometry from the nearest row where it
    does (else from the first column's), so that interpolating a share that rises from zero
    never mixes in a zero radius or angle.  c: (rows, NPT, COLUMNS)."""
    n = c.shape[0]
    for p in range(NPT):
        on = np.flatnonzero(c[:, p, 0] > 0)
        q = p if on.size else 0
        src = on if on.size else np.flatnonzero(c[:, 0, 0] > 0)
        if not src.size:
            continue
        idx = np.arange(n)
        pos = np.clip(np.searchsorted(src, idx), 0, src.size - 1)
        left = src[np.clip(pos - 1, 0, src.size - 1)]
        near = np.where(np.abs(src[pos] - idx) <= np.abs(left - idx), src[pos], left)
        off = c[:, p, 0] <= 0
        c[off, p, 1:] = c[near[off], q, 1:]
    return c


@dataclass
class PointTables:
    """The two-point contact tables (module docstring).

    Parameters
    ----------
    wheel, rail : str
        The profiles' names.
    y : ndarray
        Lateral displacement of the wheelset [m], uniform (``GRID``) and symmetric about 0.
    table : ndarray, (2, NPT, len(COLUMNS), len(y))
        Per wheel (left, right), per point (two columns, each following one contact across
        the profile) the ``COLUMNS``: share of
        the static wheel load n [-], contact angle gamma [rad], its angle to the wheelset
        delta [rad], rolling radius r [m], Hertz semi-axes per N^(1/3) a1, b1 [m N^-1/3],
        Kalker's G a b C11, G a b C22 per N^(2/3) [N^(1/3)] and G (a b)^1.5 C23 per N [m], the
        contact's coordinate on the wheel from its taping line [m].
    phi : ndarray
        Roll of the wheelset [rad].
    rail_shift : ndarray, (2, len(y))
        Each rail's outward lateral deflection [m].
    wheel_load : float
        Q0 [N].
    rail_stiffness : float
        k_r [N/m].
    two_point : float or None
        The flange contact: the smallest y at which a point of the left wheel at 45 degrees
        or more carries load [m].
    info : dict
        Settings, sources and the cost.
    """
    wheel: str
    rail: str
    y: np.ndarray
    table: np.ndarray
    phi: np.ndarray
    rail_shift: np.ndarray
    wheel_load: float
    rail_stiffness: float
    two_point: float | None
    info: dict = field(default_factory=dict)

    def col(self, side: int, point: int, name: str) -> np.ndarray:
        """One column of the tables over :attr:`y`.

        Parameters
        ----------
        side : int
            0 the left wheel, 1 the right.
        point : int
            The column, 0 to NPT - 1.
        name : str
            One of ``COLUMNS``.

        Returns
        -------
        ndarray
        """
        return self.table[side, point, COLUMNS.index(name)]

    def lateral(self, side: int) -> np.ndarray:
        """The lateral part of the wheel's normal forces per static wheel load, sum_i n_i sin
        gamma_i [-] (+ towards the track centre on the wheel; outward on the rail), over y.

        Parameters
        ----------
        side : int
            0 the left wheel, 1 the right.

        Returns
        -------
        ndarray
        """
        return sum(self.col(side, p, "share") * np.sin(self.col(side, p, "gamma"))
                   for p in range(NPT))

    def delta_r(self) -> np.ndarray:
        """The rolling-radius difference of the loaded points, weighted by their vertical
        loads, left less right [m], over y."""
        out = []
        for s in range(2):
            w = [self.col(s, p, "share") * np.cos(self.col(s, p, "gamma"))
                 for p in range(NPT)]
            out.append(sum(wi * self.col(s, p, "r") for p, wi in enumerate(w)) / sum(w))
        return out[0] - out[1]

    def harmonic(self, values: np.ndarray, A: float, n: int = 4096) -> float:
        """First-harmonic gain of a table over y = A sin(theta)
        (:func:`dampfit.vehicle.wheelrail.harmonic_gain`).

        Parameters
        ----------
        values : ndarray
            The table f(y), on :attr:`y`.
        A : float
            Amplitude [m], within the tables.
        n : int
            Points of the midpoint rule.

        Returns
        -------
        float
            H_A[f].
        """
        return WR.harmonic_gain(self.y, values, A, n)

    def linear(self, A: float) -> dict:
        """The two-point contact linearised at an amplitude, for the linear model: the
        equivalent conicity H_A[Delta r] / 2 (each wheel's rolling radius weighted by its
        points' vertical loads), eps_g = H_A[sum n sin(gamma)_L - sum n sin(gamma)_R] / 2 (the
        lateral parts of the normal forces per wheel load, rails' deflection included),
        eps_s = H_A[(delta_L - delta_R) / 2] (each wheel's angle to the wheelset weighted by
        its points' spin coefficients G (ab)^1.5 C23 n), the roll H_A[phi], and at y = 0 the
        sum of the loaded points' coefficients against one point carrying the whole load
        (``creep_sums``: C11, C22 per N^(2/3) and C23 per N, relative to the main point's).

        Parameters
        ----------
        A : float
            Amplitude [m].

        Returns
        -------
        dict
            ``conicity``, ``eps_g_per_m``, ``eps_s_per_m``, ``roll_per_m``,
            ``contact_angle_rad`` (the main point's at y = 0), ``creep_sums`` (three
            factors), ``amplitude_m``.
        """
        def wavg(s, name, weight):
            w = [weight(s, p) for p in range(NPT)]
            tot = sum(w)
            return sum(wi * self.col(s, p, name) for p, wi in enumerate(w)) / np.where(
                tot > 0, tot, 1.0)

        spin = (lambda s, p: self.col(s, p, "share") * self.col(s, p, "k23"))  # noqa: E731
        dL, dR = wavg(0, "delta", spin), wavg(1, "delta", spin)
        i0 = int(np.argmin(np.abs(self.y)))
        sh = [self.col(0, p, "share")[i0] for p in range(NPT)]
        main = int(np.argmax(sh))
        sums = []
        for name, power in (("k11", 2 / 3), ("k22", 2 / 3), ("k23", 1.0)):
            ref = self.col(0, main, name)[i0]
            sums.append(float(sum(self.col(0, p, name)[i0] / ref * sh[p] ** power
                                  for p in range(NPT) if sh[p] > 0)))
        return {"amplitude_m": A, "conicity": 0.5 * self.harmonic(self.delta_r(), A),
                "eps_g_per_m": 0.5 * self.harmonic(self.lateral(0) - self.lateral(1), A),
                "eps_s_per_m": 0.5 * self.harmonic(dL - dR, A),
                "roll_per_m": self.harmonic(self.phi, A),
                "contact_angle_rad": float(self.col(0, main, "gamma")[i0]),
                "creep_sums": sums}

    def as_dict(self) -> dict:
        """A JSON-ready summary: the settings, the flange contact and, every 0.2 mm of the left
        wheel's displacement, the normal force per static wheel load on its flange (points at
        45 degrees or more) and on its tread, and the rail's deflection.

        Returns
        -------
        dict
        """
        keep = self.y >= 0
        steep = [np.tan(self.col(0, p, "gamma")) >= FLANGE_TAN for p in range(NPT)]
        share = [self.col(0, p, "share") for p in range(NPT)]
        flange = sum(np.where(steep[p], share[p], 0.0) for p in range(NPT))
        tread = sum(np.where(steep[p], 0.0, share[p]) for p in range(NPT))
        return {"wheel": self.wheel, "rail": self.rail, "two_point_contact_m": self.two_point,
                "rail_lateral_stiffness_n_per_m": self.rail_stiffness,
                "wheel_load_n": self.wheel_load, "grid_m": GRID,
                "y_m": self.y[keep][::10].tolist(),
                "flange_share": flange[keep][::10].tolist(),
                "tread_share": tread[keep][::10].tolist(),
                "rail_shift_left_m": self.rail_shift[0][keep][::10].tolist(), **self.info}


@dataclass(frozen=True)
class PointSettings:
    """What the two-point tables are made with besides the profiles and the track.

    Attributes
    ----------
    wheel_load : float
        Static wheel load Q0 [N].
    G, nu : float
        Shear modulus [Pa] and Poisson's ratio of the steel.
    rail_stiffness : float
        Lateral stiffness of each rail k_r [N/m].
    y_max : float
        Largest absolute displacement tabulated [m].
    """

    wheel_load: float = 55e3
    G: float = 8e10
    nu: float = 0.28
    rail_stiffness: float = RAIL_LATERAL_STIFFNESS
    y_max: float = Y_MAX


def point_tables(wheel: WR.Profile, rail: WR.Profile, track: WR.Track | None = None,
                 settings: PointSettings | None = None, cache: bool = True) -> PointTables:
    """The two-point contact tables of a wheelset on its track (module docstring), from the
    cache when made before.

    Parameters
    ----------
    wheel, rail : Profile
        The profiles.
    track : Track, optional
        The track (default: standard gauge, 1360 mm flange backs, 1:40).
    settings : PointSettings, optional
        Wheel load, steel, rails' stiffness, range.
    cache : bool
        Read and write the on-disk cache.

    Returns
    -------
    PointTables

    Raises
    ------
    ProfileError
        Profiles that cannot be placed, or a setting out of range.
    """
    c = settings or PointSettings()
    if not (c.wheel_load > 0 and c.G > 0 and 0 <= c.nu < 0.5 and c.rail_stiffness > 0
            and 0.005 <= c.y_max <= 0.03):
        raise WR.ProfileError(f"contact points: {c}: expected positive values, 0 <= nu < 0.5 "
                              "and 5 mm <= y_max <= 30 mm")
    track = track or WR.Track()
    key = _key(wheel, rail, track, c)
    path = _cache_dir() / f"{key}.npz" if cache else None
    if path is not None and path.exists():
        try:
            return _read(path, wheel.name, rail.name)
        except (OSError, ValueError, KeyError):
            pass
    tab = _compute(wheel, rail, track, c)
    if path is not None:
        _write(path, tab)
    return tab


def _compute(wheel, rail, track, c: PointSettings) -> PointTables:
    import time

    Q, G, nu, kr, y_max = c.wheel_load, c.G, c.nu, c.rail_stiffness, c.y_max
    t0 = time.perf_counter()
    sd = _side(wheel, rail, track, G, nu)
    rows, yabs = [], []
    centre = _row(sd, 0.0, 0.0, Q)
    H0 = centre["L"]["lateral"]
    centre["u"] = (0.0, 0.0)
    rows.append(centre)
    yabs.append(0.0)
    climb, jumps = None, []
    ys, ys_prev, uR, phi = 0.0, 0.0, 0.0, centre["phi"]
    sw = _Sweep(Q=Q, H0=H0, kr=kr)
    for y in np.arange(1, int(round(y_max / ROW_Y)) + 1) * ROW_Y:
        try:
            got = _at(sd, sw, float(y), ys, 2 * ys - ys_prev, uR, phi)
        except ValueError:         # the wheel off the rail's head: the tables end here
            break
        if got is None:
            # no equilibrium with the wheel pushed on: the lateral force falls as it climbs
            # its flange (the contact moving to the flange's rounded top)
            climb = yabs[-1]
            break
        r, root, uR = got
        if abs(root - (2 * ys - ys_prev)) > SNAP or abs(r["y"] - y) > 1e-7:
            jumps.append(float(y))
        ys_prev, ys, phi = ys, root, r["phi"]
        if r["y"] > yabs[-1]:
            rows.append(r)
            yabs.append(float(r["y"]))
    yabs = np.array(yabs)
    cols = {}
    for s in ("L", "R"):
        out, prev = [], None
        for r in rows:
            c, prev = _columns(r[s], Q, prev)
            out.append(c)
        cols[s] = _filled(np.array(out))
    phi = np.array([r["phi"] for r in rows])
    shift = np.array([r.get("u", (0.0, 0.0)) for r in rows])
    # Kalker's coefficients of each loaded point at its a/b, per N^(2/3) and per N
    for s in ("L", "R"):
        c = cols[s]
        for i in range(c.shape[0]):
            for p in range(NPT):
                a1, b1 = c[i, p, 4], c[i, p, 5]
                if a1 <= 0 or b1 <= 0:
                    continue
                kal = kalker_coefficients(min(max(a1 / b1, 0.1), 10.0), nu)
                ab = a1 * b1
                c[i, p, 6] = G * ab * kal["C11"]
                c[i, p, 7] = G * ab * kal["C22"]
                c[i, p, 8] = G * ab ** 1.5 * kal["C23"]
    ygrid = np.arange(0.0, yabs[-1] + 1e-12, GRID)
    res = {s: np.array([[np.interp(ygrid, yabs, cols[s][:, p, j]) for j in range(len(COLUMNS))]
                        for p in range(NPT)]) for s in ("L", "R")}
    phig = np.interp(ygrid, yabs, phi)
    sh = np.array([np.interp(ygrid, yabs, shift[:, k]) for k in range(2)])
    # mirror: the left wheel at -y is the right one at +y, the roll changes sign
    Y = np.concatenate([-ygrid[:0:-1], ygrid])
    full = np.empty((2, NPT, len(COLUMNS), len(Y)))
    for p in range(NPT):
        for j in range(len(COLUMNS)):
            full[0, p, j] = np.concatenate([res["R"][p, j][:0:-1], res["L"][p, j]])
            full[1, p, j] = np.concatenate([res["L"][p, j][:0:-1], res["R"][p, j]])
    phiY = np.concatenate([-phig[:0:-1], phig])
    shY = np.array([np.concatenate([sh[1][:0:-1], sh[0]]), np.concatenate([sh[0][:0:-1], sh[1]])])
    flange = np.zeros(len(ygrid), bool)
    for p in range(NPT):
        flange |= (res["L"][p, 0] > 1e-6) & (np.tan(res["L"][p, 1]) >= FLANGE_TAN)
    two = float(ygrid[np.argmax(flange)]) if flange.any() else None
    info = {"method": "elastic (Hertz) normal contact at up to two points per wheel, each "
                      "wheel carrying its load vertically; rails yielding laterally under the "
                      "normal forces' lateral parts",
            "flange_climbs_at_m": climb, "jumps_m": _ranges(jumps), "rows": len(rows),
            "seconds": round(time.perf_counter() - t0, 2),
            "wheel_source": wheel.source, "rail_source": rail.source,
            "track": {"gauge_m": track.gauge, "back_to_back_m": track.back_to_back,
                      "inclination": track.inclination, "r0_m": track.r0},
            "centred_rolling_radius_m": float(0.5 * (res["L"][0, 3][0] + res["R"][0, 3][0]))}
    return PointTables(wheel.name, rail.name, Y, full, phiY, shY, Q, kr, two, info)


def _ranges(ys: list, gap: float = 3 * ROW_Y) -> list:
    """Sorted positions as [from, to] stretches (those closer than ``gap`` joined)."""
    out: list = []
    for y in ys:
        if out and y - out[-1][1] <= gap:
            out[-1][1] = y
        else:
            out.append([y, y])
    return out


# ---------------------------------------------------------------------------------------------
# cache
# ---------------------------------------------------------------------------------------------
def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "dampfit" / "contact"


def _key(wheel, rail, track, c: PointSettings) -> str:
    h = hashlib.sha256()
    for a in (wheel.y, wheel.z, rail.y, rail.z):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    h.update(repr((VERSION, track, c, GRID, WINDOW, SEPARATION, ROW_Y, SNAP)).encode())
    return h.hexdigest()[:24]


def _write(path: Path, tab: PointTables) -> None:
    import json
    import tempfile

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, y=tab.y, table=tab.table, phi=tab.phi, rail_shift=tab.rail_shift,
                     scalars=np.array([tab.wheel_load, tab.rail_stiffness,
                                       np.nan if tab.two_point is None else tab.two_point]),
                     info=np.array(json.dumps(tab.info)))
        os.replace(tmp, path)
    except OSError:
        pass                         # no cache folder to be had: computed each time


def _read(path: Path, wheel: str, rail: str) -> PointTables:
    import json

    with np.load(path) as d:
        sc = d["scalars"]
        return PointTables(wheel, rail, d["y"], d["table"], d["phi"], d["rail_shift"],
                           float(sc[0]), float(sc[1]), None if np.isnan(sc[2]) else float(sc[2]),
                           {**json.loads(str(d["info"])), "cached": str(path)})
