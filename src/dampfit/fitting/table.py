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

from dampfit.models import laws

from dampfit.fitting.identify import FitError


@dataclass
class Characteristic:
    """A force-velocity characteristic table: positive velocities [m/s], the
    rebound forces [N, positive] and compression forces [N, negative] at them (either may be
    absent), and where it came from.
    """
    velocity: np.ndarray            # m/s, positive
    rebound: np.ndarray | None      # N, positive
    compression: np.ndarray | None  # N, negative
    source: str = ""


# the words a column name uses for each side, and for measured (rather than model) values
REBOUND_WORDS = ("rebound", "extension", "tension", "zug")
COMPRESSION_WORDS = ("compression", "bump", "druck")
MEASURED_WORDS = ("test", "meas", "gemessen", "messung", "versuch", "exp")


def read_table(path) -> Characteristic:
    """A force-velocity characteristic table, as a dyno, a lab sheet or a paper gives it: any
    delimiter and decimal separator (sniffed like a bench export), units in the header (see
    :mod:`models.units`: ``velocity_mms``, ``Speed [in/s]``, ``Kraft in kN``).

    Layouts: a positive velocity column with a rebound and a compression force column (names
    containing rebound/extension/tension/Zug and compression/bump/Druck; test or measured
    columns preferred over model ones; compression read as negative whatever its printed
    sign), or one signed velocity column with one force column (rebound rows v > 0).

    Parameters
    ----------
    path : str or Path
        The table file.
    """
    import pandas as pd

    from dampfit.bench.readers.csvtext import sniff_file
    from dampfit.bench.record import IngestError
    from dampfit.models import units as U

    p = Path(path)
    if not p.is_file():
        raise FitError(f"{p}: no such table")
    try:
        enc, sep, dec = sniff_file(p)
        df = pd.read_csv(p, comment="#", sep=sep if sep is not None else r"\s+",
                         decimal=dec, encoding=enc, engine="python")
    except IngestError as exc:
        raise FitError(str(exc)) from None
    except Exception as exc:
        raise FitError(f"{p}: not a CSV table ({exc})") from None
    names = {c: U.parse_header(c) for c in df.columns}

    def channel(c):
        name, _ = names[c]
        low = str(c).lower()
        return "velocity" if low.startswith("velocity") else U.channel_of(name)

    vcol = next((c for c in df.columns if channel(c) == "velocity"), None)
    if vcol is None:
        raise FitError(f"{p}: no velocity column among {list(df.columns)}")

    def si(col: str, quantity: str, default: str, fallback: tuple[str, str]) -> np.ndarray:
        """The column in SI, its unit from the header (models.units), else ``fallback``
        (a unit named anywhere in the name: velocity_mm_per_s, rebound_test_kn)."""
        unit = names[col][1]
        if unit is None:
            unit = fallback[1] if fallback[0] in str(col).lower() else default
        if U.unit_quantity(unit) != quantity:
            raise FitError(f"{p}: column {col!r} has the unit {unit!r}, not a {quantity}")
        vals = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
        bad = ~np.isfinite(vals)
        if bad.any():
            raise FitError(f"{p}: column {col!r}, row {int(np.argmax(bad)) + 1}: "
                           f"{df[col].iloc[int(np.argmax(bad))]!r} is not a number")
        return U.to_si(vals, unit)

    v = si(vcol, "velocity", "m/s", ("mm", "mm/s"))

    def pick(words):
        cand = [c for c in df.columns if c != vcol and "error" not in str(c).lower()
                and any(w in str(c).lower() for w in words)]
        cand.sort(key=lambda c: 0 if any(w in str(c).lower() for w in MEASURED_WORDS) else 1)
        if not cand:
            return None
        return si(cand[0], "force", "n", ("kn", "kn"))

    reb, com = pick(REBOUND_WORDS), pick(COMPRESSION_WORDS)
    if reb is None and com is None:
        force = [c for c in df.columns if c != vcol and channel(c) == "force"]
        if len(force) == 1 and np.any(v > 0) and np.any(v < 0):
            # one signed characteristic: rebound where the velocity is positive
            f = si(force[0], "force", "n", ("kn", "kn"))
            pos, neg = v > 0, v < 0
            vr, vc = v[pos], -v[neg]
            if len(vr) != len(vc) or not np.allclose(np.sort(vr), np.sort(vc), rtol=1e-6):
                raise FitError(f"{p}: a signed characteristic needs the same speeds in both "
                               "directions (one row at +v and one at -v)")
            o_r, o_c = np.argsort(vr), np.argsort(vc)
            return Characteristic(vr[o_r], np.abs(f[pos][o_r]), -np.abs(f[neg][o_c]), str(p))
        raise FitError(f"{p}: no rebound or compression force column among "
                       f"{list(df.columns)} (or one force column with signed velocities)")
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
    """Fit a dashpot law to a characteristic table by least squares on the relative
    force error (model / measured - 1), per side; the bilinear law from eight knee starts.
    Returns the law, its parameters (SI, standard errors), per point the measured and fitted
    force and the error [%], the largest and RMS error [%], and whether it converged.

    Parameters
    ----------
    ch : Characteristic
        The table.
    law : str
        A law of :data:`LAWS` (e.g. "bilinear", "linear", "power_law").
    symmetric : bool
        Compression takes rebound's parameters.
    """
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
