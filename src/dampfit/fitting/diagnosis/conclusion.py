"""The search's verdict: what the final model leaves unexplained, the base measured alike,
whether a delay or a mass is the rig's, and the :class:`Diagnosis` of the search's state.

A mixin of :class:`~dampfit.fitting.diagnosis.search.EffectSearch` (see :mod:`.propose`).
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

from dampfit.common.notes import Note
from dampfit.fitting.diagnosis import rules
from dampfit.fitting.diagnosis.device import device_summary
from dampfit.fitting.diagnosis.lawshape import law_degeneracy
from dampfit.fitting.diagnosis.residual import where_unexplained
from dampfit.fitting.diagnosis.document import Diagnosis
from dampfit.fitting.diagnosis.rules import MIN_HOLDOUT_GAIN


class Verdict:
    """The verdict stage of :class:`~dampfit.fitting.diagnosis.search.EffectSearch`."""

    def unexplained(self) -> str | None:
        """What the final model leaves unexplained, when its error stays large."""
        fit, current_ho = self.fit, self.current_ho
        rho = fit.metrics.get("residual_lag1_autocorrelation", 0.0)
        ins = fit.metrics["nrmse"]
        kind = rules.unexplained_kind(current_ho, ins, rho)
        if kind == "programme":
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
        if kind == "structure":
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

    def rig_caveats(self) -> None:
        """A delay or a moving mass found is the rig's or the damper's: without a rig file
        the tests cannot tell (a calibration on a rigid dummy would); with one, what remains
        is beyond the calibrated rig's."""
        rig = next((t.meta["rig"] for t in self.camp.tests if t.meta.get("rig")), None)
        what = {"channel_delay": ("delay", "channel_delay_s", 1e3, "ms"),
                "inertia": ("moving mass", "moving_mass_kg", 1.0, "kg")}
        for f in self.findings:
            if f.effect not in what:
                continue
            name, key, scale, unit = what[f.effect]
            if rig is None:
                c = (f"the rig's own {name} and the damper's look the same in these tests: a "
                     "rig calibration on a rigid dummy (dampfit calibrate, then --rig) would "
                     "separate them")
            else:
                c = (f"the rig's calibrated {name} ({rig[key] * scale:.4g} {unit}, "
                     f"{rig.get('source') or 'the rig file'}) is taken out of the tests: this "
                     f"{name} is beyond it, the damper's own (or the calibration's error)")
            if c not in f.caveats:
                f.caveats.append(c)

    def result(self) -> Diagnosis:
        """The diagnosis of the search's present state."""
        self.rig_caveats()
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
        if (self.family is not None and self.family.fit is None
                and self.family.family in ("hydraulic", "mr") and d.device
                and d.device.startswith("not a hydraulic damper")):
            # the effects on the hydraulic base found a friction device: that is its family
            # (also where the base law's yield had read as an MR device's: no MR model was
            # taken, and the dry friction the effects found is what yields)
            d.family = replace(self.family, family="friction", why=(
                "friction: " + self.family.why.removeprefix("hydraulic: ").removeprefix("mr: ")
                + "; the effects on the hydraulic base then found dry friction carrying the "
                "force and no viscous law to speak of (see the device)"))
        return d
