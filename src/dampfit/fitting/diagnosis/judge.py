"""A search step's second stage: the held-out judge (every fold fitted from its own training
cycles, each model's from its parent's fold fit: the leak-free judge) and the judgement of the
step's refits.

A mixin of :class:`~dampfit.fitting.diagnosis.search.EffectSearch` (see :mod:`.propose`).
"""
from __future__ import annotations

from dampfit import models
from dampfit.fitting.diagnosis import rules
from dampfit.fitting.diagnosis.toolkit import fixed_for, rejection
from dampfit.fitting.diagnosis.rules import MIN_HOLDOUT_GAIN, VALVE_PARAMS
from dampfit.fitting.diagnosis.scoring import delay_guesses
from dampfit.fitting.effects import Effect
from dampfit.fitting.identify import SEARCH_FTOL, identify
from dampfit.fitting.result import FitResult


class Judging:
    """The judge stage of :class:`~dampfit.fitting.diagnosis.search.EffectSearch`."""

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
        if VALVE_PARAMS & set(eff.params):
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
            nm = self.nm(eff)
            in_gain = rules.gain(r2.metrics["nrmse"], fit.metrics["nrmse"])
            verdict = rules.judge_or_not(j, eff.name in self.named, nm, in_gain,
                                         self.exhaustive)
            if verdict == "rank":
                continue
            if self.over_budget():
                self.not_tried.append(eff.name + " (held-out check)")
                continue
            if verdict == "named_short":
                # a named cause that does not even gain in-sample what the held-out test asks
                # of it: its gain is said, the held-out fits are spared
                self.rejected.append(rejection(
                    eff, nm["reason"], self.step, r2, self.current_ho, None,
                    f"in-sample NRMSE {100 * fit.metrics['nrmse']:.2f} -> "
                    f"{100 * r2.metrics['nrmse']:.2f} % ({100 * in_gain:+.1f} %), under half the "
                    f"{100 * MIN_HOLDOUT_GAIN:.0f} % an effect must gain on held-out data: not "
                    "accepted (held-out fits not run)", in_sample_gain=in_gain))
                continue
            if verdict == "short":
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
        return bool(c) and rules.corroborated(z[0], self.current_ho, z[2].values.get(c[0]),
                                              c[1])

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
                not rules.within_replace_tolerance(z[0], self.current_ho):
            return False   # (the law without the step is fitted only when it can matter)
        return rules.replacement_passes(z[0], self.current_ho,
                                        self.linear_law_holdout(z[1].name))
