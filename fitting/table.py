"""Fitting a dashpot law to a force-velocity characteristic table.

A table is peak force against peak velocity, for rebound and compression (as a shock dyno or a
paper such as seed 002 Table 1 gives it).  The law is fitted to the relative errors of every
point (each point weighs the same whatever its force), with lmfit; ``symmetric`` ties the
compression branch to the rebound branch.  Reported: parameters, and the relative error of
each point.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import lmfit
import numpy as np

from models import laws

from .identify import FitError


@dataclass
class Characteristic:
    velocity: np.ndarray            # m/s, positive
    rebound: np.ndarray | None      # N, positive
    compression: np.ndarray | None  # N, negative
    source: str = ""


def read_table(path) -> Characteristic:
    """CSV with a velocity column (``velocity_mms`` or ``velocity_m_per_s``) and rebound and
    compression force columns (names containing 'rebound'/'compression', preferring 'test'
    columns over 'model' ones; unit N, or kN when the name says so)."""
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise FitError(f"{p}: no such table")
    try:
        df = pd.read_csv(p, comment="#")
    except Exception as exc:
        raise FitError(f"{p}: not a CSV table ({exc})") from None
    cols = {c.lower(): c for c in df.columns}
    vcol = next((cols[c] for c in cols if c.startswith("velocity") or c in ("v", "speed")), None)
    if vcol is None:
        raise FitError(f"{p}: no velocity column among {list(df.columns)}")
    from models import units as U

    def si(col: str, quantity: str, default: str, fallback: tuple[str, str]) -> np.ndarray:
        """The column in SI, its unit from the header (models.units), else ``fallback``
        (a unit named anywhere in the name: velocity_mm_per_s, rebound_test_kn)."""
        _, unit = U.parse_header(col)
        if unit is None:
            unit = fallback[1] if fallback[0] in col.lower() else default
        if U.unit_quantity(unit) != quantity:
            raise FitError(f"{p}: column {col!r} has the unit {unit!r}, not a {quantity}")
        return U.to_si(df[col].to_numpy(float), unit)

    v = si(vcol, "velocity", "m/s", ("mm", "mm/s"))

    def pick(word):
        cand = [c for c in df.columns if word in c.lower() and "error" not in c.lower()]
        cand.sort(key=lambda c: 0 if "test" in c.lower() or "meas" in c.lower() else 1)
        if not cand:
            return None
        return si(cand[0], "force", "n", ("kn", "kn"))

    reb, com = pick("rebound"), pick("compression")
    if reb is None and com is None:
        raise FitError(f"{p}: no rebound or compression force column")
    if com is not None:
        com = -np.abs(com)  # compression forces are negative in dampfit
    if reb is not None:
        reb = np.abs(reb)
    if np.any(~np.isfinite(v)) or np.any(v <= 0):
        raise FitError(f"{p}: velocities must be positive numbers")
    return Characteristic(v, reb, com, str(p))


LAWS = {
    "linear": (["c"], lambda v, p, side: p["c"] * v),
    "bilinear": (["c1", "v_knee", "c2"], lambda v, p, side: laws.bilinear(
        v, p[f"c1_{side}"], p[f"v_knee_{side}"], p[f"c2_{side}"], 1, 1, 1)),
    "power_law": (["c", "n"], lambda v, p, side: laws.power_law(
        v, p[f"c_{side}"], p[f"n_{side}"], 1.0, 1.0)),
}


def fit_table(ch: Characteristic, law: str = "bilinear", symmetric: bool = False) -> dict:
    if law not in LAWS:
        raise FitError(f"unknown law {law!r}; laws: {', '.join(LAWS)}")
    names, fn = LAWS[law]
    sides = [s for s, f in (("rebound", ch.rebound), ("compression", ch.compression))
             if f is not None]
    P = lmfit.Parameters()
    v = ch.velocity
    for side in sides:
        F = np.abs(ch.rebound if side == "rebound" else ch.compression)
        c0 = float(np.sum(F * v) / np.sum(v * v))
        start = {"c": c0, "c1": 2 * c0, "v_knee": float(np.median(v)), "c2": 0.5 * c0,
                 "n": 0.7}
        for n in names:
            key = f"{n}_{side}" if law != "linear" else (f"c_{side}")
            lo = 1e-6 if n == "v_knee" else (0.05 if n == "n" else 1.0)
            hi = 10.0 if n == "v_knee" else (3.0 if n == "n" else 1e9)
            if symmetric and side != sides[0]:
                P.add(key, expr=f"{n}_{sides[0]}" if law != "linear" else f"c_{sides[0]}")
            else:
                P.add(key, value=start[n], min=lo, max=hi)
    if law == "linear":
        def model(p, side):
            return p[f"c_{side}"] * v
    else:
        def model(p, side):
            return fn(v, p, side)

    def resid(params):
        p = params.valuesdict()
        out = []
        for side in sides:
            F = np.abs(ch.rebound if side == "rebound" else ch.compression)
            out.append(model(p, side) / F - 1.0)
        return np.concatenate(out)

    res = None
    knees = np.geomspace(v.min() * 0.5, v.max(), 8) if law == "bilinear" else [None]
    for vk in knees:  # the knee makes the problem multi-modal: several starts
        Q = P.copy()
        if vk is not None:
            for side in sides:
                if Q[f"v_knee_{side}"].expr is None:
                    Q[f"v_knee_{side}"].value = vk
        with warnings.catch_warnings():  # lmfit warns on a singular covariance (few points)
            warnings.simplefilter("ignore", RuntimeWarning)
            r = lmfit.minimize(resid, Q, method="least_squares")
        if res is None or r.chisqr < res.chisqr:
            res = r
    p = res.params.valuesdict()
    points = []
    for side in sides:
        F = ch.rebound if side == "rebound" else ch.compression
        sim = model(p, side) * (1 if side == "rebound" else -1)
        for vi, fi, si in zip(v, F, sim):
            points.append({"side": side, "velocity_mms": vi * 1e3, "force_n": float(fi),
                           "fitted_n": float(si), "error_pct": float(100 * (si - fi) / fi)})
    params = {k: {"value": float(x.value), "stderr": None if x.stderr is None else float(x.stderr),
                  "unit": _unit(k, law)} for k, x in res.params.items()}
    return {"law": law, "symmetric": symmetric, "params": params, "points": points,
            "max_abs_error_pct": max(abs(q["error_pct"]) for q in points),
            "rms_error_pct": float(np.sqrt(np.mean([q["error_pct"] ** 2 for q in points]))),
            "converged": bool(res.success), "source": ch.source}


def _unit(name: str, law: str) -> str:
    if name.startswith("v_knee"):
        return "m/s"
    if name.startswith("n_"):
        return "-"
    if name.startswith("c_") and law == "power_law":
        return "N (s/m)^n"
    return "N s/m"
