"""The score test of the catalogue's effects against a fit's residual (see
:func:`score_effects`), and the channel delays the data suggest."""
from __future__ import annotations

import numpy as np

from dampfit import models
from dampfit.fitting.effects import Effect
from dampfit.fitting.identify import Fitter
from dampfit.fitting.result import FitResult
from dampfit.fitting.sanity import delay_from_xcorr

# channel delays under this [s] are left to the effect's usual start
MIN_DELAY_GUESS = 2e-4


def _parts(fitter: Fitter, values: dict) -> list[np.ndarray]:
    _, parts, _ = fitter.residual_parts(values)
    return [p * ft.weight for p, ft in zip(parts, fitter.tests)]


def base_jacobian(fitter: Fitter, values: dict, names: list[str], r: np.ndarray) -> np.ndarray:
    """Columns d r / d log(p) of the (offset-profiled, weighted) residual for the fitted
    parameters, by forward differences: the directions the base model can already move in.

    Parameters
    ----------
    fitter : Fitter
        A fitter of the base model on the prepared tests.
    values : dict
        The base fit's values (SI units).
    names : list of str
        The fitted parameters.
    r : numpy.ndarray
        The weighted residual at ``values`` (dimensionless).

    Returns
    -------
    numpy.ndarray
        One column per parameter the model accepts a step of.
    """
    cols = []
    for n in names:
        v = values[n]
        h = 1e-4 * abs(v) if v != 0 else 1e-8
        try:
            rp = np.concatenate(_parts(fitter, {**values, n: v + h}))
        except models.ModelError:
            continue
        cols.append((rp - r) / h * (abs(v) if v != 0 else 1.0))
    return np.column_stack(cols) if cols else np.zeros((len(r), 0))


def delay_guesses(fit: FitResult) -> list[float]:
    """Channel delays the data suggest: the joint cross-correlation lag of the measured force
    against the model's, and the median of the per-test lags (see
    :func:`fitting.sanity.delay_from_xcorr`); lags under 0.2 ms are left to the usual start.

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    list of float
        Delays [s].
    """
    xc = delay_from_xcorr(fit)
    per = sorted(xc["per_test"].values())
    out = []
    for d in (xc["joint_s"], float(np.median(per)) if per else 0.0):
        if d > MIN_DELAY_GUESS and all(abs(d - o) > 0.1 * o for o in out):
            out.append(float(d))
    return out


def score_effects(camp_tests, fit: FitResult, cands: list[Effect],
                  held: dict | None = None, extra_probes: dict | None = None) -> list[dict]:
    """Score test (Lagrange multiplier form) of every candidate effect against the residual of
    ``fit``: the probe's change of the residual, projected off the directions the base model's
    own parameters span (what a refit of the base could absorb anyway), and the share of the
    residual that the best positive multiple of that projection removes.

    Parameters
    ----------
    camp_tests : Prepared
        The prepared campaign.
    fit : FitResult
        The current fit.
    cands : list of Effect
        The candidates.
    held : dict, optional
        Parameters held fixed (not among the directions projected off).
    extra_probes : dict, optional
        Further probes by effect name (e.g. delays from the data).

    Returns
    -------
    list of dict
        effect, score (share of the residual energy, 0..1), probe; best first.
    """
    base_vals = dict(fit.values)
    with Fitter(fit.model, camp_tests, h_max=fit.h_max) as f0:
        r = np.concatenate(_parts(f0, base_vals))
        names = [p.name for p in fit.model.params
                 if p.vary and p.name in base_vals and p.name not in (held or {})]
        J = base_jacobian(f0, base_vals, names, r)
    rr = float(r @ r)
    scores = []
    for eff in cands:
        probes = eff.probes(base_vals) + list((extra_probes or {}).get(eff.name, []))
        if not probes:
            # no small setting of it means "almost absent" (a law in place of another):
            # tried only when the description names it
            scores.append({"effect": eff.name, "score": 0.0, "probe": None})
            continue
        model = eff.extend(fit.model)
        fitter = Fitter(model, camp_tests, h_max=fit.h_max)
        best = (0.0, None)
        # the base values the extended model still has (an element may replace another)
        null = {k: v for k, v in {**model.defaults(), **base_vals}.items() if k in model.params}
        for name in eff.params:  # effect switched off
            if name in ("force_ratio", "position_bypass_force_ratio"):
                null[name] = 1.0
            elif name in ("f_c", "mass", "delay", "kappa", "play", "k_gas", "f_gas"):
                null[name] = 0.0
        if eff.name == "stiffness_asymmetry":
            null["k_t"] = null["k_c"] = base_vals.get("k_s", 10e6)
        if eff.name == "friction_asymmetry":
            null["f_c_rebound"] = null["f_c_compression"] = base_vals.get("f_c", 0.0)
        try:
            r0 = np.concatenate(_parts(fitter, {**null, **eff.fixed}))
            for probe in probes:
                vals = {**null, **probe, **eff.fixed}
                if "force_ratio" in probe and "position_bypass_force_ratio" in model.params:
                    vals["position_bypass_force_ratio"] = vals.pop("force_ratio")
                d = np.concatenate(_parts(fitter, vals)) - r0
                if J.shape[1]:
                    d = d - J @ np.linalg.lstsq(J, d, rcond=None)[0]
                dd = float(d @ d)
                if dd <= 0:
                    continue
                a = -float(d @ r0) / dd  # residual becomes r0 + a d
                if a <= 0:
                    continue
                expl = (a * a * dd) / rr
                if expl > best[0]:
                    best = (min(expl, 1.0), probe)
        except models.ModelError:
            pass
        finally:
            fitter.close()
        scores.append({"effect": eff.name, "score": best[0], "probe": best[1]})
    scores.sort(key=lambda s: -s["score"])
    return scores

