"""A search step's first stage: what it proposes (the candidates, the causes the residual
names, the screens, the effects refitted and their refits).

A mixin of :class:`~dampfit.fitting.diagnosis.search.EffectSearch`: its methods read and set
the search's state (``fit``, ``named``, ``screened``, ``history``...); the decisions are the
pure rules of :mod:`.rules`.
"""
from __future__ import annotations

from dampfit.fitting.diagnosis import rules
from dampfit.fitting.diagnosis.toolkit import best_fit, fixed_for, rejection
from dampfit.fitting.diagnosis.device import LAW_SCALING, friction_device
from dampfit.fitting.diagnosis.residual import describe_residual, named_effects
from dampfit.fitting.diagnosis.rules import MIN_HOLDOUT_GAIN, REFIT_STARTS, VALVE_PARAMS
from dampfit.fitting.diagnosis.scoring import delay_guesses
from dampfit.fitting.effects import EFFECTS, Effect, candidates
from dampfit.fitting.result import FitResult
from dampfit.fitting.sanity import implausible


class Proposing:
    """The propose stage of :class:`~dampfit.fitting.diagnosis.search.EffectSearch`."""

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

    def candidates(self) -> list[Effect]:
        """The catalogue's candidates for the current model (those an earlier step screened
        out left out; for a friction device, the effects that scale the law)."""
        cands = candidates(self.fit.model)
        lugre = self.fit.model.has("lugre")
        if lugre or friction_device(self.fit):
            # the dashpot law carries next to nothing (or, on the friction family's own
            # model, is its viscous friction): effects that act by scaling it (valves, oil
            # temperature) are not this device's physics
            gone = [e.name for e in cands if e.name in LAW_SCALING]
            cands = [e for e in cands if e.name not in LAW_SCALING]
            if gone:
                self.history.append({"step": self.step + 1, "not_candidates": gone, "why": (
                    "the friction family's LuGre model: its law is the viscous friction, "
                    "and these effects act by scaling a hydraulic law" if lugre else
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
        if not rules.needs_screen(eff.screen, name, eff.params, self.exhaustive):
            return True
        fit = self.fit
        m2 = eff.extend(fit.model)
        fx = fixed_for(m2, self.held, eff.fixed)
        st = [{k: v for k, v in {**fit.values, **x}.items() if k in m2.params}
              for x in eff.start(fit.values)]
        scr = self.screen(m2, eff, st[:1], fx)
        gain = 0.0 if scr is None else rules.gain(scr.metrics["nrmse"], fit.metrics["nrmse"])
        if rules.screen_passes(gain):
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
        top = rules.refitted(scores, self.passes, self.exhaustive, self.refit_top, self.named)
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
        if VALVE_PARAMS & set(eff.params):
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
