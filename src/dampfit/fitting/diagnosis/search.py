"""The search for the effects the base model lacks (:class:`EffectSearch`); the public entry is
:func:`dampfit.fitting.diagnosis.entry.diagnose`.

1. **Base fit** of the base model (default ``maxwell``) over the campaign, and the device
   family chosen on the same held-out judge (:mod:`.family`).
2. **What is wrong**: the residual described in engineering terms (:mod:`.residual`).
3. **Why**, step by step (:meth:`EffectSearch.search_step`), in four stages:

   - *propose* (:mod:`.propose`): every catalogue effect scored by a score test
     (:mod:`.scoring`); the best-scoring (a clear leader alone) and every cause the residual
     description names are screened and refitted;
   - *judge* (:mod:`.judge`): the refits judged on held-out cycles, every fold fitted from its
     own training cycles and each model's from its parent's fit in that fold (the leak-free
     judge, :mod:`.holdout`);
   - *accept* (:mod:`.accept`): the winner accepted by its held-out gain (a replacement of
     the law's step first, a corroborated cause), its alternatives named;
   - *prune* (:mod:`.prune`): an earlier effect that stood in for a later one dropped.

   The loop repeats while an effect is accepted; a step whose leaders fail refits every
   remaining effect while the residual is structured; on request a second partial model is
   carried from the first step whose runner-up also passes (the beam).
4. **Extend and measure**: the final model refitted jointly; NRMSE before and after,
   in-sample and held-out, per test and overall.

Every decision is a pure rule of :mod:`.rules`, its threshold in the one table of
:mod:`.thresholds`.  The campaign is prepared once (:func:`dampfit.fitting.prepare.prepare`);
every refit of the search, and every held-out fold, reuses the prepared tests.
"""
from __future__ import annotations

import copy
from dataclasses import replace
import time

from dampfit import models
from dampfit.bench.campaign import Campaign
from dampfit.common.progress import Progress
from dampfit.fitting.blas import on_one_blas_thread
from dampfit.fitting.diagnosis import rules
from dampfit.fitting.diagnosis.accept import Accepting
from dampfit.fitting.diagnosis.device import ELASTIC_MODEL, elastic_summary
from dampfit.fitting.diagnosis.family import FamilyChoice, choose_family
from dampfit.fitting.diagnosis.holdout import HoldOut
from dampfit.fitting.diagnosis.options import DiagnoseOptions
from dampfit.fitting.diagnosis.judge import Judging
from dampfit.fitting.diagnosis.lawshape import law_degeneracy
from dampfit.fitting.diagnosis.propose import Proposing
from dampfit.fitting.diagnosis.prune import Pruning
from dampfit.fitting.diagnosis.residual import describe_residual
from dampfit.fitting.diagnosis.document import Diagnosis, Finding
from dampfit.fitting.diagnosis.conclusion import Verdict
from dampfit.fitting.diagnosis.rules import (ACCURACY, BEAM_GAIN, MIN_HOLDOUT_GAIN,
                                             STRUCTURED_RHO, second_branch_wins)
from dampfit.fitting.diagnosis.scoring import delay_guesses, score_effects
from dampfit.fitting.prepare import Prepared, prepare
from dampfit.fitting.result import FitResult

__all__ = ["ACCURACY", "BEAM_GAIN", "MIN_HOLDOUT_GAIN", "STRUCTURED_RHO", "EffectSearch",
           "second_branch_wins"]


# ---------------------------------------------------------------------------------------------
class EffectSearch(Proposing, Judging, Accepting, Pruning, Verdict):
    """The search for the effects ``base`` lacks on one campaign (see the module docstring).

    Parameters
    ----------
    camp : Campaign
        The conditioned campaign.
    options : DiagnoseOptions, optional
        How to search (:class:`~dampfit.fitting.diagnosis.options.DiagnoseOptions`).
    **overrides
        Its fields to change (``progress=False``, ``beam=True``).

    Notes
    -----
    :meth:`run` does the search; its state (the current fit and held-out NRMSE, the
    findings, what is held, the history) lives on the instance, one method per part of a
    step.
    """

    def __init__(self, camp: Campaign, /, options: DiagnoseOptions | None = None,
                 **overrides):
        opts = self.options = DiagnoseOptions.of(options, **overrides)
        self.camp = camp
        self.base = opts.base
        self.max_effects = opts.max_effects
        self.folds = opts.folds
        self.accuracy = opts.accuracy
        self.refit_top = opts.refit_top
        self.progress = opts.progress
        self.time_budget = opts.time_budget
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
        self.beam = opts.beam
        self.branch: tuple | None = None
        self.snap: EffectSearch | None = None
        self.force: str | None = None  # the effect put first at the next step (a branch)
        # the leak-free judge: the current model's fit in each held-out fold, and the folds'
        # fits of every model judged (by id of its fit to all cycles)
        self.leak_free = opts.leak_free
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
        rival = self.snapshot() if self.family.rival is not None else None
        if self.family.fit is not None:
            self.adopt_base(self.family.model, self.family.fit, self.family.holdout,
                            self.family.folds[self.family.model])
        self.start_from(self.base_fit)
        self.extend()
        if self.branch is not None and not self.over_budget():
            self.second_branch()
        if rival is not None and not self.over_budget():
            self.rival_family(rival)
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

    def adopt_base(self, name: str, fit: FitResult, holdout: float, folds: list) -> None:
        """Take another family's model as the base the effects are searched on.

        Parameters
        ----------
        name : str
            The model's name.
        fit : FitResult
            Its fit to all cycles.
        holdout : float
            Its held-out NRMSE.
        folds : list of FitResult
            Its fold fits as the family stage judged it (each from its own training cycles).
        """
        self.base, self.base_fit, self.ho_base = name, fit, holdout
        if self.leak_free:
            self.folds_of[id(fit)] = (fit, folds)
            self.base_fold_fits = self.fold_fits = folds

    def start_from(self, fit: FitResult) -> None:
        """The search's start on the base's fit: what it gets wrong, its held-out error judged
        as every candidate's is (folds from its fit to all cycles), its warnings.

        Parameters
        ----------
        fit : FitResult
            The base model's fit to all cycles.
        """
        self.wrong = describe_residual(fit)
        self.set_current(fit, self.base_holdout_alike())
        self.warnings = list(fit.warnings)

    def rival_family(self, other: EffectSearch) -> None:
        """A friction device's second route: the effects searched on the friction family's
        own model (LuGre through a free play) as they were on the hydraulic base; its final
        model is kept when it predicts the held-out tests better by :data:`BEAM_GAIN` (the
        beam's rule), and both routes are said in the history and the family's reason.

        Parameters
        ----------
        other : EffectSearch
            A snapshot of the search taken before its effects (the rival's start).
        """
        name, fit, ho = self.family.rival
        other.branch, other.beam = ("taken",), False
        other.adopt_base(name, fit, ho, self.family.folds[name])
        other.start_from(fit)
        other.extend()
        rows = [{"base": b.base, "findings": [f.effect for f in b.findings],
                 "holdout_nrmse": b.current_ho} for b in (self, other)]
        kept = 1 if second_branch_wins(self.current_ho, other.current_ho, True,
                                       self.accuracy) else 0
        said = "; ".join(f"{r['base']}{''.join(' + ' + e for e in r['findings'])} "
                         f"{100 * r['holdout_nrmse']:.2f} %" for r in rows)
        entry = {"family_routes": rows, "kept": kept, "why": (
            f"a friction device, its effects searched on two bases: {said}; "
            + (f"{name} predicts better and is kept" if kept else
               f"the hydraulic base is kept ({name} does not predict better by "
               f"{100 * BEAM_GAIN:.0f} %, or the first is within the force accuracy "
               f"{100 * self.accuracy:.2f} %)"))}
        family = replace(self.family, why=self.family.why + "; " + entry["why"])
        if kept:
            t0, prog = self.t0, self.prog
            self.__dict__.update(other.__dict__)
            self.t0, self.prog = t0, prog
            reason = self.family.why.split("; ")[0].removeprefix("friction: ")
            family = replace(family, model=name, fit=fit, holdout=ho, why=(
                f"friction: {reason}; the friction family's own model {name} (LuGre friction "
                f"through a free play) with its effects predicts the held-out cycles at "
                f"{100 * rows[1]['holdout_nrmse']:.2f} %, the hydraulic base with its effects "
                f"({' + '.join([rows[0]['base']] + rows[0]['findings'])}) at "
                f"{100 * rows[0]['holdout_nrmse']:.2f} %: {name} is kept"))
        self.family = family
        self.history.append(entry)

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
        if rules.within_accuracy(self.current_ho, self.accuracy):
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
        return not self.over_budget() and rules.structured(rho, bool(scores), self.current_ho,
                                                           self.accuracy)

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


