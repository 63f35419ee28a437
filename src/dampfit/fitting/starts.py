"""Starting values of a fit read off the data: points on the dashpot law (at peak velocity,
at peak force, from the whole sweep), a bilinear law through them, the series stiffness from
the fastest test's complex stiffness, and the grid of valve thresholds."""
from __future__ import annotations

import math

import numpy as np

from dampfit import models
from dampfit.fitting.prepare import FitTest
from dampfit.models.frequency import first_harmonic
import itertools


def peak_points(tests: list[FitTest]) -> list[tuple[float, float, float]]:
    """(peak velocity, rebound force, compression force, frequency) at mid-stroke, per test
    (the load-cell offset is still in the forces: small against peak forces, and the fit
    profiles it out).

    Parameters
    ----------
    tests : list of FitTest
        Prepared tests.

    Returns
    -------
    list of tuple
        (v [m/s], F_rebound [N], F_compression [N], f [Hz]).
    """
    out = []
    for ft in tests:
        m = ft.mask
        x, f = ft.x[m], ft.force[m]
        v = ft.dxdt()[m]
        near = np.abs(x - x.mean()) < 0.1 * ft.amplitude
        reb, com = near & (v > 0), near & (v < 0)
        if reb.any() and com.any():
            out.append((ft.velocity, float(np.median(f[reb])), float(np.median(f[com])),
                        ft.frequency))
    return out


def whole_cycles(ft: FitTest, closed: bool = False, min_samples: int = 8) -> list[np.ndarray]:
    """Sample indices of every whole evaluated cycle of a test (``closed``: with the first
    sample of the next cycle, so that a loop integral closes).

    Parameters
    ----------
    ft : FitTest
    closed : bool
    min_samples : int
        Samples a cycle needs.

    Returns
    -------
    list of numpy.ndarray
        Index arrays into the test's record.
    """
    idx = np.flatnonzero(ft.mask)
    if len(idx) < min_samples:
        return []
    t = ft.t[idx]
    n = int(np.floor((t[-1] - t[0]) * ft.frequency + 1e-6))
    out = []
    for k in range(n):
        a, b = t[0] + k / ft.frequency, t[0] + (k + 1) / ft.frequency
        sel = idx[(t >= a) & ((t <= b) if closed else (t < b))]
        if len(sel) >= min_samples:
            out.append(sel)
    return out


def peak_force_points(tests: list[FitTest]) -> list[tuple[float, float, float, float]]:
    """Points on the dashpot law from the instants of peak force, per cycle (median over the
    cycles of each test).  At a force extremum dF/dt = 0, so the series spring does not move
    and the piston velocity equals the driven velocity: (v(t_Fmax), F_max) lies on the law of a
    Maxwell element at any frequency, where the force at peak velocity (mid-stroke) is far below
    it once the loop is elastic (w c / k near 1).  Returned as (v, F_rebound, nan, f) and
    (v, nan, F_compression, f) in the form of :func:`peak_points`.

    Parameters
    ----------
    tests : list of FitTest
        Prepared tests.

    Returns
    -------
    list of tuple
        (v [m/s], F_rebound [N] or nan, F_compression [N] or nan, f [Hz]).
    """
    out = []
    for ft in tests:
        v = ft.dxdt()
        reb, com = [], []
        for sel in whole_cycles(ft):
            ff, vv = ft.force[sel], v[sel]
            i, j = int(np.argmax(ff)), int(np.argmin(ff))
            reb.append((vv[i], ff[i]))
            com.append((vv[j], ff[j]))
        if reb:
            vr, fr = np.median(np.array(reb), axis=0)
            vc, fc = np.median(np.array(com), axis=0)
            if vr > 0:
                out.append((float(vr), float(fr), float("nan"), ft.frequency))
            if vc < 0:
                out.append((float(-vc), float("nan"), float(fc), ft.frequency))
    return out


def bilinear_start(points) -> dict[str, float]:
    """c1, v_knee, c2 per direction from peak force vs peak velocity (lowest frequency at each
    velocity: the most quasi-static).  Least squares of F = c1 min(v, vk) + c2 max(v - vk, 0)
    over a grid of knee velocities.

    Parameters
    ----------
    points : list of tuple
        (v [m/s], F_rebound [N], F_compression [N], f [Hz]), nan where a side is absent.

    Returns
    -------
    dict
        c1_* [N s/m], v_knee_* [m/s], c2_* [N s/m] of the sides the points have.
    """
    by_v = {}
    for v, fr, fc, f in points:
        key = (round(v, 4), math.isnan(fr), math.isnan(fc))
        if key not in by_v or f < by_v[key][3]:
            by_v[key] = (v, fr, fc, f)
    pts = sorted(by_v.values())
    out = {}
    for side, idx, sign in (("rebound", 1, 1.0), ("compression", 2, -1.0)):
        v = np.array([p[0] for p in pts])
        F = np.array([sign * p[idx] for p in pts])
        ok = np.isfinite(F) & (F > 0)
        v, F = v[ok], F[ok]
        if len(v) == 0:
            continue
        if len(v) < 3:
            c = float(np.sum(F * v) / np.sum(v * v))
            out.update({f"c1_{side}": c, f"c2_{side}": 0.1 * c, f"v_knee_{side}": float(v.max())})
            continue
        best = None
        for vk in np.geomspace(v.min() * 0.5, v.max(), 40):
            A = np.column_stack([np.minimum(v, vk), np.maximum(v - vk, 0.0)])
            coef, *_ = np.linalg.lstsq(A, F, rcond=None)
            if np.any(coef <= 0):
                continue
            sse = float(np.sum((A @ coef - F) ** 2))
            if best is None or sse < best[0]:
                best = (sse, vk, coef)
        if best is None:
            c = float(np.sum(F * v) / np.sum(v * v))
            out.update({f"c1_{side}": c, f"c2_{side}": c, f"v_knee_{side}": float(v.max())})
        else:
            _, vk, (c1, c2) = best
            out.update({f"c1_{side}": float(c1), f"c2_{side}": float(c2),
                        f"v_knee_{side}": float(vk)})
    return out


def stiffness_start(tests: list[FitTest]) -> float | None:
    """k_s = 1 / Re(1/K*) of the fastest test (a Maxwell element: 1/K* = 1/k_s + 1/(i w c)).

    Parameters
    ----------
    tests : list of FitTest
        Prepared tests.

    Returns
    -------
    float or None
        k_s [N/m]; None without a first harmonic or with a non-positive real part.
    """
    ft = max(tests, key=lambda t: t.frequency)
    m = ft.mask
    try:
        h = first_harmonic(ft.t[m], ft.x[m] - ft.x[m].mean(), ft.force[m], ft.frequency)
    except ValueError:
        return None
    inv = 1.0 / h.kstar
    return 1.0 / inv.real if inv.real > 0 else None


def fv_samples(tests: list[FitTest], bins: int = 12) -> list[tuple[float, float, float, float]]:
    """A force-velocity characteristic from every evaluated sample: per test the median force
    (about the test's mean) in velocity bins, rebound and compression; returned in the form of
    :func:`peak_points` so that one test, which sweeps 0..v_peak, gives a whole curve.

    Parameters
    ----------
    tests : list of FitTest
        Prepared tests.
    bins : int
        Velocity bins per test.

    Returns
    -------
    list of tuple
        (v [m/s], F_rebound [N], F_compression [N], f [Hz]).
    """
    out = []
    for ft in tests:
        m = ft.mask
        v = ft.dxdt()[m]
        f = ft.force[m] - np.median(ft.force[m])
        edges = np.linspace(0.15, 1.0, bins + 1) * ft.velocity
        for a, b in itertools.pairwise(edges):
            reb = (v >= a) & (v < b)
            com = (v <= -a) & (v > -b)
            if reb.sum() >= 3 and com.sum() >= 3:
                out.append((0.5 * (a + b), float(np.median(f[reb])), float(np.median(f[com])),
                            ft.frequency))
    return out


def starting_values(model: models.DamperModel, tests: list[FitTest]) -> dict[str, float]:
    """Starting values of ``model`` read off the data: the law from the peak-force points
    (or the whole sweep when they give too few speeds), the series stiffness from the
    fastest test's complex stiffness.

    Parameters
    ----------
    model : DamperModel
    tests : list of FitTest

    Returns
    -------
    dict
        Starting values by parameter name (SI units), clipped to the parameters' bounds.
    """
    start: dict[str, float] = {}
    pts = peak_force_points(tests)
    if len({round(p[0], 4) for p in pts}) < 6:  # too few velocities: use the whole sweep
        pts = pts + fv_samples(tests)
    names = set(model.params.names())
    bil = bilinear_start(pts) if pts else {}
    if "c1_rebound" in names:
        start.update({k: v for k, v in bil.items() if k in names})
    if "c" in names and pts:  # linear law: mean F / v
        v = np.array([p[0] for p in pts])
        F = np.array([np.nanmean([p[1], -p[2]]) for p in pts])  # one side may be absent
        ok = np.isfinite(F)
        start["c"] = float(np.sum(F[ok] * v[ok]) / np.sum(v[ok] * v[ok]))
    k = stiffness_start(tests)
    if k:
        for name in ("k_s", "k", "k_t", "k_c"):
            if name in names and not (name == "k_c" and model.has("parallel_stiffness")):
                start[name] = k
    if "k" in names and "k_c" in names and model.has("parallel_stiffness"):
        start.setdefault("k_c", 0.1 * start.get("k", 25e6))
    for p in model.params:
        if p.name in start:
            start[p.name] = float(np.clip(start[p.name], p.min, p.max))
    return start


def valve_starts(model, base: dict[str, float]) -> list[dict[str, float]]:
    """A small grid of starts for the valve thresholds (multi-start).

    Parameters
    ----------
    model : DamperModel
    base : dict
        The other parameters' starting values.

    Returns
    -------
    list of dict
        ``base`` with every combination of t_open [s] / x_h [m] and force ratio of the grid.
    """
    starts = [dict(base)]
    if model.has("fsd_bypass"):
        starts = [{**s, "t_open": t, "force_ratio": r} for s in starts
                  for t in (0.15, 0.3, 0.6, 1.2, 2.5) for r in (0.3, 0.6)]
    if model.has("position_bypass"):
        starts = [{**s, "x_h": x, model_ratio_name(model, "position_bypass"): 0.5}
                  for s in starts for x in (0.01, 0.02, 0.03, 0.04, 0.06)]
    return starts


def model_ratio_name(model, element: str) -> str:
    """The name of a by-pass element's force ratio in ``model`` (a model with both valves
    names the position by-pass's ``position_bypass_force_ratio``).

    Parameters
    ----------
    model : DamperModel
    element : str
        ``"position_bypass"`` or ``"fsd_bypass"``.

    Returns
    -------
    str
    """
    return "force_ratio" if "position_bypass_force_ratio" not in model.params else \
        ("position_bypass_force_ratio" if element == "position_bypass" else "force_ratio")


def valve_names(model) -> list[str]:
    """The varied valve parameters of ``model`` (fitted in stages by ``identify``).

    Parameters
    ----------
    model : DamperModel

    Returns
    -------
    list of str
    """
    return [p.name for p in model.params if p.vary and p.name in
            ("t_open", "x_h", "force_ratio", "position_bypass_force_ratio")]

