"""Law-shape checks of a fitted dashpot law: a step at v = 0 (dry friction imitated by the
law), a coefficient on its bound, a digressive shape the bilinear law misses, and the largest
force the law carries."""
from __future__ import annotations

import numpy as np

from dampfit import models
from dampfit.fitting.result import FitResult

DEGENERATE_KNEE = 2e-3    # m/s: a knee below this with a steep first slope is a step at v = 0
DEGENERATE_RATIO = 10.0   # ... steep: c1 above this many times c2
# ... "far below the test speeds": DEGENERATE_KNEE, or this share of the slowest test's peak
# velocity (a sine spends 13 % of its time below a fifth of its peak)
DEGENERATE_KNEE_SHARE = 0.2
FLAT_KNEE = 0.4           # ... or a knee below this share of the top test speed
FLAT_GROWTH = 0.15        # ... above which the force grows by less than this up to the top
SHAPE_FOLLOWS_PCT = 3.0   # % RMS: a power law within this of the peak-force points follows them
SHAPE_MISSES_PCT = 2.0    # % RMS: the base law misses the peak-force points by more than this
SHAPE_BETTER = 0.5        # ... and the power law follows them at least this much closer
BOUND_RTOL = 1e-3         # a law coefficient within this (relative) of a bound is on it


def law_degeneracy(fit: FitResult) -> list[dict]:
    """Sides of a fitted bilinear law that have become a step at v = 0: a knee below 2 mm/s
    (or below a fifth of the slowest test's peak velocity) with c1 more than ten times c2.
    Physically that is no valve: it is a force of c1 v_knee that appears as soon as the piston
    moves, whatever the speed - dry friction imitated by the dashpot law.

    Parameters
    ----------
    fit : FitResult
        A fit whose model has a bilinear law (c1 [N s/m], v_knee [m/s], c2 [N s/m] per side).

    Returns
    -------
    list of dict
        Per degenerate side: side, step_n [N], v_knee_mms [mm/s], c1_ns_per_m, c2_ns_per_m
        [N s/m], growth_to_top (dimensionless), v_top_mms [mm/s].
    """
    v = fit.values
    out = []
    # "far below the test speeds": 2 mm/s, or a fifth of the slowest test's peak velocity (a
    # sine spends 13 % of its time below that)
    speeds = [ft.velocity for ft in fit.tests if ft.velocity > 0]
    knee_max = max(DEGENERATE_KNEE, DEGENERATE_KNEE_SHARE * min(speeds)) if speeds else DEGENERATE_KNEE
    v_top = max(speeds) if speeds else 0.0
    for side in ("rebound", "compression"):
        c1, vk, c2 = (v.get(f"c1_{side}"), v.get(f"v_knee_{side}"), v.get(f"c2_{side}"))
        if c1 is None or vk is None or c2 is None:
            continue
        steep = c1 > DEGENERATE_RATIO * max(c2, 1e-12)
        # or flat: above a knee low in the test speeds the force hardly grows any more (less
        # than FLAT_GROWTH of the step up to the top speed) - a force independent of speed
        growth = c2 * max(v_top - vk, 0.0) / max(c1 * vk, 1e-12)
        flat = vk < FLAT_KNEE * v_top and growth < FLAT_GROWTH
        if (vk < knee_max and steep) or (flat and steep):
            out.append({"side": side, "step_n": float(c1 * vk), "v_knee_mms": float(vk * 1e3),
                        "c1_ns_per_m": float(c1), "c2_ns_per_m": float(c2),
                        "growth_to_top": float(growth), "v_top_mms": float(v_top * 1e3)})
    return out


def law_shape_evidence(fit: FitResult) -> dict | None:
    """Does the fitted law miss the shape of the measured characteristic?  The instants of
    peak force put (v, F) on the law at any frequency (``peak_force_points``); a digressive
    power law F = c |v|^n is fitted to them per direction and compared with the fitted base
    law at the same points.  Evidence when the power law follows the points (within 3 % RMS,
    about their scatter), at least twice as closely as the base law, which misses them by
    more than 2 % RMS.  (A valve that opens spreads the points: no law follows them, and the
    valve is the cause to look for, not the law.)

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    dict or None
        reason (words), start (power-law starting values c [N (s/m)^n], n), base_rms_pct and
        power_rms_pct [% RMS]; None when there is no such evidence.
    """
    from dampfit.models.simulation import quasi_static_force

    from dampfit.fitting.identify import peak_force_points
    from dampfit.fitting.table import Characteristic, fit_table

    if not (fit.model.has("bilinear") or fit.model.has("smooth_bilinear")):
        return None
    pts = peak_force_points(fit.tests)
    spec = fit.model.compile(fit.values)
    start, base_err, pw_err = {}, [], []
    for side, col, sgn in (("rebound", 1, 1.0), ("compression", 2, -1.0)):
        rows = sorted((p[0], p[col]) for p in pts if not np.isnan(p[col]))
        if len({round(v, 4) for v, _ in rows}) < 4:
            return None
        v = np.array([r[0] for r in rows])
        f = np.array([r[1] for r in rows])
        ch = Characteristic(v, f if sgn > 0 else None, f if sgn < 0 else None)
        pw = fit_table(ch, "power_law")
        start[f"c_{side}"] = pw["params"][f"c_{side}"]["value"]
        start[f"n_{side}"] = pw["params"][f"n_{side}"]["value"]
        pw_err += [q["error_pct"] for q in pw["points"]]
        base_err += list(100 * (quasi_static_force(spec, sgn * v) - f) / f)
    b = float(np.sqrt(np.mean(np.square(base_err))))
    w = float(np.sqrt(np.mean(np.square(pw_err))))
    if b < SHAPE_MISSES_PCT or w > SHAPE_BETTER * b or w > SHAPE_FOLLOWS_PCT:
        return None
    reason = (f"the peak-force points (on the law at any frequency) follow a digressive curve "
              f"F = c |v|^n (n = {start['n_rebound']:.2f} rebound, {start['n_compression']:.2f} "
              f"compression) within {w:.1f} % RMS, which the fitted bilinear law misses by "
              f"{b:.1f} % RMS")
    return {"reason": reason, "start": start, "base_rms_pct": b, "power_rms_pct": w}


def base_law_questions(fit: FitResult) -> list[dict]:
    """Fitted values that say something about the physics rather than fit it: a law
    coefficient on its bound, a series stiffness the tests cannot measure; in the words of
    ``describe_residual``.

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    list of dict
        Entries of the JSON's ``wrong`` (text, tests, magnitude_n [N], where, and ``bound`` or
        ``unidentified``).
    """
    out = []
    v = fit.values
    steps = {d["side"] for d in law_degeneracy(fit)}
    speeds = [ft.velocity for ft in fit.tests]
    for side in ("rebound", "compression"):
        if side in steps:
            continue  # said as a step
        for name in (f"c1_{side}", f"v_knee_{side}", f"c2_{side}"):
            if name not in v or not fit.model.params[name].vary:
                continue
            prm = fit.model.params[name]
            low = np.isclose(v[name], prm.min, rtol=BOUND_RTOL)
            high = np.isclose(v[name], prm.max, rtol=BOUND_RTOL)
            if not (low or high):
                continue
            if name.startswith("c2") and low:
                text = (f"{name} is at its lower bound ({prm.min:g} {prm.unit}): above the knee "
                        f"at {1e3 * v[f'v_knee_{side}']:.3g} mm/s the {side} force does not grow "
                        "with speed at all - a relief valve that holds its pressure, or a dry "
                        "force; the bilinear law cannot say which")
            elif name.startswith("v_knee") and high:
                text = (f"{name} is at its upper bound ({prm.max:g} m/s): no knee within the "
                        f"test speeds (up to {1e3 * max(speeds):.0f} mm/s), the {side} law is "
                        "linear here and c2 is not measured")
            else:
                text = (f"{name} is at its {'lower' if low else 'upper'} bound ({v[name]:g} "
                        f"{prm.unit}): the {side} law the data ask for is outside what a "
                        "bilinear law with physical values gives")
            out.append({"text": text, "tests": [], "magnitude_n": 0.0, "where": "law shape",
                        "bound": name})
    series = "k_s" in v or "k_t" in v
    freqs = sorted({round(ft.frequency, 3) for ft in fit.tests})
    if series and len(freqs) < 2:
        k = v.get("k_s", v.get("k_t"))
        se = fit.stderr.get("k_s", fit.stderr.get("k_t"))
        out.append({"text": (f"the series stiffness ({k:.3g} N/m"
                             + (f" +- {se:.2g}" if se else "") + ") is not measured by these "
                             f"tests: all run at {freqs[0]:g} Hz, and only tests whose "
                             "frequencies bracket k_s / (2 pi c) separate stiffness from "
                             "damping; the card carries the value the fit ended at"),
                    "tests": [], "magnitude_n": 0.0, "where": "identifiability",
                    "unidentified": "k_s"})
    return out


def degeneracy_findings(fit: FitResult) -> list[dict]:
    """The degenerate law in the words of ``describe_residual``.

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    list of dict
        Entries of the JSON's ``wrong``, each with its ``law_step`` (see :func:`law_degeneracy`).
    """
    out = []
    for d in law_degeneracy(fit):
        out.append({
            "text": (f"the fitted dashpot law is a step in {d['side']}: it reaches "
                     f"{d['step_n']:.0f} N by {d['v_knee_mms']:.2g} mm/s (c1 = "
                     f"{d['c1_ns_per_m']:.3g} N s/m, {d['c1_ns_per_m'] / max(d['c2_ns_per_m'], 1e-12):.0f}"
                     f" times c2)" + (f" and grows by only {100 * d['growth_to_top']:.0f} % "
                                      f"more up to {d['v_top_mms']:.0f} mm/s"
                                      if d["growth_to_top"] < FLAT_GROWTH else "")
                     + ", a force that appears as soon as the piston moves whatever the speed: "
                     "dry friction imitated by the dashpot law; friction is tried in its place"),
            "tests": [], "magnitude_n": d["step_n"], "where": "law shape",
            "law_step": d})
    return out



def law_force_max(fit: FitResult) -> tuple[float, float]:
    """The largest force the fitted dashpot law carries up to the top test speed, and that
    speed.

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    force : float
        The largest |F| of the law [N].
    v_top : float
        The top test speed [m/s].
    """
    spec = fit.model.compile(fit.values)
    law = models.kernel.LAW_FUNCTIONS[spec.law_type]
    lp = spec.law_params
    v_top = max(ft.velocity for ft in fit.tests)
    worst = max(abs(law(s * v, lp)[0]) for s in (1.0, -1.0) for v in np.linspace(0, v_top, 21))
    return float(worst), float(v_top)

