"""The diagnosis's entry point, :func:`diagnose`: one campaign searched by
:class:`~dampfit.fitting.diagnosis.search.EffectSearch`, or a device with a control input
searched at one operating point and fitted at every one (:func:`diagnose_by_control`).
"""
from __future__ import annotations

from dampfit.bench.campaign import Campaign
from dampfit.common.notes import Note
from dampfit.fitting.diagnosis.family import controlled
from dampfit.fitting.diagnosis.holdout import HoldOut
from dampfit.fitting.diagnosis.options import DiagnoseOptions
from dampfit.fitting.diagnosis.document import Diagnosis, DiagnosisError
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


def diagnose_by_control(camp: Campaign, groups, /, options: DiagnoseOptions | None = None,
                        **overrides) -> Diagnosis:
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
    options : DiagnoseOptions, optional
        As for :func:`diagnose`.
    **overrides
        Fields of :class:`DiagnoseOptions` to change.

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
    opts = DiagnoseOptions.of(options, **overrides)
    d = diagnose(Campaign(list(ref)), opts, by_control=False)
    m = d.final_fit.model
    fixed = {k: v for k, v in (d.final_fit.fixed or {}).items() if k in m.params}
    cf = fit_by_control(camp, model=m, order=min(2, len(pts) - 1), fixed=fixed or None,
                        start=dict(d.final_fit.values))
    # every operating point held out alike: its folds started from its own fit to all cycles
    for g in cf.groups:
        tests = [t for t in camp.tests if t.name in set(g.tests)]
        try:
            g.holdout_nrmse = HoldOut(Campaign(tests), opts.folds).nrmse(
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


def diagnose(camp: Campaign, /, options: DiagnoseOptions | None = None,
             **overrides) -> Diagnosis:
    """Diagnose ``camp`` against the base model (see the module docstring).

    Parameters
    ----------
    camp : Campaign
        The conditioned campaign.
    options : DiagnoseOptions, optional
        How to search (the base model, the effects at most, the folds, the bench's accuracy,
        a time budget...); default :class:`DiagnoseOptions`'s.
    **overrides
        Fields of :class:`DiagnoseOptions` to change (``base="maxwell"``, ``progress=False``).

    Returns
    -------
    Diagnosis

    Examples
    --------
    >>> from dampfit.fitting.diagnosis import DiagnoseOptions
    >>> DiagnoseOptions.of(base="dashpot", time_budget=30.0).max_effects
    3
    """
    opts = DiagnoseOptions.of(options, **overrides)
    if opts.by_control:
        groups = control_groups(camp)
        if groups:
            return diagnose_by_control(camp, groups, opts)
    return EffectSearch(camp, opts).run()
