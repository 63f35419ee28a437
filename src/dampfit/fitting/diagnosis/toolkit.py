"""What every stage of the effect search uses: the best of several fits, the values a model
holds, a model built from effects, and the words of a finding's evidence and of a rejection.
"""
from __future__ import annotations

from dampfit import models
from dampfit.fitting.diagnosis.holdout import rank_starts
from dampfit.fitting.diagnosis.rules import cheaper
from dampfit.fitting.effects import Effect
from dampfit.fitting.identify import SEARCH_FTOL, identify
from dampfit.fitting.prepare import Prepared
from dampfit.fitting.result import FitResult


def best_fit(tests: Prepared, model, starts, fixed, best: FitResult | None = None,
             rank: bool = False) -> FitResult | None:
    """The fit of lowest cost from several starts (a start the model refuses is skipped).

    Parameters
    ----------
    tests : Prepared
        The prepared campaign.
    model : DamperModel
    starts : list of dict
        Starting values (SI units).
    fixed : dict or None
        Values held.
    best : FitResult, optional
        Kept unless a start beats it.
    rank : bool
        Fit only the starts :func:`rank_starts` keeps.

    Returns
    -------
    FitResult or None
        None when every start was refused.
    """
    if rank:
        try:
            starts = rank_starts(tests, model, starts, fixed)
        except models.ModelError:
            pass
    for st in starts:
        try:
            r = identify(tests, model, start=st, fixed=fixed or None, progress=False,
                         ftol=SEARCH_FTOL)
        except models.ModelError:
            continue
        if cheaper(r.metrics["cost"], None if best is None else best.metrics["cost"]):
            best = r
    return best


def rejection(eff: Effect, reason: str, step: int, res: FitResult | None, ho_before: float,
              ho_after: float | None, what: str, in_sample_gain: float | None = None) -> dict:
    """A named cause tried and not accepted, with its measured gain (held-out, or in-sample
    when the held-out fits were spared: then ``holdout_nrmse_after`` is None).

    Parameters
    ----------
    eff : Effect
    reason : str
        Why it was tried.
    step : int
        The search step.
    res : FitResult or None
        Its fit.
    ho_before, ho_after : float
        Held-out NRMSE before and with it (``ho_after`` None when not measured).
    what : str
        What was measured, in words.
    in_sample_gain : float, optional

    Returns
    -------
    dict
        An entry of the JSON's ``rejected``.
    """
    out = {"effect": eff.name, "reason_named": reason, "step": step,
           "nrmse_after": None if res is None else res.metrics["nrmse"],
           "holdout_nrmse_before": ho_before, "holdout_nrmse_after": ho_after,
           "holdout_gain": None if ho_after is None else 1.0 - ho_after / ho_before,
           "params": {} if res is None else
           {p: res.values[p] for p in eff.params if p in res.values},
           "text": f"{eff.name} was tried because {reason}: {what}"}
    if in_sample_gain is not None:
        out["in_sample_gain"] = in_sample_gain
    return out


def fixed_for(model, *held: dict) -> dict:
    """The held parameter values that ``model`` has (a law replaced by another drops its
    own).

    Parameters
    ----------
    model : DamperModel
    *held : dict
        Held values, later ones overriding earlier ones.

    Returns
    -------
    dict
    """
    out = {}
    for h in held:
        out.update({k: v for k, v in h.items() if k in model.params})
    return out


def evidence(eff: Effect, fit: FitResult, before: float, after: float, ho_b: float,
             ho_a: float) -> str:
    """A finding's evidence in words: the effect's physics, its values and its gains (NRMSE
    before and after, in-sample and held-out, dimensionless).

    Parameters
    ----------
    eff : Effect
        The effect found.
    fit : FitResult
        The fit with the effect.
    before, after : float
        In-sample NRMSE without and with the effect.
    ho_b, ho_a : float
        Held-out NRMSE without and with the effect.
    """
    vals = ", ".join(f"{p} = {fit.values[p]:.4g} {fit.model.params[p].unit}"
                     for p in eff.params if p in fit.values and p not in eff.fixed)
    return (f"{eff.physics} ({vals}) removes the residual signature '{eff.signature}': NRMSE "
            f"{100 * before:.2f} -> {100 * after:.2f} % in-sample, {100 * ho_b:.2f} -> "
            f"{100 * ho_a:.2f} % on held-out tests")


def model_of(base: str, effects: list) -> models.DamperModel:
    """The ``base`` model extended by ``effects`` in order.

    Parameters
    ----------
    base : str
        The base model's name.
    effects : list of Effect
        The effects, in the order they extend it.
    """
    m = models.get_model(base)
    for e in effects:
        m = e.extend(m)
    return m


