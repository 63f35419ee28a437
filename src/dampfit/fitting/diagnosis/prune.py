"""The search's last stage: earlier effects that stood in for later ones dropped, and the
final model refitted with every accepted effect together.

A mixin of :class:`~dampfit.fitting.diagnosis.search.EffectSearch` (see :mod:`.propose`).
"""
from __future__ import annotations

from dampfit import models
from dampfit.fitting.diagnosis import rules
from dampfit.fitting.diagnosis.toolkit import best_fit, fixed_for, model_of, rejection


class Pruning:
    """The prune stage of :class:`~dampfit.fitting.diagnosis.search.EffectSearch`."""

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
            if rules.clearly_needed(r.metrics["nrmse"], fit.metrics["nrmse"]):
                i += 1  # clearly needed in-sample: no held-out fits spent on it
                continue
            back = {k: st[k] for k in gone["fixed"] if k in st and k not in fixed}
            ho = self.holdout_nrmse(
                r.model, dict(r.values), fixed or None, parent=folds, key=r,
                extra=(lambda i, back=back: [{k: self.base_fold_fits[i].values.get(k, v)
                                              for k, v in back.items()}])
                if back and self.base_fold_fits else None)
            name = gone["effect"].name
            self.history.append({"step": self.step, "drop_check": name, "holdout_without": ho,
                                 "holdout_with": current_ho})
            if not rules.stood_in(ho, current_ho):
                i += 1
                continue
            later = ", ".join(a["effect"].name for a in accepted[i + 1:])
            rej = rejection(gone["effect"], "it was accepted at an earlier step", self.step, r,
                            ho, current_ho,
                            f"dropped: beside {later} it no longer gains (held-out NRMSE "
                            f"{100 * ho:.2f} % without it, {100 * current_ho:.2f} % with it, "
                            f"{100 * rules.gain(current_ho, ho):+.1f} %): it stood in for what "
                            f"{later} explains")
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
