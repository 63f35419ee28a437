"""The result of a diagnosis (:class:`Diagnosis`, its :class:`Finding` s), its JSON
(:func:`diagnosis_document`, the document of ``dampfit diagnose --json``) and its text."""
from __future__ import annotations

from dataclasses import dataclass, field

from dampfit.fitting.diagnosis.residual import static_forces, temperature_trends
from dampfit.common.errors import InputError
from dampfit.common.notes import collapse_warnings, kind_of
from dampfit.fitting.result import FitResult


class DiagnosisError(InputError):
    """The campaign cannot be diagnosed (a user error: too little data)."""


@dataclass
class Finding:
    """An effect the search accepted.

    Attributes
    ----------
    effect : str
        The catalogue's name of the effect.
    params : dict
        Its parameters in the final joint fit: value (SI), unit, stderr.
    alternatives : list of str
        Effects that explain the residual about as well.
    gain : dict
        nrmse_before, nrmse_after, holdout_nrmse_before, holdout_nrmse_after (dimensionless).
    evidence : str
        Why, in words.
    score : float
        Its score-test score (share of the residual, 0..1).
    caveats : list of str
    params_when_found : dict or None
        Its parameters when it was accepted.
    """

    effect: str
    params: dict
    alternatives: list[str]
    gain: dict
    evidence: str
    score: float
    caveats: list[str] = field(default_factory=list)
    # its parameters when it was accepted (``params`` are the final joint fit's)
    params_when_found: dict | None = None


@dataclass
class Diagnosis:
    """The diagnosis of a campaign: the base fit, what is wrong, the findings, the final fit
    and their held-out NRMSE (dimensionless), the search's scores and history, what was
    rejected, what the device is; :meth:`to_dict` is the JSON of ``dampfit diagnose``,
    :meth:`report` its text."""

    base_model: str
    base_fit: FitResult
    base_holdout: float
    wrong: list[dict]
    findings: list[Finding]
    final_fit: FitResult
    final_holdout: float
    scores: list[dict]
    unexplained: str | None
    warnings: list[str]
    elapsed_s: float
    history: list[dict] = field(default_factory=list)
    holdout_scheme: str = ""
    rejected: list[dict] = field(default_factory=list)   # named causes tried and not accepted
    law_steps: list[dict] = field(default_factory=list)  # the final law, still a step?
    device: str | None = None    # what the device is, when not a hydraulic damper
    # the base's held-out NRMSE with its folds started as the extended models' are, from its
    # fit to all cycles: what the findings are judged against (None for an elastic element)
    base_holdout_alike: float | None = None
    control: object = None       # fitting.bycontrol.ControlFit: parameters against the input
    control_reference: dict | None = None  # the operating point the search ran on
    family: object = None        # diagnosis.family.FamilyChoice: the device family chosen first

    # -- the result reports itself --------------------------------------------------------
    def to_dict(self) -> dict:
        """The JSON of ``dampfit diagnose`` (see :func:`diagnosis_document`)."""
        return diagnosis_document(self)

    def report(self, doc: dict | None = None) -> str:
        """The text ``dampfit diagnose`` prints.

        Parameters
        ----------
        doc : dict, optional
            The result of :meth:`to_dict`, when already made (otherwise made here).
        """
        doc = doc or self.to_dict()
        b = doc["base_metrics"]
        alike = b.get("holdout_nrmse_alike")
        L = ["verdict:"] + [f"  {v}" for v in verdict_lines(doc)] + ["", "details:"]
        L += [f"base model {doc['base_model']}: NRMSE {100 * b['nrmse']:.2f} % "
             f"(held-out {100 * b['holdout_nrmse']:.2f} %" + (
                 f"; {100 * alike:.2f} % refitted on each fold the way every candidate is, "
                 "the figure the findings are judged against)" if alike is not None else ")")]
        if doc["wrong"]:
            L.append("what is wrong:")
        L += [f"  - {w['text']}" for w in doc["wrong"]]
        if not doc["findings"] and doc["final_model"] == doc["base_model"]:
            L.append("no catalogue effect gives a real held-out gain: the base model stands")
        for i, f in enumerate(doc["findings"], 1):
            g = f["gain"]
            pars = ", ".join(f"{k} = {v['value']:.4g} {v['unit']}" for k, v in f["params"].items())
            L.append(f"finding {i}: {f['effect']} ({pars}); NRMSE {100 * g['nrmse_before']:.2f}"
                     f" -> {100 * g['nrmse_after']:.2f} %, held-out "
                     f"{100 * g['holdout_nrmse_before']:.2f} -> "
                     f"{100 * g['holdout_nrmse_after']:.2f} %"
                     + (f"; alternatives: {', '.join(f['alternatives'])}"
                        if f["alternatives"] else ""))
            L += [f"    caveat: {c}" for c in f.get("caveats", [])]
        fm = doc["final_metrics"]
        L.append(f"final model {doc['final_model']}: NRMSE {100 * fm['nrmse']:.2f} % (held-out "
                 f"{100 * fm['holdout_nrmse']:.2f} %) in {doc['elapsed_s']:.0f} s")
        L += [f"rejected: {r['text']}" for r in doc["rejected"]]
        if doc["stopped"]:
            L.append(f"stopped: {doc['stopped']}")
        dev = doc["device"]
        if dev.get("family"):
            L.append(f"device family: {dev['why']}")
        if dev.get("summary"):
            L.append(f"device: {dev['summary']}")
        L.append(f"static force: {doc['static_force']['text']}")
        L += [f"lab's preprocessing: {r['text']}" for r in doc.get("lab_preprocessing") or []]
        L += [f"temperature: {tr['text']}" for tr in doc["temperature"] if not tr["fade"]]
        if doc["unexplained"]:
            L.append(f"unexplained: {doc['unexplained']}")
        if doc.get("control"):
            ref = doc["control_reference"]
            L.append(f"control input: the search ran at {ref['input']:.4g} {ref['unit']} "
                     f"({ref['tests']} tests); the final model fitted at every operating point:")
            L += ["  " + ln for ln in self.control.report().splitlines()]
        kinds = list(doc.get("warning_kinds") or [])
        kinds += [""] * (len(doc["warnings"]) - len(kinds))
        L += [f"warning ({_warning_subject(k, self.control is not None)}): {w}"
              for w, k in collapse_warnings(doc["warnings"], kinds)]
        return "\n".join(L)



_FAMILY_WORDS = {"hydraulic": "a hydraulic damper", "friction": "a dry-friction device",
                 "mr": "an MR (magnetorheological) device",
                 "elastic": "not a damper: an elastic element"}


def _warning_subject(kind: str, control: bool = False) -> str:
    """What a warning is about, from its kind: the base model's fit (the fits, with a control
    input: one per operating point), the data, the diagnosis."""
    head = (kind or "").split(".", 1)[0]
    return {"fit": "the fits" if control else "the base model's fit", "ingest": "the data",
            "diagnosis": "the diagnosis"}.get(head, head or "note")


def worst_test(doc: dict) -> dict | None:
    """The test the final model meets worst (largest NRMSE), from the diagnosis JSON.

    Parameters
    ----------
    doc : dict
        The diagnosis JSON.

    Returns
    -------
    dict or None
        Its row of ``final_metrics.per_test``.
    """
    rows = doc["final_metrics"].get("per_test") or []
    return max(rows, key=lambda r: r["nrmse"]) if rows else None


def verdict_lines(doc: dict) -> list[str]:
    """The verdict a test engineer reads first: which device, the final model and how well it
    predicts cycles it was not fitted to, each finding in one sentence with its size, what is
    left unexplained and the test met worst.

    Parameters
    ----------
    doc : dict
        The diagnosis JSON (:func:`diagnosis_document`).

    Returns
    -------
    list of str
        One sentence per line.
    """
    from dampfit.fitting.effects import EFFECTS

    dev = doc.get("device") or {}
    what = dev.get("summary") or _FAMILY_WORDS.get(dev.get("family"), "a damper")
    b, fm = doc["base_metrics"], doc["final_metrics"]
    out = [f"The device is {what}.  Final model {doc['final_model']}: it predicts the "
           f"held-out cycles within {100 * fm['holdout_nrmse']:.2f} % NRMSE "
           f"({100 * fm['nrmse']:.2f} % on the cycles it was fitted to); the base model "
           f"{doc['base_model']} did {100 * b['holdout_nrmse']:.2f} %."]
    for f in doc["findings"]:
        eff = EFFECTS.get(f["effect"])
        name = eff.physics if eff is not None else f["effect"].replace("_", " ")
        size = ", ".join(f"{k} = {v['value']:.4g} {v['unit']}" for k, v in f["params"].items())
        g = f["gain"]
        out.append(f"Found: {name} ({size}); it brings the held-out error from "
                   f"{100 * g['holdout_nrmse_before']:.2f} to "
                   f"{100 * g['holdout_nrmse_after']:.2f} %"
                   + (f", though {', '.join(f['alternatives'])} would explain it as well"
                      if f["alternatives"] else "") + ".")
    if not doc["findings"]:
        out.append("Nothing of the effect catalogue predicts the held-out cycles enough "
                   "better: the base model stands.")
    groups = (doc.get("control") or {}).get("groups") or []
    if groups:
        ref = doc.get("control_reference") or {}
        out.append(f"The effects were searched at {ref.get('input', float('nan')):.4g} "
                   f"{ref.get('unit', '')}; the final model fitted at each operating point "
                   "predicts its held-out cycles within: " + ", ".join(
                       f"{g['input']:.4g} {g['unit']} "
                       + ("-" if g.get("holdout_nrmse") is None else
                          f"{100 * g['holdout_nrmse']:.2f} %")
                       + ("" if g.get("yield_force_n") is None else
                          f" (yield {g['yield_force_n']:.4g} N)") for g in groups) + ".")
    if doc["unexplained"]:
        out.append(f"Not explained: {doc['unexplained']}.")
    w = worst_test(doc)
    if w is not None:
        out.append(f"Met worst: test {w['name']} ({w['amplitude_mm']:.3g} mm, "
                   f"{w['frequency_hz']:.3g} Hz), NRMSE {100 * w['nrmse']:.2f} %.")
    return out


def diagnosis_document(d: Diagnosis) -> dict:
    """The JSON document of ``dampfit diagnose`` (its keys are a contract).

    Parameters
    ----------
    d : Diagnosis

    Returns
    -------
    dict
        base_model, base_metrics, holdout, wrong, findings, final_model, final_params,
        final_metrics, scores, stopped, static_force, temperature, unexplained, rejected, device
        (family, model, families, why, summary), control, control_reference, warnings,
        elapsed_s [s]; NRMSE values are dimensionless,
        parameters in SI units with their unit.
    """
    def params_of(fit):
        out = fit.params_json()
        for k, v in fit.offsets.items():
            out[f"offset[{k}]"] = {"value": v, "unit": "N", "stderr": fit.offset_stderr.get(k)}
        return out

    return {
        "base_model": d.base_model,
        "base_metrics": {"nrmse": d.base_fit.metrics["nrmse"], "holdout_nrmse": d.base_holdout,
                         "holdout_nrmse_alike": d.base_holdout_alike},
        "holdout": d.holdout_scheme,
        "wrong": d.wrong,
        "findings": [{"effect": f.effect, "params": f.params, "alternatives": f.alternatives,
                      "gain": f.gain, "evidence": f.evidence, "score": f.score,
                      "caveats": f.caveats, "params_when_found": f.params_when_found or f.params}
                     for f in d.findings],
        "final_model": d.final_fit.model.name,
        "final_params": params_of(d.final_fit),
        "final_metrics": {"nrmse": d.final_fit.metrics["nrmse"], "holdout_nrmse": d.final_holdout,
                          "per_test": d.final_fit.per_test},
        "scores": d.scores,
        "stopped": next((h["stopped"] for h in d.history if "stopped" in h), None),
        "static_force": static_forces(d.final_fit),
        "temperature": temperature_trends(d.base_fit, everything=True),
        "unexplained": d.unexplained,
        "rejected": d.rejected,
        # the family chosen first (family, model, families measured, why) and, when it is
        # not a hydraulic damper, what it is in words (summary)
        "device": {**(d.family.to_dict() if d.family is not None else
                      {"family": None, "model": None, "families": [], "why": None}),
                   "summary": d.device},
        "control": d.control.to_dict() if d.control is not None else None,
        "control_reference": d.control_reference,
        "warnings": d.warnings,
        "warning_kinds": [kind_of(w) for w in d.warnings],
        "elapsed_s": d.elapsed_s,
        "lab_preprocessing": lab_preprocessing(
            [d.final_fit] + ([g.result for g in d.control.groups] if d.control is not None
                             else [])),
    }


def lab_preprocessing(fits: list[FitResult]) -> list[dict]:
    """What the lab's software did to the fitted tests' signals, as the fits modelled it (the
    simulated force and stroke through the same processing): one row per kind of processing.

    Parameters
    ----------
    fits : list of FitResult
        The final fit (and, with a control input, the fit at every operating point).

    Returns
    -------
    list of dict
        ``preprocessing`` (as the manifest or rig file states it), ``tests`` (how many),
        ``names`` (which), ``text`` (the sentence the report says); empty when every file
        was exported unfiltered.
    """
    rows: dict[str, dict[str, None]] = {}      # preprocessing -> test names (ordered set)
    for fit in fits:
        for ft in fit.tests:
            lf = (getattr(ft.test, "meta", None) or {}).get("lab_filter")
            if lf and lf.get("text") and lf["text"] != "none":
                rows.setdefault(lf["text"], {})[ft.name] = None
    return [{"preprocessing": k, "tests": len(v), "names": list(v),
             "text": f"{k} on {len(v)} of the fitted tests: the simulated force and stroke go "
                     "through it before they are compared"} for k, v in rows.items()]

