"""The search for the effects the base model lacks (:class:`EffectSearch`) and the public
:func:`diagnose`.

1. **Base fit** of the base model (default ``maxwell``) over the campaign.
2. **What is wrong**: the residual described in engineering terms (``residual``).
3. **Why**: every catalogue effect is scored by a score test (``scoring``); the best-scoring
   effects (the leader alone when it scores ``LEADER_RATIO`` times the runner-up), and every
   cause the residual description names, are refitted for real; the cause is chosen by the
   gain on held-out tests (``holdout``), not by the in-sample fit.  Effects whose held-out
   gain is within 20 % of the best are reported as alternatives.  The loop repeats while an
   effect improves the held-out NRMSE by more than ``MIN_HOLDOUT_GAIN``; a step whose leaders
   fail refits every remaining effect while the residual is structured (``STRUCTURED_RHO``);
   on request a second partial model is carried from the first step whose runner-up also
   passes (the beam, ``BEAM_GAIN``).  Every held-out fold is fitted from its own training cycles, each
   model's from its parent's fit in that fold plus the effect's own starts (the leak-free
   judge).
4. **Extend and measure**: the final model is refitted; NRMSE before and after, in-sample and
   held-out, per test and overall.

The campaign is prepared once (:func:`dampfit.fitting.prepare.prepare`); every refit of the
search, and every held-out fold, reuses the prepared tests.
"""
from __future__ import annotations

from dataclasses import replace

import copy
import math
import time

from dampfit import models
from dampfit.common.notes import Note
from dampfit.bench.campaign import Campaign
from dampfit.common.progress import Progress
from dampfit.fitting.blas import on_one_blas_thread
from dampfit.fitting.diagnosis.family import FamilyChoice, choose_family, controlled
from dampfit.fitting.diagnosis.device import (ELASTIC_MODEL, LAW_SCALING, device_summary,
                                              elastic_summary, friction_device)
from dampfit.fitting.diagnosis.holdout import FOLDS, HoldOut, rank_starts
from dampfit.fitting.diagnosis.laws import law_degeneracy
from dampfit.fitting.diagnosis.residual import describe_residual, named_effects, where_unexplained
from dampfit.fitting.diagnosis.result import Diagnosis, DiagnosisError, Finding
from dampfit.fitting.diagnosis.scoring import MIN_SCORE, delay_guesses, score_effects
from dampfit.fitting.effects import EFFECTS, Effect, candidates
from dampfit.fitting.identify import SEARCH_FTOL, identify
from dampfit.fitting.prepare import Prepared, prepare
from dampfit.fitting.result import FitResult
from dampfit.fitting.sanity import implausible

# ---------------------------------------------------------------------------------------------
# thresholds of the search (gains are relative changes of an NRMSE: 1 - after / before)
# ---------------------------------------------------------------------------------------------
MIN_HOLDOUT_GAIN = 0.10   # relative held-out NRMSE improvement to accept an effect
ACCURACY = 0.005          # force accuracy of the bench (NRMSE): no effect is added below it
CONFOUND_RHO = 0.9        # |correlation| of two parameters that the tests hardly separate
UNEXPLAINED_MARGIN = 0.05  # final held-out NRMSE above this: say where the structure is
# ... or an in-sample NRMSE above UNEXPLAINED_MARGIN with a residual this autocorrelated
UNEXPLAINED_RHO = 0.9
# ... and a held-out NRMSE above this many times the in-sample one (every test met, the
# unseen ones missed) is the test programme's, not a missing effect's
PROGRAMME_RATIO = 3.0
# a physical element in place of an unphysical law shape (friction for a step at v = 0) is
# accepted while it predicts within this of the shape: the held-out comparison resolves what
# an effect must gain (MIN_HOLDOUT_GAIN), and a replacement adds no freedom, it removes some
# (the step's knee and slopes); a knee that fits a rig's ringing a little better is no
# evidence of a valve
REPLACE_TOLERANCE = MIN_HOLDOUT_GAIN
# ... and it must gain: a replacement, as every finding, is accepted only with a measured
# held-out gain (REPLACE_GAIN), measured against the model with the step held out of the law
# (a friction of 14.6 kN that left the held-out error where it was - 43.2 -> 43.3 % - was once
# accepted as a 'replacement' of a law the base fit had bent into a step around a channel
# delay)
REPLACE_GAIN = MIN_HOLDOUT_GAIN
# an accepted effect whose removal, once a later effect is in, costs the held-out NRMSE less
# than this share stood in for the later one and is dropped
DROP_GAIN = 0.5 * MIN_HOLDOUT_GAIN
# ... and one whose removal raises the in-sample NRMSE by more than this share is clearly
# needed: no held-out fits are spent on checking it
DROP_IN_SAMPLE = 2.0 * DROP_GAIN
# the free play tried beside a friction that replaced the law's step is one hypothesis named
# in advance (a friction device's linkage), not the best of a search over the catalogue: it
# must gain half what a searched effect must
COMPANION_GAIN = 0.5 * MIN_HOLDOUT_GAIN
# an effect cannot gain on held-out tests what it does not gain on the fitted ones: the
# in-sample gain it needs before its held-out fits are run
IN_SAMPLE_GAIN = 0.5 * MIN_HOLDOUT_GAIN
# a screened effect (Effect.screen: its own parameters fitted, the model held) passes on to a
# full refit with this in-sample gain
SCREEN_GAIN = 0.5 * MIN_HOLDOUT_GAIN
# an accepted effect must also bring the in-sample NRMSE to at most this share of before
IN_SAMPLE_KEEP = 0.98
# a clear leader (this many times the runner-up's score) is refitted alone
LEADER_RATIO = 3.0
# held-out fits for this many of the best in-sample candidates (and every named cause)
JUDGED = 2
# starts of a full refit (the best of an effect's starts, ranked by their first cost)
REFIT_STARTS = 3
# effects within this share of the winner's held-out gain are named as its alternatives
ALTERNATIVE_SHARE = 0.8
# ... and those not judged held-out whose in-sample NRMSE is within this factor of its
ALTERNATIVE_IN_SAMPLE = 1.05
# an effect corroborated by an independent channel is accepted with a held-out gain of at
# least CORROBORATE_GAIN when its parameter lies within a factor CORROBORATE_FACTOR of the
# channel's own estimate
CORROBORATE_GAIN = 0.01
CORROBORATE_FACTOR = 2.0
# the residual is still structured above this lag-1 autocorrelation (white noise gives about
# 0; the independent bench's noise and quantisation -0.5 to -0.2 once every hidden effect is in
# the model; a missing friction, gas spring or inertia 0.3 to 0.94): the search then refits
# every catalogue effect not yet in the model before it stops
STRUCTURED_RHO = 0.2
# an exhaustive step leaves these out unless the residual description names them: a law of
# another form replaces the law (it is the residual's shape that asks for it) and costs ten
# refits' time
EXHAUSTIVE_SKIP = ("law_shape",)
# ... and refits these in full without a screen: the law, held, imitates a friction's step
EXHAUSTIVE_FULL = ("friction",)
# the beam's second partial model is kept when its final held-out NRMSE is lower by this share
BEAM_GAIN = 0.5 * MIN_HOLDOUT_GAIN
# a fit replaces the best so far only when cheaper by more than this share (ties keep it)
COST_TIE = 1e-9
# the effect a parameter belongs to (for alternatives named by a correlation)
PARAM_EFFECT = {"k_s": "series_stiffness", "k_t": "stiffness_asymmetry",
                "k_c": "stiffness_asymmetry", "mass": "inertia", "delay": "channel_delay",
                "f_c": "friction", "k_gas": "gas_spring", "play": "backlash",
                "kappa": "thermal_fade", "t_open": "fsd_bypass", "x_h": "position_bypass",
                "tau_lag": "valve_lag"}


# ---------------------------------------------------------------------------------------------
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
        if best is None or r.metrics["cost"] < best.metrics["cost"] * (1.0 - COST_TIE):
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


def second_branch_wins(ho_first: float, ho_second: float, found: bool,
                       accuracy: float = ACCURACY) -> bool:
    """The beam's rule: the second partial model replaces the first only when it found
    something, its final held-out NRMSE is lower by :data:`BEAM_GAIN` (a tie keeps the
    greedy search's model), and the first is not already within the bench's force accuracy
    (below it a gain is the load cell's noise: a gas stiffness and a delay that cancel at one
    frequency won 14 % of a 0.46 % error).

    Parameters
    ----------
    ho_first, ho_second : float
        The two branches' final held-out NRMSE (dimensionless).
    found : bool
        Whether the second branch accepted any effect.
    accuracy : float
        The bench's force accuracy (NRMSE).
    """
    return (found and math.isfinite(ho_second) and ho_first >= accuracy
            and ho_second < (1.0 - BEAM_GAIN) * ho_first)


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


# ---------------------------------------------------------------------------------------------
class EffectSearch:
    """The search for the effects ``base`` lacks on one campaign (see the module docstring).

    Parameters
    ----------
    camp : Campaign
        The conditioned campaign.
    base : str
        The base model.
    max_effects : int
        Effects accepted at most.
    folds : int
        Held-out folds (see :class:`~dampfit.fitting.diagnosis.holdout.HoldOutSplitter`).
    accuracy : float
        Force accuracy of the bench (NRMSE, dimensionless): no effect is added below it.
    refit_top : int
        Best-scoring effects refitted per step.
    progress : bool
        Report progress on the terminal.
    time_budget : float, optional
        Seconds after which the search stops cleanly, saying what it did not try.
    beam : bool
        Carry a second partial model from the first step whose runner-up also passes, and
        keep the better of the two held out.  Off by default: in every case measured both
        branches ended in the same model, and the second doubled the search's time (the
        ``law_shape`` case 23 -> 70 s, a triple 10 -> 17 s).
    leak_free : bool
        Start every held-out fold's fit from that fold's fit of the parent model plus the
        effect's own starts (nothing from the held-out cycles); False: from the candidate's
        fit to all cycles (the judge before issue 37, point 5).

    Notes
    -----
    :meth:`run` does the search; its state (the current fit and held-out NRMSE, the
    findings, what is held, the history) lives on the instance, one method per part of a
    step.
    """

    def __init__(self, camp: Campaign, base: str = "maxwell", max_effects: int = 3,
                 folds: int = FOLDS, accuracy: float = ACCURACY, refit_top: int = 3,
                 progress: bool = True, time_budget: float | None = None, beam: bool = False,
                 leak_free: bool = True):
        self.camp = camp
        self.base = base
        self.max_effects = max_effects
        self.folds = folds
        self.accuracy = accuracy
        self.refit_top = refit_top
        self.progress = progress
        self.time_budget = time_budget
        self.t0 = time.perf_counter()
        self.prog = None
        self.tests: Prepared | None = None
        self.holdout: HoldOut | None = None
        self.base_fit: FitResult | None = None  # the base model's fit, its held-out NRMSE
        self.ho_base = float("nan")
        self.ho_base_alike: float | None = None  # ... with its folds started as the others'
        self.wrong: list[dict] = []             # the base fit's residual described
        # the state of the search
        self.fit: FitResult | None = None      # the current model's fit
        self.current_ho = float("nan")          # ... and its held-out NRMSE
        self.findings: list[Finding] = []
        self.rejected: list[dict] = []          # named causes tried and not accepted
        self.all_scores: list[dict] = []
        self.history: list[dict] = []
        self.warnings: list[str] = []
        self.step = 0
        self.held: dict = {}  # parameters the accepted effects hold fixed (gas preload...)
        self.accepted: list[dict] = []  # accepted effects in order: effect, what it holds, fit
        self.tried_named: set[str] = set()
        self.screened_out: dict[str, tuple] = {}  # name -> (screen fit, note, gain, step)
        self.not_tried: list[str] = []
        self.exhaustive = False  # this step refits every remaining effect (see search_step)
        self.refitted: set[str] = set()  # the effects this step refitted
        # the beam: a second partial model, started at the first step whose runner-up also
        # passes (the state before that step, the runner-up's name, its held-out NRMSE)
        self.beam = beam
        self.branch: tuple | None = None
        self.snap: EffectSearch | None = None
        self.force: str | None = None  # the effect put first at the next step (a branch)
        # the leak-free judge: the current model's fit in each held-out fold, and the folds'
        # fits of every model judged (by id of its fit to all cycles)
        self.leak_free = leak_free
        self.fold_fits: list | None = None
        self.base_fold_fits: list | None = None
        self.folds_of: dict[int, tuple] = {}
        self.family: FamilyChoice | None = None  # the device family chosen first
        # the state of one step
        self.named: dict = {}
        self.screened: dict[str, FitResult] = {}

    # -- helpers ------------------------------------------------------------------------------
    def over_budget(self) -> bool:
        """Whether the time budget is spent."""
        return self.time_budget is not None and time.perf_counter() - self.t0 > self.time_budget

    def fit_model(self, model, start=None, fixed=None) -> FitResult:
        """``model`` fitted to the prepared campaign (see :func:`identify`).

        Parameters
        ----------
        model : DamperModel
            The model to fit.
        start : dict, optional
            Starting values (SI).
        fixed : dict, optional
            Parameters held (SI).
        """
        return identify(self.tests, model, start=start, fixed=fixed, progress=False,
                        ftol=SEARCH_FTOL, knee_restart=True)

    def holdout_nrmse(self, model, start, fixed=None, eff: Effect | None = None,
                      parent: list | None = None, extra=None, key=None) -> float:
        """The held-out NRMSE of ``model`` (the folds prepared once).

        With the leak-free judge each fold's fit starts from that fold's fit of the parent
        model (``parent``, by default the current model's) with ``eff``'s own starts on top
        (:meth:`fold_starts`), so nothing of the held-out cycles enters it; otherwise from
        ``start`` (the model's fit to all cycles).

        Parameters
        ----------
        model : DamperModel
            The model to judge.
        start : dict or None
            Its fit to all cycles (SI); None: every fold read off its own training cycles.
        fixed : dict, optional
            Parameters held (SI).
        eff : Effect, optional
            The effect ``model`` adds to the parent (None: the parent's own parameters).
        parent : list, optional
            Per fold, the parent's fit (FitResult) or values (dict).
        extra : callable, optional
            ``extra(i)``: further starts for fold i (dicts of SI values).
        key : FitResult, optional
            The fit whose folds these are (a child model's folds start from them).
        """
        if start is None:
            ho, _, fits = self.holdout.fold_fits(model, lambda i, train: [None], fixed)
        elif not self.leak_free or (parent is None and self.fold_fits is None):
            return self.holdout.nrmse(model, start, fixed)[0]
        else:
            parents = parent if parent is not None else self.fold_fits

            def starts_of(i, train):
                pf = parents[i]
                pv = pf if isinstance(pf, dict) else pf.values
                base = {k: v for k, v in pv.items() if k in model.params}
                out = []
                for x in self.fold_starts(eff, pf, train) + list(extra(i) if extra else []):
                    out.append(None if x is None else
                               {**base, **{k: v for k, v in x.items() if k in model.params}})
                return out
            # a valve no training test of a fold sees is held where the fit to all cycles put
            # it: nothing in the fold measures it (the one value from beyond its cycles)
            ho, _, fits = self.holdout.fold_fits(model, starts_of, fixed, unseen=start)
        if key is not None:
            self.folds_of[id(key)] = (key, fits)  # the fit kept: its id is not reused
        return ho

    def folds_for(self, fit: FitResult | None) -> list | None:
        """The held-out folds' fits of the model ``fit`` is the fit to all cycles of (None
        when it was not judged).

        Parameters
        ----------
        fit : FitResult or None
        """
        entry = self.folds_of.get(id(fit))
        return entry[1] if entry is not None and entry[0] is fit else None

    def fold_starts(self, eff: Effect | None, parent, train) -> list:
        """An effect's starts in one held-out fold, from that fold's parent fit and training
        tests only: its named starts, its own start values (of the parent's fold values), the
        delays the parent fold's residual suggests, a free play from the smallest training
        stroke; a valve's threshold read off the training cycles (None).

        Parameters
        ----------
        eff : Effect or None
            The effect added (None: the parent's own parameters, one start).
        parent : FitResult or dict
            The parent model's fit in this fold (or its values).
        train : list of Test
            The fold's training tests.
        """
        if eff is None:
            return [{}]
        pv = parent if isinstance(parent, dict) else parent.values
        if {"t_open", "x_h"} & set(eff.params):
            return [None, {}]   # identify() stages the valve over its threshold grid
        out = [dict(x) for x in self.nm(eff).get("starts", [])]
        out += [dict(x) for x in eff.start(pv)]
        if eff.name == "channel_delay" and not isinstance(parent, dict):
            out += [{"delay": d} for d in delay_guesses(parent)]
        if eff.name == "backlash":
            amps = [t.nominal.amplitude for t in train if t.nominal is not None]
            if amps:
                out.append({"play": 0.1 * min(amps)})
        return out or [{}]

    def set_current(self, fit: FitResult, ho: float) -> None:
        """The current model: its fit, held-out NRMSE and (leak-free judge) its folds' fits.

        Parameters
        ----------
        fit : FitResult
        ho : float
        """
        self.fit, self.current_ho = fit, ho
        folds = self.folds_for(fit)
        if folds is not None:
            self.fold_fits = folds

    def merged_folds(self, winner: FitResult, other: FitResult) -> list | None:
        """Per fold, the values of ``other``'s fold fit with ``winner``'s on top (the folds of
        two models judged this step, for the model that has both); None when either is
        missing.

        Parameters
        ----------
        winner, other : FitResult
            Two fits judged this step.
        """
        a, b = self.folds_for(winner), self.folds_for(other)
        if a is None or b is None:
            return None
        return [{**fb.values, **fa.values} for fa, fb in zip(a, b)]

    def nm(self, eff: Effect) -> dict:
        """The residual description's entry for ``eff`` this step ({} when it names none): a
        cause named in a tailored form (a friction in place of the law's step) is that form
        only; the catalogue's plain effect of the same name, tried beside it, is not named.

        Parameters
        ----------
        eff : Effect
            A candidate effect.
        """
        entry = self.named.get(eff.name)
        if entry is None or (entry.get("effect") is not None and entry["effect"] is not eff):
            return {}
        return entry

    # -- the search ---------------------------------------------------------------------------
    @on_one_blas_thread
    def run(self) -> Diagnosis:
        """Diagnose the campaign.

        Returns
        -------
        Diagnosis
        """
        self.t0 = time.perf_counter()
        self.prog = Progress("diagnosing") if self.progress else None
        model = models.get_model(self.base)
        self.tests = prepare(self.camp)
        fit = self.fit_model(model)
        self.base_fit = fit
        self.holdout = HoldOut(self.camp, self.folds, prepared=self.tests)
        self.ho_base = self.holdout_nrmse(model, None, key=fit)
        self.base_fold_fits = self.fold_fits = self.folds_for(fit)
        elastic = elastic_summary(self.camp)
        if elastic is not None:
            return self.elastic(elastic)
        # the device family first, on the same held-out judge; the effects then on top of it
        self.family = choose_family(self, model, fit, law_step=bool(law_degeneracy(fit)))
        if self.family.fit is not None:
            model, fit = models.get_model(self.family.model), self.family.fit
            self.base, self.base_fit, self.ho_base = self.family.model, fit, self.family.holdout
            if self.leak_free:
                # the family's folds again, each from its own training cycles as it was judged
                from dampfit.fitting.control import start_values
                _, _, folds = self.holdout.fold_fits(
                    model, lambda i, train: [start_values(model, train)])
                self.folds_of[id(fit)] = (fit, folds)
                self.base_fold_fits = self.fold_fits = folds
        self.wrong = describe_residual(fit)
        # every candidate's folds start from its fit to all cycles: the base is judged alike
        self.set_current(fit, self.base_holdout_alike())
        self.warnings = list(fit.warnings)
        self.extend()
        if self.branch is not None and not self.over_budget():
            self.second_branch()
        if self.not_tried:
            self.history.append({"step": self.step, "stopped": (
                f"time budget of {self.time_budget:g} s spent after "
                f"{time.perf_counter() - self.t0:.0f} s: not tried: {', '.join(self.not_tried)}")})
        if self.prog:
            self.prog.done()
        return self.result()

    def extend(self) -> None:
        """Accept effects step by step while one passes, then refit them jointly."""
        while len(self.findings) < self.max_effects:
            if not self.search_step():
                break
        if not self.findings:
            self.current_ho = self.ho_base
        if len(self.accepted) >= 2 and not self.over_budget():
            self.joint_refit()

    def snapshot(self) -> EffectSearch:
        """A copy of the search's state that a branch can go on from (the campaign, its
        preparation and the held-out folds shared; what a step changes copied)."""
        s = copy.copy(self)
        s.findings = copy.deepcopy(self.findings)
        for k in ("rejected", "all_scores", "history", "warnings", "accepted", "not_tried"):
            setattr(s, k, list(getattr(self, k)))
        for k in ("held", "screened_out", "named", "screened"):
            setattr(s, k, dict(getattr(self, k)))
        s.tried_named, s.refitted = set(self.tried_named), set(self.refitted)
        s.prog, s.snap = None, None
        return s

    def second_branch(self) -> None:
        """The beam's second partial model: the search again from the step where a
        runner-up also passed, that runner-up accepted there, then extended greedily; its
        final model is kept when it predicts the held-out tests better by
        :data:`BEAM_GAIN`.  Both branches are said in the history."""
        snap, name, ho_first = self.branch
        at = snap.step + 1
        other = snap
        other.branch, other.force, other.beam = ("taken",), name, False
        other.extend()
        rows = [{"first": b.findings[0].effect if b.findings else None,
                 "findings": [f.effect for f in b.findings],
                 "holdout_nrmse": b.current_ho} for b in (self, other)]
        kept = 1 if second_branch_wins(self.current_ho, other.current_ho,
                                       bool(other.findings), self.accuracy) else 0
        entry = {"beam": rows, "kept": kept, "why": (
            f"two partial models carried from step {at} (its winner, and "
            f"{name} that passed too at {100 * ho_first:.2f} % held out): "
            + "; ".join(f"{' + '.join(r['findings']) or 'nothing'} "
                        f"{100 * r['holdout_nrmse']:.2f} %" for r in rows)
            + ("; the second predicts better and is kept" if kept else
               "; the first is kept (the second does not predict better by "
               f"{100 * BEAM_GAIN:.0f} %, or the first is within the force accuracy "
               f"{100 * self.accuracy:.2f} %)"))}
        if kept:
            t0, prog = self.t0, self.prog
            self.__dict__.update(other.__dict__)
            self.t0, self.prog = t0, prog
        self.history.append(entry)

    def elastic(self, elastic: str) -> Diagnosis:
        """Nothing dissipates: a damper model can only lock its dashpot, and friction or a
        steep law would "explain" the lock.  No damper effect is looked for; the final model
        is what the device is, a spring (with the damping it does not show at its floor).

        Parameters
        ----------
        elastic : str
            The sentence saying why the device is elastic (nothing dissipates).
        """
        spring = models.get_model(ELASTIC_MODEL)
        sfit = self.fit_model(spring)
        ho_s = self.holdout_nrmse(spring, None)
        if self.prog:
            self.prog.done()
        d = Diagnosis(base_model=self.base, base_fit=self.base_fit, base_holdout=self.ho_base,
                      wrong=[], findings=[], final_fit=sfit, final_holdout=ho_s, scores=[],
                      unexplained=None, warnings=list(sfit.warnings),
                      elapsed_s=time.perf_counter() - self.t0,
                      history=[{"step": 0, "stopped": f"an elastic element: no damper effect "
                                                      f"is diagnosed; fitted as {ELASTIC_MODEL}"}],
                      holdout_scheme=self.holdout.scheme)
        d.device = elastic + (f"; as a spring: k = {sfit.values['k_gas'] / 1e6:.4g} MN/m, "
                              f"c = {sfit.values['c']:.3g} N s/m, NRMSE "
                              f"{100 * sfit.metrics['nrmse']:.2f} %")
        d.family = FamilyChoice("elastic", ELASTIC_MODEL, [
            {"family": "hydraulic", "model": self.base, "holdout_nrmse": self.ho_base,
             "nrmse": self.base_fit.metrics["nrmse"], "yield_force_n": None},
            {"family": "elastic", "model": ELASTIC_MODEL, "holdout_nrmse": ho_s,
             "nrmse": sfit.metrics["nrmse"], "yield_force_n": None}],
            "elastic: nothing dissipates (" + elastic.split("; ")[0].split(": ", 1)[-1] + ")")
        return d

    def search_step(self) -> bool:
        """One step of the search: score, refit, judge on held-out data, accept the best.
        False when the search stops."""
        fit = self.fit
        if self.current_ho < self.accuracy:
            # within the bench's force accuracy: a further effect would fit the load cell
            self.history.append({"step": self.step + 1, "stopped": (
                f"held-out NRMSE {100 * self.current_ho:.2f} % is below the stated force "
                f"accuracy {100 * self.accuracy:.2f} %")})
            return False
        self.snap = self.snapshot() if self.beam and self.branch is None else None
        self.step += 1
        self.refitted = set()
        cands = self.candidates()
        cand_names = {e.name for e in cands}
        scores = score_effects(self.tests, fit, cands, self.held,
                               extra_probes={"channel_delay": [{"delay": d}
                                                               for d in delay_guesses(fit)]})
        self.all_scores.append({"step": self.step, "scores": scores})
        self.name_causes(cand_names)
        top = self.top_effects(scores)
        if self.prog:
            self.prog.update(self.step, None)
        accepted = self.try_top(top, cand_names)
        if not accepted and not self.exhaustive and self.structured(scores):
            # the residual still has structure and the step's leaders did not take it: every
            # effect not yet in the model is refitted on it, whatever its score
            self.exhaustive = True
            self.screened_out = {}  # screens of earlier models are re-run on this one
            self.history.append({"step": self.step, "exhaustive": (
                f"the residual's lag-1 autocorrelation is "
                f"{self.fit.metrics['residual_lag1_autocorrelation']:.2f} (structured above "
                f"{STRUCTURED_RHO:g}): every remaining effect refitted")})
            try:
                top = self.top_effects(scores)
                accepted = self.try_top(top, cand_names)
            finally:
                self.exhaustive = False
        return accepted and not self.not_tried

    def structured(self, scores: list[dict]) -> bool:
        """Whether the current residual is structured (lag-1 autocorrelation above
        :data:`STRUCTURED_RHO`) with an effect left that could take it, and time left.

        Parameters
        ----------
        scores : list of dict
            This step's scores (one per remaining candidate).
        """
        rho = self.fit.metrics.get("residual_lag1_autocorrelation", 0.0)
        return bool(scores) and rho > STRUCTURED_RHO and not self.over_budget() and \
            self.current_ho >= self.accuracy

    def try_top(self, top: list[dict], cand_names: set[str]) -> bool:
        """Refit, judge and choose among ``top``; whether an effect was accepted.

        Parameters
        ----------
        top : list of dict
            The scores of the effects to refit.
        cand_names : set of str
            The names of this step's candidates.
        """
        if self.exhaustive:  # what the step's leaders already were is not refitted again
            top = [s for s in top if s["effect"] not in self.refitted]
        if not top:
            return False
        self.refitted |= {s["effect"] for s in top}
        trials = self.trials(top)
        if not trials:
            return False
        trials.sort(key=lambda z: z[1].metrics["nrmse"])
        judged = self.judge(trials)
        # a replacement (friction for a law step) is tried again while the law stays a step:
        # another effect (free play) may be what it needed
        self.tried_named |= {k for k in self.named if not self.named[k].get("replaces")}
        if not judged:
            return False
        return self.choose(judged, trials, cand_names)

    def candidates(self) -> list[Effect]:
        """The catalogue's candidates for the current model (those an earlier step screened
        out left out; for a friction device, the effects that scale the law)."""
        cands = candidates(self.fit.model)
        if friction_device(self.fit):
            # the dashpot law carries next to nothing: effects that act by scaling it (valves,
            # oil temperature) could only re-inflate it; not this device's physics
            gone = [e.name for e in cands if e.name in LAW_SCALING]
            cands = [e for e in cands if e.name not in LAW_SCALING]
            if gone:
                self.history.append({"step": self.step + 1, "not_candidates": gone, "why": (
                    "a friction device: the dashpot law carries under 10 % of the friction, "
                    "and these effects act by scaling it")})
        return [e for e in cands if e.name not in self.screened_out]

    def name_causes(self, cand_names: set[str]) -> None:
        """The causes the residual description names this step (refitted whatever their
        score); a named cause an earlier step screened out is rejected with that
        measurement.

        Parameters
        ----------
        cand_names : set of str
            The names of this step's candidate effects; the named causes are added to it.
        """
        raw_named = named_effects(self.fit, describe_residual(self.fit) if self.step > 1
                                  else self.wrong)
        self.named = {k: v for k, v in raw_named.items()
                      if k in cand_names and k not in self.tried_named}
        for k, v in raw_named.items():
            if k in self.screened_out and k not in {r["effect"] for r in self.rejected}:
                scr, note, gain, at = self.screened_out[k]
                self.rejected.append(rejection(EFFECTS[k], v["reason"], self.step, scr,
                                               self.current_ho, None,
                                               f"screened at step {at}: {note}",
                                               in_sample_gain=gain))
        self.screened = {}

    def screen(self, m2, eff: Effect, starts: list[dict], fixed: dict) -> FitResult | None:
        """The effect's own parameters fitted with everything else held at the current fit's
        values (a one- or two-parameter fit: a fraction of a full refit's cost).

        Parameters
        ----------
        m2 : DamperModel
            The current model extended by the effect.
        eff : Effect
            The effect screened.
        starts : list of dict
            Starting values of its parameters (SI).
        fixed : dict
            Parameters held besides the current model's (SI).
        """
        hold = {**{k: v for k, v in self.fit.values.items()
                   if k in m2.params and k not in eff.params}, **fixed}
        return best_fit(self.tests, m2, starts, hold)

    def passes(self, name: str) -> bool:
        """A screened effect (see Effect.screen) passes when its own parameters, the model
        held, gain SCREEN_GAIN in-sample; otherwise said and dropped.  In an exhaustive step
        every effect is screened so, but a valve (its threshold identify() stages over its own
        grid) and a friction (the law's first slope, held, already imitates its step: on the
        FSAE heat-gun record it screened at 0 % and gains 15 % held out refitted in full) are
        refitted in full.

        Parameters
        ----------
        name : str
            The effect's name.
        """
        eff = EFFECTS[name]
        if not eff.screen and not (self.exhaustive and name not in EXHAUSTIVE_FULL
                                   and not {"t_open", "x_h"} & set(eff.params)):
            return True
        fit = self.fit
        m2 = eff.extend(fit.model)
        fx = fixed_for(m2, self.held, eff.fixed)
        st = [{k: v for k, v in {**fit.values, **x}.items() if k in m2.params}
              for x in eff.start(fit.values)]
        scr = self.screen(m2, eff, st[:1], fx)
        gain = 0.0 if scr is None else 1.0 - scr.metrics["nrmse"] / fit.metrics["nrmse"]
        if gain >= SCREEN_GAIN:
            self.screened[name] = scr
            return True
        note = (f"{name} alone (the model held) moves the in-sample NRMSE by "
                f"{100 * gain:+.1f} %, under half the {100 * MIN_HOLDOUT_GAIN:.0f} % an "
                "effect must gain: not refitted in full")
        self.history.append({"step": self.step, "screened_out": name, "why": note})
        self.screened_out[name] = (scr, note, gain, self.step)  # not screened again later
        if name in self.named:
            self.rejected.append(rejection(eff, self.named[name]["reason"], self.step, scr,
                                           self.current_ho, None, note, in_sample_gain=gain))
        return False

    def top_effects(self, scores: list[dict]) -> list[dict]:
        """The effects refitted this step: the best-scoring ones that pass their screen (a
        clear leader alone), and every named cause.

        Parameters
        ----------
        scores : list of dict
            The score test's result per candidate effect (``effect``, ``score``), best first.
        """
        top = []
        for s in scores:
            if not self.exhaustive and (s["score"] < MIN_SCORE or len(top) >= self.refit_top):
                break
            if self.exhaustive and s["effect"] in EXHAUSTIVE_SKIP and s["effect"] not in self.named:
                continue
            if self.passes(s["effect"]):
                top.append(s)
        if not self.exhaustive and len(top) > 1 and top[0]["score"] > LEADER_RATIO * top[1]["score"]:
            top = top[:1]
        score_of = {s["effect"]: s for s in scores}
        for k in list(self.named):
            if k not in {s["effect"] for s in top} and k not in self.screened_out and \
                    self.passes(k):
                top.append(score_of.get(k, {"effect": k, "score": 0.0, "probe": None}))
        return top

    def starts_for(self, eff: Effect, m2) -> list:
        """The starts of an effect's refit: its own, those the description named, the delays
        the data suggest, a free play from the smallest stroke.

        Parameters
        ----------
        eff : Effect
            The effect refitted.
        m2 : DamperModel
            The current model extended by it.
        """
        fit = self.fit
        if {"t_open", "x_h"} & set(eff.params):
            return [None]  # identify() stages valve fits over its own threshold grid
        extra = self.nm(eff).get("starts", [])
        if eff.name == "channel_delay":
            # a delay of any length the data show: from the cross-correlation of the
            # measured force with the model's (per test and joint)
            extra = extra + [{"delay": d} for d in delay_guesses(fit)]
        if eff.name == "backlash":
            # free play of any size: from the smallest stroke too (a linkage's play
            # is millimetres, a joint's a tenth of one)
            a_min = min(ft.amplitude for ft in self.tests)
            extra = [*extra, {"play": 0.1 * a_min}]
        return [{k: v for k, v in {**fit.values, **st}.items() if k in m2.params}
                for st in extra + eff.start(fit.values)]

    def trials(self, top: list[dict]) -> list[tuple]:
        """Every effect of ``top`` refitted in full: (effect, fit, score); a size the tests
        rule out is refused and said.

        Parameters
        ----------
        top : list of dict
            The scores of the effects to refit (see :meth:`top_effects`).
        """
        trials = []
        for i, s in enumerate(top):
            if self.over_budget():
                self.not_tried += [z["effect"] for z in top[i:]]
                break
            named = self.named.get(s["effect"], {})
            forms = [named.get("effect") or EFFECTS[s["effect"]]]
            if named.get("replaces") and s["effect"] in EFFECTS:
                # a named replacement (a friction for the law's step) is also tried as the
                # catalogue's effect added to the law as it stands: a small friction beside a
                # free play, whose step the law also imitates, is no replacement of it
                forms.append(EFFECTS[s["effect"]])
            for eff in forms:
                trial = self.trial(eff, s)
                if trial is not None:
                    trials.append(trial)
        return trials

    def trial(self, eff: Effect, s: dict) -> tuple | None:
        """One effect refitted in full: (effect, fit, score), or None when every start was
        refused or the size is one the tests rule out (refused and said).

        Parameters
        ----------
        eff : Effect
            The effect (in its named form, or the catalogue's).
        s : dict
            Its score (``effect``, ``score``, ``probe``).
        """
        fit = self.fit
        m2 = eff.extend(fit.model)
        starts = self.starts_for(eff, m2)
        fx = fixed_for(m2, self.held, eff.fixed, self.nm(eff).get("fixed", {}))
        if eff.name in self.screened:  # from where its screen ended
            scr = self.screened[eff.name]
            starts = [dict(st, **{p: scr.values[p] for p in eff.params})
                      for st in starts[:1]]
        best = best_fit(self.tests, m2, starts[:REFIT_STARTS], fx, rank=True)
        if best is None:
            return None
        why = implausible(eff.name, best.values, best.stderr, best, ref_offsets=fit.offsets)
        if why:
            # a size the tests rule out: refused, whatever it gains
            self.history.append({"step": self.step, "implausible": eff.name, "why": why})
            self.rejected.append(rejection(
                eff, self.nm(eff).get("reason", "its score ranked it"),
                self.step, best, self.current_ho, None, f"refused: {why}",
                in_sample_gain=1.0 - best.metrics["nrmse"] / fit.metrics["nrmse"]))
            return None
        return (eff, best, s)

    def judge(self, trials: list[tuple]) -> list[tuple]:
        """Held-out NRMSE of the best in-sample candidates and of every named cause:
        (held-out NRMSE, effect, fit, score).

        Parameters
        ----------
        trials : list of tuple
            (effect, fit, score) per refitted effect, from :meth:`trials`.
        """
        fit = self.fit
        judged = []
        for j, (eff, r2, s) in enumerate(trials):
            if j >= JUDGED and eff.name not in self.named and not self.exhaustive:
                continue  # (a named cause is judged in both its forms)
            if self.over_budget():
                self.not_tried.append(eff.name + " (held-out check)")
                continue
            nm = self.nm(eff)
            in_gain = 1.0 - r2.metrics["nrmse"] / fit.metrics["nrmse"]
            if nm and not nm.get("replaces") and not nm.get("corroborate") \
                    and in_gain < IN_SAMPLE_GAIN:
                # a named cause that does not even gain in-sample what the held-out test asks
                # of it: its gain is said, the held-out fits are spared
                self.rejected.append(rejection(
                    eff, nm["reason"], self.step, r2, self.current_ho, None,
                    f"in-sample NRMSE {100 * fit.metrics['nrmse']:.2f} -> "
                    f"{100 * r2.metrics['nrmse']:.2f} % ({100 * in_gain:+.1f} %), under half the "
                    f"{100 * MIN_HOLDOUT_GAIN:.0f} % an effect must gain on held-out data: not "
                    "accepted (held-out fits not run)", in_sample_gain=in_gain))
                continue
            if not nm and in_gain < IN_SAMPLE_GAIN:
                # it cannot gain on held-out tests what it does not gain on the fitted ones
                self.history.append({"step": self.step, "not_judged": eff.name,
                                     "in_sample_gain": in_gain})
                continue
            fx = fixed_for(r2.model, self.held, eff.fixed, nm.get("fixed", {}))
            ho = self.holdout_nrmse(r2.model, dict(r2.values), fx or None, eff=eff, key=r2)
            judged.append((ho, eff, r2, s))
        return judged

    def corroborated(self, z: tuple) -> bool:
        """An effect corroborated by an independent channel: its parameter as that channel
        says (within CORROBORATE_FACTOR) and a held-out gain of CORROBORATE_GAIN.

        Parameters
        ----------
        z : tuple
            A judged entry (held-out NRMSE, effect, fit, score).
        """
        c = self.nm(z[1]).get("corroborate")
        if not c or 1.0 - z[0] / self.current_ho < CORROBORATE_GAIN:
            return False
        got = z[2].values.get(c[0])
        return got is not None and c[1] > 0 and \
            1.0 / CORROBORATE_FACTOR <= got / c[1] <= CORROBORATE_FACTOR

    def linear_law_holdout(self, name: str) -> float | None:
        """Held-out NRMSE of the present model with the law's step held out of it (the law
        made linear there, as the replacement holds it) and no friction: the physical model
        the replacement's gain is measured against.

        Parameters
        ----------
        name : str
            The replacing effect's name.
        """
        nm = self.named[name]
        if "ho_linear_law" not in nm:
            fit = self.fit
            fx = fixed_for(fit.model, self.held, nm.get("fixed", {}))
            st = {k: v for k, v in {**fit.values, **nm["starts"][0]}.items()
                  if k in fit.model.params}
            try:
                r = self.fit_model(fit.model, start=st, fixed=fx or None)
                law = {k: v for k, v in nm["starts"][0].items() if k in fit.model.params}
                nm["ho_linear_law"] = self.holdout_nrmse(r.model, dict(r.values), fx or None,
                                                         extra=lambda i: [law])
            except models.ModelError:
                nm["ho_linear_law"] = None
        return nm["ho_linear_law"]

    def replace_ok(self, z: tuple) -> bool:
        """A replacement (a physical element in place of the law's step) is accepted when it
        predicts within REPLACE_TOLERANCE of the step law and gains REPLACE_GAIN over the law
        without the step: its measured gain.

        Parameters
        ----------
        z : tuple
            A judged entry (held-out NRMSE, effect, fit, score).
        """
        if not self.nm(z[1]).get("replaces") or \
                z[0] > (1.0 + REPLACE_TOLERANCE) * self.current_ho:
            return False
        lin = self.linear_law_holdout(z[1].name)
        return lin is not None and 1.0 - z[0] / lin >= REPLACE_GAIN

    def pair_with_replacement(self, judged, eff, r2, ho):
        """A replacement that fails alone may need the effect that wins this step: the law's
        step imitated the friction *and* the corner a free play makes.  The physical element
        is then judged together with the winner, against the winner on the law's step.
        Returns (judged entry, joint fit, its held-out NRMSE) or None.

        Parameters
        ----------
        judged : list of tuple
            The judged entries (held-out NRMSE, effect, fit, score).
        eff : Effect
            The step's winner.
        r2 : FitResult
            The winner's fit.
        ho : float
            The winner's held-out NRMSE.
        """
        named = self.named
        for z in judged:
            if z[1].name == eff.name or not self.nm(z[1]).get("replaces") or self.over_budget():
                continue
            peff, pres = z[1], z[2]
            m3 = eff.extend(pres.model)
            fx3 = fixed_for(m3, self.held, peff.fixed, named[peff.name].get("fixed", {}),
                            eff.fixed)
            st3 = {k: v for k, v in {**r2.values, **pres.values}.items() if k in m3.params}
            try:
                r3 = self.fit_model(m3, start=st3, fixed=fx3)
                ho3 = self.holdout_nrmse(r3.model, dict(r3.values), fx3,
                                         parent=self.merged_folds(r2, pres), key=r3)
            except models.ModelError:
                continue
            self.history[-1]["holdout"][f"{peff.name}+{eff.name}"] = ho3
            if ho3 <= (1.0 + REPLACE_TOLERANCE) * ho and ho3 < z[0] and \
                    (self.linear_law_holdout(peff.name) or 0.0) * (1.0 - REPLACE_GAIN) >= z[0]:
                # beside the winner it predicts as the law's step does, and alone it gains
                # over the law without the step
                return (z, r3, ho3)
            break
        return None

    def companion_play(self, eff, r2, ho):
        """A replacement accepted on its own is tried at once with a free play beside it: the
        law's step (and the friction's transition velocity that replaces it) also rounds the
        corner a play makes, so the play's gain is measured on the physical model, with the
        transition restarted sharp.  Returns (backlash, fit, held-out NRMSE) or None.

        Parameters
        ----------
        eff : Effect
            The accepted replacement.
        r2 : FitResult
            Its fit.
        ho : float
            Its held-out NRMSE.
        """
        bl = EFFECTS["backlash"]
        m3 = bl.extend(r2.model)
        fx3 = fixed_for(m3, self.held, eff.fixed, self.named[eff.name].get("fixed", {}))
        a_min = min(ft.amplitude for ft in self.tests)
        sts = [{k: v for k, v in {**r2.values, "play": pl, **ve}.items() if k in m3.params}
               for pl in (0.1 * a_min, 0.5e-3) for ve in ({}, {"v_eps": 1e-3})]
        r3 = best_fit(self.tests, m3, sts, fx3, rank=True)
        if r3 is not None and not implausible("backlash", r3.values, r3.stderr, r3,
                                              ref_offsets=r2.offsets):
            ho3 = self.holdout_nrmse(r3.model, dict(r3.values), fx3 or None, eff=bl,
                                     parent=self.folds_for(r2), key=r3,
                                     extra=lambda i: [{"play": 0.5e-3, "v_eps": 1e-3}])
            self.history[-1]["holdout"][f"{eff.name}+backlash"] = ho3
            if 1.0 - ho3 / ho >= COMPANION_GAIN:
                return (bl, r3, ho3)
        return None

    def choose(self, judged: list[tuple], trials: list[tuple], cand_names: set[str]) -> bool:
        """The step's winner accepted (or not): a replacement that passes, or a corroborated
        cause, first; the named causes not accepted said in ``rejected``.  False when
        nothing is accepted (the search stops).

        Parameters
        ----------
        judged : list of tuple
            The judged entries (held-out NRMSE, effect, fit, score), from :meth:`judge`.
        trials : list of tuple
            The step's refits (effect, fit, score), from :meth:`trials`.
        cand_names : set of str
            The names of this step's candidates, the named causes among them.
        """
        fit, current_ho = self.fit, self.current_ho
        # a replacement (a physical element in place of what the base law imitates) that
        # predicts as well is preferred to a further effect: it removes the unphysical shape;
        # an effect corroborated by an independent channel (its parameter as that channel
        # says, a positive held-out gain) is accepted below the usual gain
        repl = [z for z in judged if self.replace_ok(z)]
        judged.sort(key=lambda z: z[0])
        regular = 1.0 - judged[0][0] / current_ho >= MIN_HOLDOUT_GAIN and \
            not self.nm(judged[0][1])
        special = repl + [z for z in judged if self.corroborated(z)]
        if repl or (special and not regular):
            # a replacement that passes comes first whatever else wins this step: it is the
            # base law read for what it is (the friction the step imitated), not an addition
            judged.remove(special[0])
            judged.insert(0, special[0])
        if self.force:
            # the beam's second branch: the runner-up of this step put first (it is accepted
            # only when it passes the same rule)
            forced = [z for z in judged if z[1].name == self.force and not self.nm(z[1])]
            if forced:
                judged.remove(forced[0])
                judged.insert(0, forced[0])
            self.force = None
        ho, eff, r2, s = judged[0]
        gain = 1.0 - ho / current_ho
        replacing = self.replace_ok(judged[0])
        corrob = self.corroborated(judged[0])
        # a corroborated cause beaten this step by a larger effect is tried again next step
        retry = {z[1].name for z in judged if self.corroborated(z) and z[1] is not eff}
        self.tried_named -= retry
        self.history.append({"step": self.step, "candidates": [
            {"effect": e.name, "nrmse": rr.metrics["nrmse"]} for e, rr, _ in trials],
            "holdout": {e.name: h for h, e, _, _ in judged}, "holdout_before": current_ho})
        accept = replacing or corrob or not (
            gain < MIN_HOLDOUT_GAIN or r2.metrics["nrmse"] > IN_SAMPLE_KEEP * fit.metrics["nrmse"])
        pair = self.pair_with_replacement(judged, eff, r2, ho) if accept and not replacing \
            else None
        companion = None
        if accept and replacing and not fit.model.has("backlash") and \
                "backlash" in cand_names and not self.over_budget():
            companion = self.companion_play(eff, r2, ho)
        paired = {pair[0][1].name} if pair else set()
        for h, e, rr, _ in judged:
            if self.nm(e) and not (accept and e is eff) and e.name not in retry \
                    and e.name not in paired:
                self.rejected.append(rejection(
                    e, self.nm(e)["reason"], self.step, rr, current_ho, h,
                    f"held-out NRMSE {100 * current_ho:.2f} -> {100 * h:.2f} % "
                    f"({100 * (1.0 - h / current_ho):+.1f} %), "
                    + ("not enough to accept it" if not (accept and e is eff) and
                       (1.0 - h / current_ho) < MIN_HOLDOUT_GAIN else
                       f"less than {eff.name}'s")))
        if not accept:
            return False
        if self.snap is not None and self.branch is None:
            # a runner-up that passes the rule too starts the beam's second branch from this
            # step's state (the two partial models are each extended greedily, and the
            # better one held out is kept)
            for z in judged[1:]:
                if z[1].name != eff.name and not self.nm(z[1]) and \
                        1.0 - z[0] / current_ho >= MIN_HOLDOUT_GAIN and \
                        z[2].metrics["nrmse"] <= IN_SAMPLE_KEEP * fit.metrics["nrmse"]:
                    self.branch = (self.snap, z[1].name, z[0])
                    break
        alts = [e.name for h, e, _, _ in judged[1:]
                if (1.0 - h / current_ho) > ALTERNATIVE_SHARE * gain]
        alts += [e.name for e, rr, _ in trials[JUDGED:]
                 if rr.metrics["nrmse"] < r2.metrics["nrmse"] * ALTERNATIVE_IN_SAMPLE
                 and e.name not in alts]
        alts = [a for a in alts if a != eff.name]  # (a named cause may be tried twice)
        if pair:
            self.accept_pair(pair, eff, r2, ho, s, alts)
        else:
            self.accept(eff, r2, ho, s, alts, replacing, corrob, companion)
        self.held.update(eff.fixed)  # an accepted effect's held parameters stay held
        # an earlier effect that stood in for this one (a friction for a delay or a play) goes
        # when it no longer gains beside it
        if len(self.accepted) >= 2 and not self.over_budget():
            self.drop_stand_ins()
        return True

    def accept_pair(self, pair, eff, r2, ho, s, alts) -> None:
        """A replacement and the step's winner accepted together: the replacement first (it
        is the reading of the base law), its gain measured against the law without the step;
        then the winner, its gain measured on top.

        Parameters
        ----------
        pair : tuple
            ((held-out NRMSE, replacement, its fit, its score), joint fit, joint held-out
            NRMSE), from :meth:`pair_with_replacement`.
        eff : Effect
            The step's winner.
        r2 : FitResult
            The winner's fit alone.
        ho : float
            The winner's held-out NRMSE alone.
        s : dict
            The winner's score.
        alts : list of str
            Alternative effects its correlations point to.
        """
        named, fit, current_ho = self.named, self.fit, self.current_ho
        (ho_p, peff, pres, ps), r3, ho3 = pair
        lin = named[peff.name]["ho_linear_law"]
        self.add_finding(peff, pres, ho_p, fit, lin, ps, extra=(
            f"; it replaces {named[peff.name]['replaces']} (the law made linear there): "
            f"held-out {100 * lin:.2f} % with the step held out of the law, "
            f"{100 * ho_p:.2f} % with it ({100 * current_ho:.2f} % on the law's step), "
            f"judged together with {eff.name}: with {eff.name} {100 * ho3:.2f} % against "
            f"{100 * ho:.2f} % for {eff.name} on the law's step"),
            gain_extra={"holdout_nrmse_step_law": current_ho})
        self.add_finding(eff, r3, ho3, pres, ho_p, s, alts=[a for a in alts if a != peff.name])
        self.held.update(named[peff.name].get("fixed", {}))
        self.held.update(peff.fixed)
        self.accepted.append({"effect": eff, "fixed": dict(eff.fixed), "values": dict(r2.values)})
        self.accepted.append({"effect": peff, "fixed": {**named[peff.name].get("fixed", {}),
                                                        **peff.fixed},
                              "values": dict(r3.values), "replaces": True})
        self.set_current(r3, ho3)

    def accept(self, eff, r2, ho, s, alts, replacing, corrob, companion) -> None:
        """The step's winner accepted (with the free play tried beside a replacement, when it
        gains).

        Parameters
        ----------
        eff : Effect
            The step's winner.
        r2 : FitResult
            Its fit.
        ho : float
            Its held-out NRMSE.
        s : dict
            Its score.
        alts : list of str
            Alternative effects its correlations point to.
        replacing : bool
            Whether it replaces the base law's step.
        corrob : bool
            Whether an independent channel corroborates it.
        companion : tuple or None
            (backlash, fit, held-out NRMSE) from :meth:`companion_play`, or None.
        """
        named, fit, current_ho = self.named, self.fit, self.current_ho
        nm = self.nm(eff)
        lin = nm.get("ho_linear_law") if replacing else None
        self.add_finding(
            eff, r2, ho, fit, lin if replacing else current_ho, s, alts=alts, extra=(
                f"; it replaces {named[eff.name]['replaces']} (the law made linear there): "
                f"held-out {100 * lin:.2f} % with the step held out of the law, "
                f"{100 * ho:.2f} % with it ({100 * current_ho:.2f} % on the law's step)"
                if replacing else "") + (
                f"; corroborated by an independent channel ({named[eff.name]['corroborate'][0]}"
                f" = {r2.values[named[eff.name]['corroborate'][0]]:.4g} against "
                f"{named[eff.name]['corroborate'][1]:.4g} from it)" if corrob else ""),
            gain_extra={"holdout_nrmse_step_law": current_ho} if replacing else None)
        self.set_current(r2, ho)
        self.held.update(nm.get("fixed", {}))
        self.accepted.append({"effect": eff, "fixed": {**nm.get("fixed", {}),
                                                       **eff.fixed}, "values": dict(r2.values),
                              "replaces": bool(replacing)})
        if companion:
            bl, r3, ho3 = companion
            self.add_finding(bl, r3, ho3, r2, ho, {"score": 0.0}, extra=(
                f"; tried together with {eff.name} (the law's step also rounded the corner "
                "a play makes)"))
            self.accepted.append({"effect": bl, "fixed": dict(bl.fixed),
                                  "values": dict(r3.values)})
            self.set_current(r3, ho3)

    def add_finding(self, eff, r2, ho, fit, before_ho, s, extra="", alts=(), caveats=(),
                    gain_extra=None) -> None:
        """A finding: ``eff`` fitted as ``r2`` (held-out NRMSE ``ho``) against ``fit`` (held-out
        ``before_ho``), with the caveats its correlations call for.

        Parameters
        ----------
        eff : Effect
            The effect found.
        r2 : FitResult
            The fit with it.
        ho : float
            That fit's held-out NRMSE.
        fit : FitResult
            The fit it is measured against.
        before_ho : float
            The held-out NRMSE it is measured against.
        s : dict
            Its score (``score``).
        extra : str
            Words appended to the evidence.
        alts : iterable of str
            Alternative effects already known.
        caveats : iterable of str
            Caveats already known.
        gain_extra : dict, optional
            Further entries of the finding's ``gain``.
        """
        caveats = list(caveats)
        alts = list(alts)
        for (a, b), rho in r2.correl.items():
            if abs(rho) < CONFOUND_RHO or not ({a, b} & set(eff.params)):
                continue
            mine, other = (a, b) if a in eff.params else (b, a)
            if other in eff.params:
                continue
            caveats.append(f"{mine} is correlated with {other} (rho = {rho:+.2f}): these "
                           f"tests hardly separate them" + (
                               "; tests at other frequencies would" if len({round(
                                   t.nominal.frequency, 2) for t in self.camp.tests}) < 3
                               else ""))
            alt = PARAM_EFFECT.get(other)
            if alt and alt != eff.name and alt not in alts:
                alts.append(alt)
        if {"f_c_rebound", "f_c_compression"} <= set(eff.params) and \
                not r2.model.has("backlash"):
            caveats.append("without a free play in the model, the difference between the "
                           "rebound and compression friction levels trades with the "
                           "load-cell offset (only their sum is measured)")
        params = {p: {"value": r2.values[p], "unit": r2.model.params[p].unit,
                      "stderr": r2.stderr.get(p)} for p in eff.params
                  if p in r2.values and p not in eff.fixed}
        self.findings.append(Finding(
            effect=eff.name, params=params, alternatives=alts,
            gain={"nrmse_before": fit.metrics["nrmse"], "nrmse_after": r2.metrics["nrmse"],
                  "holdout_nrmse_before": before_ho, "holdout_nrmse_after": ho,
                  **(gain_extra or {})},
            evidence=evidence(eff, r2, fit.metrics["nrmse"], r2.metrics["nrmse"],
                              before_ho, ho) + (
                f"; named by the residual description: {self.nm(eff)['reason']}"
                if self.nm(eff) else "") + extra,
            score=s["score"], caveats=caveats))
        self.warnings.extend(Note("diagnosis.caveat", f"{eff.name}: {c}") for c in caveats)

    def drop_stand_ins(self) -> None:
        """Each earlier accepted effect refitted away, the later ones kept: an effect whose
        removal now costs the held-out NRMSE less than ``DROP_GAIN`` stood in for a later one
        (a friction for a delay or a free play, a stiffness asymmetry for a friction
        asymmetry) and is dropped, with its measured gain said in ``rejected``; the model,
        its fit, held-out NRMSE and held parameters follow."""
        accepted, fit, current_ho = self.accepted, self.fit, self.current_ho
        folds = self.fold_fits
        i = 0
        while i < len(accepted) - 1 and len(accepted) >= 2:
            gone = accepted[i]
            rest = [a for j, a in enumerate(accepted) if j != i]
            m = model_of(self.base, [a["effect"] for a in rest])
            fixed = {}
            for a in rest:
                fixed.update(a["fixed"])
            fixed = fixed_for(m, fixed)
            st = {k: v for k, v in fit.values.items() if k in m.params}
            if gone.get("replaces"):
                # a replacement is judged against the law it replaced made physical (the step
                # held out of it, as it holds it), never against the step again
                fixed.update({k: v for k, v in gone["fixed"].items() if k in m.params})
            else:
                # what the dropped effect held goes back to the base fit's values
                for k in gone["fixed"]:
                    if k in m.params and k not in fixed and k in self.base_fit.values:
                        st[k] = self.base_fit.values[k]
            try:
                r = self.fit_model(m, start=st, fixed=fixed or None)
            except models.ModelError:
                i += 1
                continue
            if r.metrics["nrmse"] > (1.0 + DROP_IN_SAMPLE) * fit.metrics["nrmse"] and \
                    r.metrics["nrmse"] > ACCURACY:
                i += 1  # clearly needed in-sample: no held-out fits spent on it
                continue
            back = {k: st[k] for k in gone["fixed"] if k in st and k not in fixed}
            ho = self.holdout_nrmse(
                r.model, dict(r.values), fixed or None, parent=folds, key=r,
                extra=(lambda i, back=back: [{k: self.base_fold_fits[i].values.get(k, v)
                                              for k, v in back.items()}])
                if back and self.base_fold_fits else None)
            loss = 1.0 - current_ho / ho if ho > 0 else 0.0
            name = gone["effect"].name
            self.history.append({"step": self.step, "drop_check": name, "holdout_without": ho,
                                 "holdout_with": current_ho})
            if loss >= DROP_GAIN:
                i += 1
                continue
            later = ", ".join(a["effect"].name for a in accepted[i + 1:])
            rej = rejection(gone["effect"], "it was accepted at an earlier step", self.step, r,
                            ho, current_ho,
                            f"dropped: beside {later} it no longer gains (held-out NRMSE "
                            f"{100 * ho:.2f} % without it, {100 * current_ho:.2f} % with it, "
                            f"{100 * loss:+.1f} %): it stood in for what {later} explains")
            rej["dropped"] = True
            self.rejected.append(rej)
            self.findings[:] = [f for f in self.findings if f.effect != name]
            accepted.pop(i)
            fit, current_ho = r, ho
            folds = self.folds_for(r) or folds
        held = {}
        for a in accepted:
            held.update(a["fixed"])
        self.set_current(fit, current_ho)
        self.held = held

    def joint_refit(self) -> None:
        """The final model refitted with all accepted effects together, from the last fit and
        from starts that put each effect at its own values when it was found (its solo fit);
        the best in cost is kept, its held-out NRMSE measured, and every finding reports its
        final size."""
        fit = self.fit
        m = fit.model
        fixed = fixed_for(m, self.held) or None
        starts = []
        for a in self.accepted:
            st = dict(fit.values)
            st.update({p: a["values"][p] for p in a["effect"].params
                       if p in a["values"] and p in m.params})
            if st != fit.values:
                starts.append(st)
        best = best_fit(self.tests, m, starts, fixed, fit)
        ho = self.current_ho
        if best is not fit:
            ho = self.holdout_nrmse(best.model, dict(best.values), fixed, key=best)
            self.history.append({"joint_refit": True, "nrmse_before": fit.metrics["nrmse"],
                                 "nrmse_after": best.metrics["nrmse"], "holdout_after": ho})
        for f in self.findings:
            f.params_when_found = dict(f.params)
            f.params = {p: {"value": best.values[p], "unit": best.model.params[p].unit,
                            "stderr": best.stderr.get(p)} for p in f.params if p in best.values}
        self.set_current(best, ho)

    def unexplained(self) -> str | None:
        """What the final model leaves unexplained, when its error stays large."""
        fit, current_ho = self.fit, self.current_ho
        rho = fit.metrics.get("residual_lag1_autocorrelation", 0.0)
        ins = fit.metrics["nrmse"]
        if current_ho > UNEXPLAINED_MARGIN and ins < UNEXPLAINED_MARGIN and \
                current_ho > PROGRAMME_RATIO * ins:
            # the model meets every test it sees and misses the ones it does not: the tests do
            # not overlap (constant-velocity strokes each cover one speed; a programme of a few
            # far-apart tests) - a property of the programme, not a missing effect
            return (
                f"held-out NRMSE {100 * current_ho:.1f} % against {100 * ins:.2f} % in-sample: "
                "the model meets every test it is fitted to and misses the tests it did not "
                "see, so the tests do not cover each other's conditions (each its own speeds or "
                f"frequencies; held out: {self.holdout.scheme}); the held-out figure measures "
                "the test programme, not an effect the model lacks - more tests between these "
                "would tell")
        if current_ho > UNEXPLAINED_MARGIN or (ins > UNEXPLAINED_MARGIN and rho > UNEXPLAINED_RHO):
            return where_unexplained(fit, current_ho, rho)
        return None

    def base_holdout_alike(self) -> float:
        """The base model's held-out NRMSE with its folds started as every extended model's
        are, from its fit to all cycles: the figure the first step's candidates are judged
        against (the cold one, its folds started from each fold's own data, is reported as the
        base's and is the final figure when nothing is found; docs/diagnosis.md, "Held-out
        starts")."""
        if self.ho_base_alike is None and self.leak_free:
            # every model's folds start from their own training cycles: the base's cold
            # figure is the one its children are judged against
            self.ho_base_alike = self.ho_base
        if self.ho_base_alike is None:
            self.ho_base_alike = self.holdout_nrmse(self.base_fit.model,
                                                    dict(self.base_fit.values))
        return self.ho_base_alike

    def alike_warning(self) -> Note | None:
        """A warning when the final model, measured alike against the base (both with their
        folds started from their fits to all cycles), does not gain what the search asked of
        each finding (:data:`MIN_HOLDOUT_GAIN`); None when it does, or nothing was found."""
        if not self.findings or not math.isfinite(self.current_ho):
            return None
        alike = self.base_holdout_alike()
        gain = 1.0 - self.current_ho / alike
        if gain >= MIN_HOLDOUT_GAIN:
            return None
        return Note("diagnosis.holdout_alike", (
            f"measured alike, the final model {self.fit.model.name} gains {100 * gain:+.1f} % "
            f"held-out over the base {self.base} ({100 * self.current_ho:.2f} % against "
            f"{100 * alike:.2f} % with the base's folds started, as every extended model's "
            f"are, from its fit to all cycles; {100 * self.ho_base:.2f} % from each fold's own "
            "starting values): these findings are not shown to predict unseen cycles better "
            "than the base law"))

    def result(self) -> Diagnosis:
        """The diagnosis of the search's present state."""
        alike = self.alike_warning()
        if alike is not None and alike not in self.warnings:
            self.warnings.append(alike)
        d = Diagnosis(base_model=self.base, base_fit=self.base_fit, base_holdout=self.ho_base,
                      wrong=self.wrong, findings=self.findings, final_fit=self.fit,
                      final_holdout=self.current_ho, scores=self.all_scores,
                      unexplained=self.unexplained(), warnings=self.warnings,
                      elapsed_s=time.perf_counter() - self.t0, history=self.history,
                      holdout_scheme=self.holdout.scheme)
        d.base_holdout_alike = self.ho_base_alike
        d.rejected = self.rejected
        d.law_steps = law_degeneracy(self.fit)
        d.device = device_summary(self.fit, self.findings)
        d.family = self.family
        if (self.family is not None and self.family.family == "hydraulic" and d.device
                and d.device.startswith("not a hydraulic damper")):
            # the effects on the hydraulic base found a friction device: that is its family
            d.family = replace(self.family, family="friction", why=(
                "friction: " + self.family.why.removeprefix("hydraulic: ")
                + "; the effects on the hydraulic base then found dry friction carrying the "
                "force and no viscous law to speak of (see the device)"))
        return d


# ---------------------------------------------------------------------------------------------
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
    from dampfit.fitting.control import group_by_control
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
    (:func:`fitting.control.fit_by_control`: a table, a low-order law and a plot).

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
    from dampfit.fitting.control import fit_by_control

    quantity, pts = groups
    most = max(len(g) for _, g in pts)
    cands = [(u, g) for u, g in pts if len(g) == most]
    u_ref, ref = cands[len(cands) // 2]
    d = diagnose(Campaign(list(ref)), by_control=False, **kw)
    m = d.final_fit.model
    fixed = {k: v for k, v in (d.final_fit.fixed or {}).items() if k in m.params}
    cf = fit_by_control(camp, model=m, order=min(2, len(pts) - 1), fixed=fixed or None)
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
