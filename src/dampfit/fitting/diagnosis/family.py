r"""The device family, chosen before the effects: hydraulic, dry friction or MR.

A family is a base model, not an effect.  The hydraulic family is the diagnosis's base (the
Maxwell family); the MR family's models are Bouc-Wen and Spencer's modified Bouc-Wen
(:mod:`dampfit.models.elements`), each started from the data (a Bingham fit:
:func:`dampfit.fitting.bycontrol.start_values`; Spencer also from a Bouc-Wen fit mapped onto
it, :func:`dampfit.fitting.bycontrol.spencer_from_bouc_wen`); a friction device is what an MR-type model
becomes when its viscous branch carries next to nothing (the Dahl model of dry friction with
pre-sliding is Bouc-Wen with n = 1 and no elastic share).  The friction family's own model,
LuGre friction through a free play (``lugre_play``, and ``lugre_play_asymmetric`` with its
levels per direction; the better held out is the family's), is fitted beside them; for a friction
device the effects are then searched on it as well as on the hydraulic base, and the route
that predicts the held-out cycles better by ``BEAM_GAIN`` is kept
(:meth:`dampfit.fitting.diagnosis.search.EffectSearch.rival_family`).  Every candidate is judged on the
same held-out folds as the effects, each fold's fit started from that fold's own training
cycles (the base's starting values read off the data, the MR models' from the fold's Bingham
fit): nothing of the held-out cycles enters a start.

When the other families are tried: a hydraulic law whose first slope ends in a knee below
``YIELD_KNEE`` (10 mm/s) is a yield, not a valve (named, with its size); a law that the
fit turned into a step; a campaign with a control input.  Otherwise the hydraulic law stands
without trying them, and the reason is said.  Spencer's model (two starts, a Bouc-Wen fit in
every fold, a cost set by the tests' duration: the costly one) is tried for a device with a
control input only.  Another family is chosen when it predicts the held-out cycles at least
``FAMILY_GAIN`` (10 %) better than the hydraulic law.

The **yield force** of a fit (:meth:`dampfit.fitting.result.FitResult.yield_force`) is its
quasi-static force-velocity law's post-yield branch extrapolated to zero velocity:
:math:`F_y = F(v_2) - v_2 (F(v_2) - F(v_1)) / (v_2 - v_1)` at half and all of the top test
speed, averaged over both directions; it is comparable across families.
"""
from __future__ import annotations

from dataclasses import dataclass, field


from dampfit import models
from dampfit.fitting.diagnosis.rules import FAMILY_GAIN, FRICTION_SHARE, YIELD_KNEE, family_chosen
from dampfit.fitting.result import FitResult

# YIELD_KNEE [m/s], FAMILY_GAIN and FRICTION_SHARE: see the table of dampfit.fitting.diagnosis.rules
# what the family is worth without a control input: the loops' shape, not the construction
NO_INPUT_CAVEAT = ("; the tests carry no control input, and in these loops a hydraulic "
                   "damper's seal friction on its compliance looks as an MR device's yield "
                   "does: the family is the loops' shape (a yield and a dashpot), which tests "
                   "at two coil currents, or the device's drawing, would settle")
# the MR family's models, tried in this order
MR_MODELS = ("bouc_wen", "spencer")
# the friction family's own model: LuGre through a free play (tried beside the MR models; for
# a friction device the effects are then searched on it as on the hydraulic base, the better
# held out kept: EffectSearch.rival_family)
FRICTION_MODELS = ("lugre_play", "lugre_play_asymmetric")


def first_knee(fit: FitResult) -> float | None:
    """The smaller knee velocity of a (smooth) bilinear law [m/s], else None.

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    float or None
    """
    ks = [fit.values[k] for k in ("v_knee_rebound", "v_knee_compression") if k in fit.values]
    return min(ks) if ks else None


@dataclass
class FamilyChoice:
    """The family chosen and the candidates measured.

    Attributes
    ----------
    family : str
        ``hydraulic``, ``friction``, ``mr`` (or ``elastic``: not a damper).
    model : str
        The family's base model the effects are searched on.
    families : list of dict
        Every candidate: family, model, holdout_nrmse (dimensionless), nrmse, yield_force_n.
    why : str
        The reason, in words.
    fit : FitResult or None
        The chosen model's fit to all cycles (None: the hydraulic base's, kept by the search).
    holdout : float
        The chosen model's held-out NRMSE.
    rival : tuple or None
        ``(model name, fit, held-out NRMSE)`` of the friction family's own model (LuGre) for a
        friction device on the hydraulic base: the search runs the effects on it too and keeps
        the better (None: no rival).
    folds : dict
        Each candidate's held-out fold fits (FitResult per fold, by model name), from the
        starts it was judged from: a model taken as the base keeps them as its folds' fits
        (the parents of its effects' folds) rather than fitting its folds again.
    """

    family: str
    model: str
    families: list[dict] = field(default_factory=list)
    why: str = ""
    fit: FitResult | None = None
    holdout: float = float("nan")
    rival: tuple | None = None
    folds: dict = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict:
        """``device`` of the diagnosis JSON (without its ``summary``).

        Returns
        -------
        dict
        """
        return {"family": self.family, "model": self.model, "families": self.families,
                "why": self.why}


def _row(family, model, ho, fit, fy=None) -> dict:
    return {"family": family, "model": model, "holdout_nrmse": float(ho),
            "nrmse": float(fit.metrics["nrmse"]), "yield_force_n": fy}


def _rival_words(rival) -> str:
    if rival is None:
        return ""
    return (f"; the effects are searched on the friction family's own model too ({rival[0]}, "
            f"{100 * rival[2]:.2f} % held out on its own), the better kept")


def controlled(camp) -> bool:
    """Whether every test of the campaign carries a control input (an MR or ER device).

    Parameters
    ----------
    camp : Campaign

    Returns
    -------
    bool
    """
    return bool(camp.tests) and all(getattr(t, "control", None) is not None
                                    for t in camp.tests)


def should_try(base_fit: FitResult, camp, law_step: bool) -> str | None:
    """Why the other families are tried on this campaign, or None (the hydraulic law stands).

    Parameters
    ----------
    base_fit : FitResult
        The hydraulic base's fit.
    camp : Campaign
    law_step : bool
        The fit turned the law into a step (a first slope on its bound).
    """
    knee = first_knee(base_fit)
    if knee is not None and knee < YIELD_KNEE:
        fy = base_fit.yield_force()
        return (f"the hydraulic law's first slope ends in a knee at {knee * 1e3:.3g} mm/s: a "
                f"yield of {fy:.4g} N (its post-yield branch at zero speed), not a valve")
    if law_step:
        return "the hydraulic law turned into a step of force: a yield"
    if controlled(camp):
        return "the tests carry a control input (an MR or ER device)"
    return None


def choose_family(search, base_model, base_fit: FitResult, law_step: bool = False
                  ) -> FamilyChoice:
    """The device family of the search's campaign (see the module docstring).

    Parameters
    ----------
    search : EffectSearch
        The search (its prepared tests, held-out folds and the base's held-out NRMSE).
    base_model : DamperModel
        The hydraulic base.
    base_fit : FitResult
        Its fit to all cycles.
    law_step : bool
        The base law is a step.

    Returns
    -------
    FamilyChoice
    """
    from dampfit.fitting.bycontrol import fit_from_data, spencer_from_bouc_wen, start_values
    from dampfit.fitting.identify import SEARCH_FTOL, FitError, identify

    knee = first_knee(base_fit)
    reason = should_try(base_fit, search.camp, law_step)
    # the hydraulic law's yield, when its first slope is one (a low knee, a step)
    hyd_fy = base_fit.yield_force() if (knee is not None and knee < YIELD_KNEE) or law_step \
        else None
    rows = [_row("hydraulic", base_model.name, search.ho_base, base_fit, hyd_fy)]
    if reason is None:
        why = ("hydraulic: " + (f"its law's first knee is at {knee * 1e3:.3g} mm/s, no yield"
                                if knee is not None else "no yield in its law")
               + "; the friction and MR families were not tried")
        return FamilyChoice("hydraulic", base_model.name, rows, why, None, search.ho_base)
    best = None
    bw_fit = None
    lugre = None
    folds: dict = {}
    with_input = controlled(search.camp)
    for name in MR_MODELS + FRICTION_MODELS:
        if name == "spencer" and not with_input:
            # Spencer (the costly one: two starts, a Bouc-Wen fit in each fold, its cost set
            # by the tests' duration) only for a device with a control input
            rows.append({"family": "mr", "model": name, "holdout_nrmse": None, "nrmse": None,
                         "yield_force_n": None,
                         "error": "not tried: the tests carry no control input"})
            continue
        if search.over_budget():
            rows.append({"family": "mr", "model": name, "holdout_nrmse": None, "nrmse": None,
                         "yield_force_n": None, "error": "not tried: the time budget is spent"})
            continue
        m = models.get_model(name)
        try:
            if name == "spencer" and bw_fit is not None:
                # from the Bouc-Wen fit just made, mapped onto Spencer's model
                fit = identify(search.tests, m, progress=False, ftol=SEARCH_FTOL,
                               start=spencer_from_bouc_wen(m, search.camp.tests, bw_fit.values))
            else:
                fit = fit_from_data(search.tests, m, search.camp.tests, progress=False,
                                    ftol=SEARCH_FTOL)
            if name == "bouc_wen":
                bw_fit = fit
            # each fold from its own training cycles (Spencer: from their Bouc-Wen fit)
            make = spencer_from_bouc_wen if name == "spencer" else start_values
            ho, _, folds[name] = search.holdout.fold_fits(
                m, lambda i, train, m=m, make=make: [make(m, train)])
        except (FitError, models.ModelError) as exc:
            rows.append({"family": "mr", "model": name, "holdout_nrmse": None, "nrmse": None,
                         "yield_force_n": None, "error": str(exc)})
            continue
        fam = "friction" if fit.viscous_share() < FRICTION_SHARE else "mr"
        if name in FRICTION_MODELS:
            # a friction device's own model: a rival of the hydraulic base with its effects,
            # never an MR device's base
            rows.append(_row("friction", name, ho, fit, fit.yield_force()))
            if fam == "friction" and ho < search.ho_base and (lugre is None or ho < lugre[2]):
                lugre = (name, fit, ho)
            continue
        rows.append(_row(fam, name, ho, fit, fit.yield_force()))
        if best is None or ho < best[2]:
            best = (fam, name, ho, fit)
    tried = ", ".join(f"{r['model']} {100 * r['holdout_nrmse']:.2f} %" for r in rows[1:]
                      if r.get("holdout_nrmse") is not None
                      and r["model"] not in FRICTION_MODELS)
    if best is not None and family_chosen(best[2], search.ho_base):
        fam, name, ho, fit = best
        fy = fit.yield_force()
        why = (f"{fam}: {reason}; {name} predicts the held-out cycles at {100 * ho:.2f} % "
               f"against the hydraulic law's {100 * search.ho_base:.2f} % (tried: {tried}); "
               f"yield force {fy:.4g} N")
        if fam == "friction":
            why += ("; its viscous branch carries under a tenth of it: a friction device, whose "
                    "dry friction and free play the effects then take on the hydraulic base"
                    + _rival_words(lugre))
            return FamilyChoice("friction", base_model.name, rows, why, None, search.ho_base,
                                rival=lugre, folds=folds)
        if not with_input:
            why += NO_INPUT_CAVEAT
        return FamilyChoice("mr", name, rows, why, fit, ho, folds=folds)
    said = (f"no MR model predicts the held-out cycles {100 * FAMILY_GAIN:.0f} % "
            f"better than the hydraulic law's {100 * search.ho_base:.2f} % "
            f"(tried: {tried or 'none could be fitted'})")
    if hyd_fy is not None and hyd_fy > 0:
        # the law predicts best, but its first slope is a yield: the device is one that yields
        # (whatever family fitted it), and the law describes it (a yield with the series
        # compliance as its pre-yield branch)
        fam = "friction" if base_fit.viscous_share() < FRICTION_SHARE else "mr"
        what = ("a friction device" if fam == "friction" else
                "an MR (viscoplastic) device: a yield and a post-yield dashpot")
        why = (f"{fam}: {reason}; {said}: {what}, described by the hydraulic law "
               f"{base_model.name} (its series compliance the pre-yield branch)")
        if fam == "mr" and not with_input:
            why += NO_INPUT_CAVEAT
        rival = lugre if fam == "friction" else None
        why += _rival_words(rival)
        return FamilyChoice(fam, base_model.name, rows, why, None, search.ho_base, rival=rival,
                            folds=folds)
    why = f"hydraulic: {reason}, but {said}"
    return FamilyChoice("hydraulic", base_model.name, rows, why, None, search.ho_base)
