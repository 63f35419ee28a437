"""A search step's third stage: the winner chosen and accepted (a replacement of the law's
step first, a corroborated cause, a replacement paired with the winner, the free play beside
a replacement), the findings written.

A mixin of :class:`~dampfit.fitting.diagnosis.search.EffectSearch` (see :mod:`.propose`).
"""
from __future__ import annotations

from dataclasses import dataclass

from dampfit import models
from dampfit.common.notes import Note
from dampfit.fitting.diagnosis import rules
from dampfit.fitting.diagnosis.toolkit import best_fit, evidence, fixed_for, rejection
from dampfit.fitting.diagnosis.document import Finding
from dampfit.fitting.diagnosis.rules import JUDGED, MIN_HOLDOUT_GAIN
from dampfit.fitting.effects import EFFECTS
from dampfit.fitting.sanity import implausible

# the effect a parameter belongs to (for alternatives named by a correlation)
PARAM_EFFECT = {"k_s": "series_stiffness", "k_t": "stiffness_asymmetry",
                "k_c": "stiffness_asymmetry", "mass": "inertia", "delay": "channel_delay",
                "f_c": "friction", "k_gas": "gas_spring", "play": "backlash",
                "kappa": "thermal_fade", "t_open": "fsd_bypass", "x_h": "position_bypass",
                "tau_lag": "valve_lag"}



@dataclass(frozen=True)
class Gain:
    """A fit with an effect and the fit it is measured against, each with its held-out NRMSE
    (dimensionless).

    Attributes
    ----------
    fit : FitResult
        The fit with the effect.
    ho : float
        Its held-out NRMSE.
    before : FitResult
        The fit it is measured against.
    before_ho : float
        That fit's held-out NRMSE.
    """

    fit: object
    ho: float
    before: object
    before_ho: float

class Accepting:
    """The accept stage of :class:`~dampfit.fitting.diagnosis.search.EffectSearch`."""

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
        gain = rules.gain(ho, current_ho)
        replacing = self.replace_ok(judged[0])
        corrob = self.corroborated(judged[0])
        # a corroborated cause beaten this step by a larger effect is tried again next step
        retry = {z[1].name for z in judged if self.corroborated(z) and z[1] is not eff}
        self.tried_named -= retry
        self.history.append({"step": self.step, "candidates": [
            {"effect": e.name, "nrmse": rr.metrics["nrmse"]} for e, rr, _ in trials],
            "holdout": {e.name: h for h, e, _, _ in judged}, "holdout_before": current_ho})
        accept = rules.accepted(ho, current_ho, r2.metrics["nrmse"], fit.metrics["nrmse"],
                                replacing, corrob)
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
                if z[1].name != eff.name and rules.branch_candidate(
                        z[0], current_ho, z[2].metrics["nrmse"], fit.metrics["nrmse"],
                        bool(self.nm(z[1]))):
                    self.branch = (self.snap, z[1].name, z[0])
                    break
        # (a named cause may be tried twice: the winner is not its own alternative)
        alts = rules.alternatives(
            eff.name, gain, [(e.name, rules.gain(h, current_ho)) for h, e, _, _ in judged[1:]],
            [(e.name, rr.metrics["nrmse"]) for e, rr, _ in trials[JUDGED:]],
            r2.metrics["nrmse"])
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
            if rules.pair_passes(ho3, ho, z[0], self.linear_law_holdout(peff.name)):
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
            if rules.companion_kept(ho3, ho):
                return (bl, r3, ho3)
        return None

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
        self.add_finding(peff, Gain(pres, ho_p, fit, lin), ps, extra=(
            f"; it replaces {named[peff.name]['replaces']} (the law made linear there): "
            f"held-out {100 * lin:.2f} % with the step held out of the law, "
            f"{100 * ho_p:.2f} % with it ({100 * current_ho:.2f} % on the law's step), "
            f"judged together with {eff.name}: with {eff.name} {100 * ho3:.2f} % against "
            f"{100 * ho:.2f} % for {eff.name} on the law's step"),
            gain_extra={"holdout_nrmse_step_law": current_ho})
        self.add_finding(eff, Gain(r3, ho3, pres, ho_p), s,
                         alts=[a for a in alts if a != peff.name])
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
            eff, Gain(r2, ho, fit, lin if replacing else current_ho), s, alts=alts, extra=(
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
            self.add_finding(bl, Gain(r3, ho3, r2, ho), {"score": 0.0}, extra=(
                f"; tried together with {eff.name} (the law's step also rounded the corner "
                "a play makes)"))
            self.accepted.append({"effect": bl, "fixed": dict(bl.fixed),
                                  "values": dict(r3.values)})
            self.set_current(r3, ho3)

    def add_finding(self, eff, gain: Gain, s, extra="", alts=(), caveats=(),
                    gain_extra=None) -> None:
        """A finding: ``eff`` fitted as ``gain.fit`` (held-out NRMSE ``gain.ho``) against
        ``gain.before`` (held-out ``gain.before_ho``), with the caveats its correlations call
        for.

        Parameters
        ----------
        eff : Effect
            The effect found.
        gain : Gain
            The fit with it and the fit it is measured against, each with its held-out NRMSE.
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
        r2, ho, fit, before_ho = gain.fit, gain.ho, gain.before, gain.before_ho
        caveats = list(caveats)
        alts = list(alts)
        for (a, b), rho in r2.correl.items():
            if not rules.confounded(rho) or not ({a, b} & set(eff.params)):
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
