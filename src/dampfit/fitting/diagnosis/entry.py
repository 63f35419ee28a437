"""The diagnosis's entry point, :func:`diagnose`: one campaign searched by
:class:`~dampfit.fitting.diagnosis.search.EffectSearch`, or a device with a control input
searched at one operating point and fitted at every one (:func:`diagnose_by_control`).
"""
from __future__ import annotations

from dampfit.bench.campaign import Campaign
from dampfit.common.notes import Note
from dampfit.fitting.diagnosis.family import controlled
from dampfit.fitting.diagnosis.holdout import FOLDS, HoldOut
from dampfit.fitting.diagnosis.document import Diagnosis, DiagnosisError
from dampfit.fitting.diagnosis.rules import ACCURACY
from dampfit.fitting.diagnosis.search import EffectSearch


def control_groups(camp: Campaign):
    """The operating points of a campaign whose tests all carry a control input (a coil
    current, a command voltage) at two levels or more, else None.

    Parameters
    ----------
    camp : Campaign

    Returns
    -------
    (str, list) or None
        The quantity and the (input, tests) groups.
    """
    if not controlled(camp):
        return None
    from dampfit.fitting.bycontrol import group_by_control
    try:
        quantity, groups = group_by_control(camp)
    except Exception:  # mixed quantities: diagnosed as one device, said by the fit
        return None
    return (quantity, groups) if len(groups) >= 2 else None


def diagnose_by_control(camp: Campaign, groups, **kw) -> Diagnosis:
    """A device driven by a current or a voltage: its parameters depend on the input, so one
    model over all operating points is no diagnosis.  The effect search runs on the operating
    point with the most tests (the middle one of equals); the final model is then fitted at
    every operating point and each parameter against the input
    (:func:`fitting.bycontrol.fit_by_control`: a table, a low-order law and a plot).

    Parameters
    ----------
    camp : Campaign
    groups : (str, list)
        From :func:`control_groups`.
    **kw
        The arguments of :func:`diagnose`.

    Returns
    -------
    Diagnosis
        With ``control`` and ``control_reference`` set.
    """
    from dampfit.fitting.bycontrol import fit_by_control

    quantity, pts = groups
    most = max(len(g) for _, g in pts)
    cands = [(u, g) for u, g in pts if len(g) == most]
    u_ref, ref = cands[len(cands) // 2]
    d = diagnose(Campaign(list(ref)), by_control=False, **kw)
    m = d.final_fit.model
    fixed = {k: v for k, v in (d.final_fit.fixed or {}).items() if k in m.params}
    cf = fit_by_control(camp, model=m, order=min(2, len(pts) - 1), fixed=fixed or None,
                        start=dict(d.final_fit.values))
    # every operating point held out alike: its folds started from its own fit to all cycles
    for g in cf.groups:
        tests = [t for t in camp.tests if t.name in set(g.tests)]
        try:
            g.holdout_nrmse = HoldOut(Campaign(tests), kw.get("folds", FOLDS)).nrmse(
                m, dict(g.result.values), fixed or None)[0]
        except DiagnosisError:
            g.holdout_nrmse = None   # too few cycles to hold any out
    d.control = cf
    d.control_reference = {"input": u_ref, "unit": cf.unit, "quantity": quantity,
                           "tests": len(ref), "operating_points": len(pts)}
    d.warnings.append(Note("diagnosis.control",
                           f"a device with a control input ({quantity}, {len(pts)} operating "
                           f"points): the effects were searched at {u_ref:.4g} {cf.unit} "
                           f"({len(ref)} tests); the final model {m.name} is fitted at every "
                           "operating point (see 'control')"))
    d.warnings.extend(cf.warnings)
    return d


def diagnose(camp: Campaign, base: str = "maxwell", max_effects: int = 3, folds: int = FOLDS,
             accuracy: float = ACCURACY, refit_top: int = 3, progress: bool = True,
             time_budget: float | None = None, by_control: bool = True,
             leak_free: bool = True) -> Diagnosis:
    """Diagnose ``camp`` against the ``base`` model (see the module docstring).

    Parameters
    ----------
    camp : Campaign
        The conditioned campaign.
    base : str
        The base model (default ``maxwell``).
    max_effects : int
        Effects accepted at most.
    folds : int
        Held-out folds.
    accuracy : float
        Force accuracy of the bench (NRMSE, dimensionless): once the held-out NRMSE is below
        it no further effect is added.
    refit_top : int
        Best-scoring effects refitted per step.
    progress : bool
        Report progress on the terminal.
    time_budget : float, optional
        Seconds: stop cleanly once they are spent, saying which candidates were not tried
        (the findings so far stand; the final model is the last accepted one).
    by_control : bool
        A campaign at two or more levels of a control input goes to
        :func:`diagnose_by_control`.
    leak_free : bool
        Every held-out fold fitted from its own training cycles, each model's from its
        parent's fold fit (see :class:`EffectSearch`); False: an extended model's folds
        started from its fit to all cycles, the base measured alike.

    Returns
    -------
    Diagnosis
    """
    if by_control:
        groups = control_groups(camp)
        if groups:
            return diagnose_by_control(camp, groups, base=base, max_effects=max_effects,
                                       folds=folds, accuracy=accuracy, refit_top=refit_top,
                                       progress=progress, time_budget=time_budget,
                                       leak_free=leak_free)
    return EffectSearch(camp, base=base, max_effects=max_effects, folds=folds,
                        accuracy=accuracy, refit_top=refit_top, progress=progress,
                        time_budget=time_budget, leak_free=leak_free).run()
