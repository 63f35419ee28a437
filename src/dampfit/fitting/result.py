"""The result of a fit (:class:`FitResult`): values, uncertainties, metrics, and how it
reports itself (the JSON and text of ``dampfit fit``, the damper card)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import lmfit
import numpy as np

from dampfit import models
from dampfit.common.notes import kind_of, said_once
from dampfit.fitting.prepare import FitTest


# ---------------------------------------------------------------------------------------------
@dataclass(kw_only=True)
class FitResult:
    """A fit of a damper model to prepared tests (built by
    :meth:`dampfit.fitting.identify.Fitter.fit`, with keywords).

    Attributes
    ----------
    model : DamperModel
        The fitted model.
    values, stderr : dict
        Parameter values and standard errors (SI units; None where not estimated).
    offsets, offset_stderr : dict
        Profiled load-cell offset of every test and its standard error [N].
    correl : dict
        Correlations of parameter pairs.
    metrics : dict
        nrmse, nrmse_std, r2, cost, residual_lag1_autocorrelation, stderr_inflation.
    per_test : list of dict
        Per-test errors (the JSON's ``metrics.per_test``).
    warnings : list of str
        What the fit says of itself.
    converged, message, method, nfev, elapsed_s, h_max
        The optimiser's outcome, a description of the method, evaluations, time [s] and the
        internal step [s].
    sims, tests, lmfit_result
        Simulated force [N] per prepared test, the tests, lmfit's result.
    offsets_mode, fixed
        How it was fitted (enough to rebuild a fitter: the result keeps no live one).
    fitter_class
        The fitter class that made it, which :meth:`conf_interval` rebuilds (given by the
        fitter, so that this module imports nothing of it).
    """

    model: models.DamperModel
    values: dict[str, float]
    stderr: dict[str, float | None]
    offsets: dict[str, float]             # per test, N
    offset_stderr: dict[str, float]
    correl: dict[tuple[str, str], float]
    metrics: dict
    per_test: list[dict]
    warnings: list[str]
    converged: bool
    message: str
    method: str
    nfev: int
    elapsed_s: float
    h_max: float
    sims: list[np.ndarray] = field(repr=False, default_factory=list)
    tests: list[FitTest] = field(repr=False, default_factory=list)
    lmfit_result: object = field(repr=False, default=None)
    # how it was fitted (enough to rebuild a fitter: the result keeps no live one)
    offsets_mode: str = "per_test"
    fixed: dict = field(default_factory=dict)
    # the fitter class that made it (dampfit.fitting.identify.Fitter): what conf_interval
    # rebuilds; given by the fitter, so this module imports none of it
    fitter_class: object = field(repr=False, default=None)

    def conf_interval(self, sigmas=(1, 2)) -> dict[str, dict[str, list[float]]]:
        """lmfit's profile-likelihood confidence intervals of the fitted parameters (costly:
        a constrained refit per parameter and bound), on a fitter rebuilt for the purpose.

        Parameters
        ----------
        sigmas : tuple of int
            The confidence levels, in standard deviations.
        """
        if self.fitter_class is None:
            raise ValueError("this result was not made by a fitter: no profile to trace")
        with self.fitter_class(self.model, self.tests, offsets=self.offsets_mode, fixed=self.fixed,
                    h_max=self.h_max) as f:
            mini = lmfit.Minimizer(f.residual, self.lmfit_result.params)
            ci = lmfit.conf_interval(mini, self.lmfit_result, sigmas=list(sigmas))
        out = {}
        for name, rows in ci.items():
            d = {}
            for s in sigmas:
                ends = [v for pr, v in rows if pr and abs(pr - _prob(s)) < 1e-4]
                if len(ends) == 2:
                    d[f"{s}sigma"] = sorted(ends)
            out[name] = d
        return out

    # -- the result reports itself --------------------------------------------------------
    def to_dict(self, warnings_before=(), elapsed_s: float | None = None) -> dict:
        """The JSON of ``dampfit fit`` (``warnings_before``: the campaign's, listed first).

        Parameters
        ----------
        warnings_before : iterable
            The campaign's warnings, listed before the fit's.
        elapsed_s : float, optional
            Wall time [s] to report in place of the fit's own.
        """
        return {
            "model": self.model.name,
            "params": self.params_json(),
            "offsets": {k: {"value": v, "unit": "N", "stderr": self.offset_stderr.get(k)}
                        for k, v in self.offsets.items()},
            "metrics": {"nrmse": self.metrics["nrmse"], "nrmse_std": self.metrics["nrmse_std"],
                        "r2": self.metrics["r2"],
                        "per_test": self.per_test,
                        "residual_lag1_autocorrelation":
                            self.metrics["residual_lag1_autocorrelation"],
                        "stderr_inflation": self.metrics["stderr_inflation"]},
            "correlation": {f"{a},{b}": c for (a, b), c in self.correl.items()},
            "warnings": list(warnings_before) + list(self.warnings),
            # what each warning is about (dampfit.common.notes.KINDS), in the same order
            "warning_kinds": [kind_of(w) for w in (*warnings_before, *self.warnings)],
            "converged": self.converged,
            "method": self.method,
            "nfev": self.nfev,
            # None: one exact step per sample (a massless model without valves)
            "internal_step_s": self.h_max if self.h_max is not None and
            math.isfinite(self.h_max) else None,
            "elapsed_s": self.elapsed_s if elapsed_s is None else elapsed_s,
            # the rig calibration taken out of the tests (--rig), None when none was
            "rig": self.rig(),
        }

    def report(self, doc: dict | None = None) -> str:
        """The text ``dampfit fit`` prints: metrics, parameters, per-test errors, warnings.

        Parameters
        ----------
        doc : dict, optional
            The result of :meth:`to_dict`, when already made (otherwise made here).
        """
        doc = doc or self.to_dict()
        lines = [f"fit {self.model.name} to {len(self.tests)} test(s): NRMSE "
                 f"{100 * self.metrics['nrmse']:.2f} %, R^2 {self.metrics['r2']:.5f}, "
                 f"{'converged' if self.converged else 'NOT converged'} in "
                 f"{doc['elapsed_s']:.1f} s"]
        for k, v in doc["params"].items():
            se = "" if v["stderr"] is None else f" +- {v['stderr']:.3g}"
            lines.append(f"  {k:<22} {v['value']:>12.6g}{se} {v['unit']}")
        rig = self.rig()
        if rig:
            lines.append(f"  the rig taken out of every test ({rig.get('source') or 'a rig file'}"
                         f": {rig['rig_stiffness_n_per_m'] / 1e6:.4g} MN/m, "
                         f"{rig['channel_delay_s'] * 1e3:.3g} ms, {rig['moving_mass_kg']:.3g} kg)")
        elif any(k in self.values for k in ("k_s", "k_t", "k")):
            lines.append("  note: the series stiffness is the damper's and the rig's together "
                         "(1/k = 1/k_damper + 1/k_rig); calibrate the rig (dampfit calibrate) "
                         "and read with --rig to take it out")
        lines.append(f"  {'test':<22} {'NRMSE':>7} {'peak err':>9} {'offset [N]':>10}")
        for p in self.per_test:
            lines.append(f"  {p['name'][:22]:<22} {100 * p['nrmse']:6.2f}% "
                         f"{100 * p['peak_force_error']:+8.2f}% {p['offset_n']:10.1f}")
        lines += [f"warning: {w}" for w in said_once(doc["warnings"])]
        return "\n".join(lines)

    def rig(self) -> dict | None:
        """The rig calibration taken out of the fitted tests (``--rig``), or None.

        Returns
        -------
        dict or None
            :meth:`dampfit.bench.rig.Rig.to_dict` of the first test that has one.
        """
        return next((ft.test.meta["rig"] for ft in self.tests if ft.test.meta.get("rig")),
                    None)

    def card(self, data_paths, doc: dict | None = None):
        """The damper card of this fit, with its provenance (the data files and their
        hashes, the method, the fit's metrics and the programme as found in the data).

        Parameters
        ----------
        data_paths : iterable of str or Path
            The measured files or folders, hashed into the provenance.
        doc : dict, optional
            The result of :meth:`to_dict`, when already made.
        """
        from pathlib import Path

        from dampfit.models.card import Card, sha256
        from dampfit.common.version import tool_version

        doc = doc or self.to_dict()
        files = []
        for p in data_paths:
            pp = Path(p)
            for f in ([pp] if pp.is_file() else sorted(x for x in pp.rglob("*") if x.is_file())):
                files.append({"file": str(f), "sha256": sha256(f)})
        offs = list(self.offsets.values())
        meas = {"offset": {"value": float(np.mean(offs)) if offs else 0.0, "unit": "N",
                           "stderr": None, "doc": "mean of the per-test load-cell offsets"}}
        prov = {"tool_version": tool_version(), "data": files, "method": self.method,
                "fit": {"nrmse": doc["metrics"]["nrmse"], "r2": doc["metrics"]["r2"],
                        "converged": doc["converged"], "per_test": doc["metrics"]["per_test"],
                        "offsets": {k: v["value"] for k, v in doc["offsets"].items()},
                        # what the fit said of itself (not identified, on a bound, ...)
                        "warnings": list(self.warnings),
                        "warning_kinds": [kind_of(w) for w in self.warnings]},
                # the programme the card was identified from, as found in the data
                "plan": [{"test": r["name"], "amplitude_mm": r.get("amplitude_mm"),
                          "frequency_hz": r.get("frequency_hz"),
                          "velocity_mms": r.get("velocity_mms")}
                         for r in doc["metrics"]["per_test"]]}
        from dampfit.models.validity import envelope

        temps = [float(v) - 273.15 for ft in self.tests if ft.temperature is not None
                 for v in (np.min(ft.temperature[ft.mask]), np.max(ft.temperature[ft.mask]))]
        validity = envelope(doc["metrics"]["per_test"], temps)
        rig = self.rig()
        if rig:
            # the rig taken out of the tests before the fit (dampfit calibrate, --rig)
            prov["rig"] = {k: v for k, v in rig.items() if k != "runs"} | {
                "runs": [r.get("file") for r in rig.get("runs", [])]}
        return Card.from_values(self.model, self.values, self.stderr, measurement=meas,
                                provenance=prov,
                                correlation={f"{a},{b}": c for (a, b), c in self.correl.items()},
                                validity=validity, kstar_grid=self.kstar_grid())

    def kstar_grid(self) -> list[dict]:
        """The complex stiffness per fitted test: the measured loop's first harmonic (storage
        and loss stiffness [N/m]) and the fitted model's at the same stroke, both over the
        evaluated cycles of the fit's grid.

        Returns
        -------
        list of dict
            ``test``, ``amplitude_mm``, ``frequency_hz``, ``storage_n_per_m``,
            ``loss_n_per_m``, ``model_storage_n_per_m``, ``model_loss_n_per_m``.
        """
        from dampfit.models.frequency import first_harmonic

        rows = []
        for ft, sim in zip(self.tests, self.sims or [None] * len(self.tests)):
            m = ft.mask
            try:
                h = first_harmonic(ft.t[m], ft.x[m], ft.force[m], ft.frequency)
                hm = None if sim is None else first_harmonic(ft.t[m], ft.x[m], sim[m],
                                                              ft.frequency)
            except (ValueError, ZeroDivisionError):
                continue   # under a whole cycle evaluated
            rows.append({"test": ft.name, "amplitude_mm": ft.amplitude * 1e3,
                         "frequency_hz": ft.frequency, "storage_n_per_m": h.k_storage,
                         "loss_n_per_m": h.k_loss,
                         "model_storage_n_per_m": None if hm is None else hm.k_storage,
                         "model_loss_n_per_m": None if hm is None else hm.k_loss})
        return rows

    def _branches(self) -> list[tuple[float, float]]:
        """Per direction (rebound, compression): the quasi-static law's post-yield branch
        extrapolated to zero velocity, and the branch's force at the top test speed [N], as
        magnitudes (the line through half and all of the top speed)."""
        from dampfit.models.simulation import quasi_static_force

        v2 = max(ft.velocity for ft in self.tests)
        v1 = 0.5 * v2
        spec = self.model.compile(self.values)
        out = []
        for s in (1.0, -1.0):
            f1, f2 = (float(s * quasi_static_force(spec, np.array([s * v]))[0])
                      for v in (v1, v2))
            out.append((f2 - v2 * (f2 - f1) / (v2 - v1), f2))
        return out

    def yield_force(self) -> float | None:
        """The yield force [N]: the post-yield branch of the fitted quasi-static law
        extrapolated to zero velocity, averaged over rebound and compression, comparable
        across models (Bingham's f_c, Bouc-Wen's (1 - alpha) k z_y, Spencer's
        c1 alpha z_y / (c0 + c1), a bilinear law's (c1 - c2) v_knee); None without tests.

        Returns
        -------
        float or None
        """
        if not self.tests:
            return None
        return float(np.mean([fy for fy, _ in self._branches()]))

    def viscous_share(self) -> float:
        """The post-yield (viscous) force at the top test speed over the yield force, both
        summed over the two directions; inf when the yield force is not positive.

        Returns
        -------
        float
        """
        br = self._branches()
        fy = sum(y for y, _ in br)
        return sum(f2 - y for y, f2 in br) / fy if fy > 0 else float("inf")

    def params_json(self) -> dict:
        """Every fitted model parameter as JSON: value (SI), unit, standard error
        (None when unknown) and whether it was varied.
        """
        out = {}
        for p in self.model.params:
            if p.name in self.values:
                out[p.name] = {"value": self.values[p.name], "unit": p.unit,
                               "stderr": self.stderr.get(p.name), "vary": p.vary}
        return out


def _prob(sigma: float) -> float:
    from scipy.special import erf

    return float(erf(sigma / math.sqrt(2)))

