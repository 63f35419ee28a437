"""Diagnosis: where the base model's force is wrong, which physical effect explains it, the
extended model, and its gain on tests the fit did not see.

1. **Base fit** of the base model (default ``maxwell``) over the campaign.
2. **What is wrong**: the residual described in engineering terms - which tests, which part of
   the cycle (just after a reversal, mid-stroke, near the stroke ends, late in a long stroke,
   late in the run), how large (N and % of the peak force).
3. **Why**: every catalogue effect is scored by a score test: its probes (the effect switched on
   a little, see ``fitting.effects``) change the simulated force by a regressor; the share of
   the residual that the best positive multiple of that regressor removes is the effect's score.
   The best-scoring effects (the leader alone when it scores three times the runner-up) are
   refitted for real; the cause is chosen by the gain on held-out
   tests (K-fold over the tests: fit on the others, predict the held-out), not by the in-sample
   fit.  Effects whose held-out gain is within 20 % of the best are reported as alternatives.
   The loop repeats while an effect improves the held-out NRMSE by more than 10 %.
4. **Extend and measure**: the final model is refitted; NRMSE before and after, in-sample and
   held-out, per test and overall.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from dampfit import models
from dampfit.bench.campaign import Campaign
from dampfit.models.signals import time_since_reversal

from dampfit.fitting.effects import EFFECTS, Effect, candidates
from dampfit.fitting.identify import FitResult, Fitter, identify, model_ratio_name, prepare, whole_cycles
from dampfit.common.progress import Progress
from dampfit.fitting.sanity import delay_from_xcorr, implausible

MIN_SCORE = 0.05          # share of the residual an effect must be able to explain
MIN_HOLDOUT_GAIN = 0.10   # relative held-out NRMSE improvement to accept an effect
ACCURACY = 0.005          # force accuracy of the bench (NRMSE): no effect is added below it
CONFOUND_RHO = 0.9        # |correlation| of two parameters that the tests hardly separate
UNEXPLAINED_MARGIN = 0.05  # final held-out NRMSE above this: say where the structure is
DEGENERATE_KNEE = 2e-3    # m/s: a knee below this with a steep first slope is a step at v = 0
DEGENERATE_RATIO = 10.0   # ... steep: c1 above this many times c2
FLAT_KNEE = 0.4           # ... or a knee below this share of the top test speed
FLAT_GROWTH = 0.15        # ... above which the force grows by less than this up to the top
# a physical element in place of an unphysical law shape (friction for a step at v = 0) is
# accepted while it predicts within this of the shape: the held-out comparison resolves what
# an effect must gain (MIN_HOLDOUT_GAIN), and a replacement adds no freedom, it removes some
# (the step's knee and slopes); a knee that fits a rig's ringing a little better is no
# evidence of a valve
REPLACE_TOLERANCE = MIN_HOLDOUT_GAIN
# ... and it must gain: a replacement, as every finding, is accepted only with a measured
# held-out gain, measured against the model with the step held out of the law (a friction of
# 14.6 kN that left the held-out error where it was - 43.2 -> 43.3 % - was once accepted as a
# 'replacement' of a law the base fit had bent into a step around a channel delay)
# an accepted effect whose removal, once a later effect is in, costs the held-out NRMSE less
# than this share stood in for the later one and is dropped
DROP_GAIN = 0.5 * MIN_HOLDOUT_GAIN
# the free play tried beside a friction that replaced the law's step is one hypothesis named
# in advance (a friction device's linkage), not the best of a search over the catalogue: it
# must gain half what a searched effect must
COMPANION_GAIN = 0.5 * MIN_HOLDOUT_GAIN
SHAPE_FOLLOWS_PCT = 3.0   # % RMS: a power law within this of the peak-force points follows them
# the effect a parameter belongs to (for alternatives named by a correlation)
PARAM_EFFECT = {"k_s": "series_stiffness", "k_t": "stiffness_asymmetry",
                "k_c": "stiffness_asymmetry", "mass": "inertia", "delay": "channel_delay",
                "f_c": "friction", "k_gas": "gas_spring", "play": "backlash",
                "kappa": "thermal_fade", "t_open": "fsd_bypass", "x_h": "position_bypass",
                "tau_lag": "valve_lag"}
HYSTERESIS_SHARE = 0.05   # loop branches parting at equal speed by this share of the peak force
# what the catalogue has that parts the loop's two branches at equal speed
HYSTERESIS_EFFECTS = ("valve_lag", "stiffness_asymmetry", "inertia", "channel_delay")


@dataclass
class Finding:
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
    control: object = None       # fitting.control.ControlFit: parameters against the input
    control_reference: dict | None = None  # the operating point the search ran on

    # -- the result reports itself --------------------------------------------------------
    def to_dict(self) -> dict:
        """The JSON of ``dampfit diagnose`` (see :func:`diagnosis_document`)."""
        return diagnosis_document(self)

    def report(self, doc: dict | None = None) -> str:
        """The text ``dampfit diagnose`` prints."""
        doc = doc or self.to_dict()
        b = doc["base_metrics"]
        L = [f"base model {doc['base_model']}: NRMSE {100 * b['nrmse']:.2f} % "
             f"(held-out {100 * b['holdout_nrmse']:.2f} %)"]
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
        if doc["device"]:
            L.append(f"device: {doc['device']}")
        L.append(f"static force: {doc['static_force']['text']}")
        L += [f"temperature: {tr['text']}" for tr in doc["temperature"] if not tr["fade"]]
        if doc["unexplained"]:
            L.append(f"unexplained: {doc['unexplained']}")
        if doc.get("control"):
            ref = doc["control_reference"]
            L.append(f"control input: the search ran at {ref['input']:.4g} {ref['unit']} "
                     f"({ref['tests']} tests); the final model fitted at every operating point:")
            L += ["  " + ln for ln in self.control.report().splitlines()]
        L += [f"warning: {w}" for w in doc["warnings"]]
        return "\n".join(L)


# ---------------------------------------------------------------------------------------------
def law_degeneracy(fit: FitResult) -> list[dict]:
    """Sides of a fitted bilinear law that have become a step at v = 0: a knee below 2 mm/s
    (or below a fifth of the slowest test's peak velocity) with c1 more than ten times c2.
    Physically that is no valve: it is a force of c1 v_knee that appears as soon as the piston
    moves, whatever the speed - dry friction imitated by the dashpot law."""
    v = fit.values
    out = []
    # "far below the test speeds": 2 mm/s, or a fifth of the slowest test's peak velocity (a
    # sine spends 13 % of its time below that)
    speeds = [ft.velocity for ft in fit.tests if ft.velocity > 0]
    knee_max = max(DEGENERATE_KNEE, 0.2 * min(speeds)) if speeds else DEGENERATE_KNEE
    v_top = max(speeds) if speeds else 0.0
    for side in ("rebound", "compression"):
        c1, vk, c2 = (v.get(f"c1_{side}"), v.get(f"v_knee_{side}"), v.get(f"c2_{side}"))
        if c1 is None or vk is None or c2 is None:
            continue
        steep = c1 > DEGENERATE_RATIO * max(c2, 1e-12)
        # or flat: above a knee low in the test speeds the force hardly grows any more (less
        # than FLAT_GROWTH of the step up to the top speed) - a force independent of speed
        growth = c2 * max(v_top - vk, 0.0) / max(c1 * vk, 1e-12)
        flat = vk < FLAT_KNEE * v_top and growth < FLAT_GROWTH
        if (vk < knee_max and steep) or (flat and steep):
            out.append({"side": side, "step_n": float(c1 * vk), "v_knee_mms": float(vk * 1e3),
                        "c1_ns_per_m": float(c1), "c2_ns_per_m": float(c2),
                        "growth_to_top": float(growth), "v_top_mms": float(v_top * 1e3)})
    return out


def law_shape_evidence(fit: FitResult) -> dict | None:
    """Does the fitted law miss the shape of the measured characteristic?  The instants of
    peak force put (v, F) on the law at any frequency (``peak_force_points``); a digressive
    power law F = c |v|^n is fitted to them per direction and compared with the fitted base
    law at the same points.  Evidence when the power law follows the points (within 3 % RMS,
    about their scatter), at least twice as closely as the base law, which misses them by
    more than 2 % RMS.  (A valve that opens spreads the points: no law follows them, and the
    valve is the cause to look for, not the law.)"""
    from dampfit.models.simulation import quasi_static_force

    from dampfit.fitting.identify import peak_force_points
    from dampfit.fitting.table import Characteristic, fit_table

    if not (fit.model.has("bilinear") or fit.model.has("smooth_bilinear")):
        return None
    pts = peak_force_points(fit.tests)
    spec = fit.model.compile(fit.values)
    start, base_err, pw_err = {}, [], []
    for side, col, sgn in (("rebound", 1, 1.0), ("compression", 2, -1.0)):
        rows = sorted((p[0], p[col]) for p in pts if not np.isnan(p[col]))
        if len({round(v, 4) for v, _ in rows}) < 4:
            return None
        v = np.array([r[0] for r in rows])
        f = np.array([r[1] for r in rows])
        ch = Characteristic(v, f if sgn > 0 else None, f if sgn < 0 else None)
        pw = fit_table(ch, "power_law")
        start[f"c_{side}"] = pw["params"][f"c_{side}"]["value"]
        start[f"n_{side}"] = pw["params"][f"n_{side}"]["value"]
        pw_err += [q["error_pct"] for q in pw["points"]]
        base_err += list(100 * (quasi_static_force(spec, sgn * v) - f) / f)
    b = float(np.sqrt(np.mean(np.square(base_err))))
    w = float(np.sqrt(np.mean(np.square(pw_err))))
    if b < 2.0 or w > 0.5 * b or w > SHAPE_FOLLOWS_PCT:
        return None
    reason = (f"the peak-force points (on the law at any frequency) follow a digressive curve "
              f"F = c |v|^n (n = {start['n_rebound']:.2f} rebound, {start['n_compression']:.2f} "
              f"compression) within {w:.1f} % RMS, which the fitted bilinear law misses by "
              f"{b:.1f} % RMS")
    return {"reason": reason, "start": start, "base_rms_pct": b, "power_rms_pct": w}


def base_law_questions(fit: FitResult) -> list[dict]:
    """Fitted values that say something about the physics rather than fit it: a law
    coefficient on its bound, a series stiffness the tests cannot measure; in the words of
    ``describe_residual``."""
    out = []
    v = fit.values
    steps = {d["side"] for d in law_degeneracy(fit)}
    speeds = [ft.velocity for ft in fit.tests]
    for side in ("rebound", "compression"):
        if side in steps:
            continue  # said as a step
        for name in (f"c1_{side}", f"v_knee_{side}", f"c2_{side}"):
            if name not in v or not fit.model.params[name].vary:
                continue
            prm = fit.model.params[name]
            low = np.isclose(v[name], prm.min, rtol=1e-3)
            high = np.isclose(v[name], prm.max, rtol=1e-3)
            if not (low or high):
                continue
            if name.startswith("c2") and low:
                text = (f"{name} is at its lower bound ({prm.min:g} {prm.unit}): above the knee "
                        f"at {1e3 * v[f'v_knee_{side}']:.3g} mm/s the {side} force does not grow "
                        "with speed at all - a relief valve that holds its pressure, or a dry "
                        "force; the bilinear law cannot say which")
            elif name.startswith("v_knee") and high:
                text = (f"{name} is at its upper bound ({prm.max:g} m/s): no knee within the "
                        f"test speeds (up to {1e3 * max(speeds):.0f} mm/s), the {side} law is "
                        "linear here and c2 is not measured")
            else:
                text = (f"{name} is at its {'lower' if low else 'upper'} bound ({v[name]:g} "
                        f"{prm.unit}): the {side} law the data ask for is outside what a "
                        "bilinear law with physical values gives")
            out.append({"text": text, "tests": [], "magnitude_n": 0.0, "where": "law shape",
                        "bound": name})
    series = "k_s" in v or "k_t" in v
    freqs = sorted({round(ft.frequency, 3) for ft in fit.tests})
    if series and len(freqs) < 2:
        k = v.get("k_s", v.get("k_t"))
        se = fit.stderr.get("k_s", fit.stderr.get("k_t"))
        out.append({"text": (f"the series stiffness ({k:.3g} N/m"
                             + (f" +- {se:.2g}" if se else "") + ") is not measured by these "
                             f"tests: all run at {freqs[0]:g} Hz, and only tests whose "
                             "frequencies bracket k_s / (2 pi c) separate stiffness from "
                             "damping; the card carries the value the fit ended at"),
                    "tests": [], "magnitude_n": 0.0, "where": "identifiability",
                    "unidentified": "k_s"})
    return out


def degeneracy_findings(fit: FitResult) -> list[dict]:
    """The degenerate law in the words of ``describe_residual``."""
    out = []
    for d in law_degeneracy(fit):
        out.append({
            "text": (f"the fitted dashpot law is a step in {d['side']}: it reaches "
                     f"{d['step_n']:.0f} N by {d['v_knee_mms']:.2g} mm/s (c1 = "
                     f"{d['c1_ns_per_m']:.3g} N s/m, {d['c1_ns_per_m'] / max(d['c2_ns_per_m'], 1e-12):.0f}"
                     f" times c2)" + (f" and grows by only {100 * d['growth_to_top']:.0f} % "
                                      f"more up to {d['v_top_mms']:.0f} mm/s"
                                      if d["growth_to_top"] < FLAT_GROWTH else "")
                     + ", a force that appears as soon as the piston moves whatever the speed: "
                     "dry friction imitated by the dashpot law; friction is tried in its place"),
            "tests": [], "magnitude_n": d["step_n"], "where": "law shape",
            "law_step": d})
    return out


def named_effects(fit: FitResult, wrong: list[dict]) -> dict[str, dict]:
    """Effects that the description of the residual names as causes, with the reason and
    starting values from what was measured: they are always refitted and their held-out gain
    measured, whatever their score (an independent channel, or the base law's own shape, is
    evidence the score test does not see)."""
    out: dict[str, dict] = {}
    steps = [w["law_step"] for w in wrong if "law_step" in w]
    if steps:
        # friction in the step's place: the degenerate side of the law made linear (its knee
        # held far above the test speeds, c1 its viscous slope), so that the friction element
        # has to carry the step; accepted when the held-out error is not worse (it replaces
        # two law parameters by one physical one, it adds nothing)
        f_c = float(np.mean([d["step_n"] for d in steps]))
        v_top = max([ft.velocity for ft in fit.tests] + [0.1])
        law = {}
        hold = {}
        for d in steps:
            law[f"c1_{d['side']}"] = d["c2_ns_per_m"]
            hold[f"v_knee_{d['side']}"] = 10.0 * v_top
            hold[f"c2_{d['side']}"] = d["c2_ns_per_m"]
        # the other side, when its knee lies beyond the test speeds, is linear too: its c2 is
        # not measured, and a knee free to come down into the speeds a held-out test reaches
        # (once the fastest test is left out) predicts that test with any slope at all
        for sd in {"rebound", "compression"} - {d["side"] for d in steps}:
            vk, c1 = fit.values.get(f"v_knee_{sd}"), fit.values.get(f"c1_{sd}")
            if vk is not None and c1 is not None and vk > v_top:
                hold[f"v_knee_{sd}"] = 10.0 * v_top
                hold[f"c2_{sd}"] = c1
        side = {d["side"]: d["step_n"] for d in steps}
        # the knee of the step is the speed over which the friction builds up: its transition
        # velocity (half the knee: the sigmoid reaches 89 % of the level at twice v_eps)
        v_eps = min(max(0.5 * float(np.mean([d["v_knee_mms"] for d in steps])) * 1e-3, 1e-4),
                    0.1)
        law["v_eps"] = v_eps
        entry = {"reason": "; ".join(
            f"the base law is a step of {d['step_n']:.0f} N in {d['side']}" for d in steps),
            "starts": [{"f_c": f_c, **law}, {"f_c": 0.5 * f_c, **law}], "fixed": hold,
            "replaces": "the dashpot law's step"}
        elements, params = ("friction", "friction_transition"), ("f_c", "v_eps")
        if len(side) == 2 and abs(side["rebound"] - side["compression"]) > 0.1 * f_c:
            # steps of different size: the friction level per direction (the free play's
            # zero-force plateau, when there is one, tells it from the load-cell offset)
            elements = ("friction_asymmetry", "friction_transition")
            params = ("f_c_rebound", "f_c_compression", "v_eps")
            entry["starts"] = [{"f_c_rebound": k * side["rebound"],
                                "f_c_compression": k * side["compression"], **law}
                               for k in (1.0, 0.5)]
        entry["effect"] = dataclasses.replace(EFFECTS["friction"], elements=elements,
                                              params=params)
        out["friction"] = entry
    shape = [w["law_shape"] for w in wrong if "law_shape" in w]
    if shape and not steps:
        d = shape[0]
        out["law_shape"] = {"reason": d["reason"], "starts": [d["start"]]}
    hyst = [w["hysteresis"] for w in wrong if "hysteresis" in w]
    if hyst and not steps:
        reason = "; ".join(f"the loop's branches part at equal speed in {h['side']} "
                           f"({h['gap_n']:+.0f} N beyond the model's)" for h in hyst)
        out["valve_lag"] = {"reason": reason, "starts": []}
    fades = [w for w in wrong if w.get("fade")]
    if fades:
        k = -float(np.mean([w["percent_per_k"] for w in fades])) / 100.0
        out["thermal_fade"] = {"reason": "the energy per cycle follows the temperature channel ("
                               + ", ".join(f"{w['percent_per_k']:+.2f} %/K in {w['tests'][0]}"
                                           for w in fades) + ")",
                               "starts": [{"kappa": min(max(k, 1e-4), 0.05)}],
                               # an independent channel: a held-out gain that is positive and
                               # a kappa within a factor 2 of the channel's own estimate
                               "corroborate": ("kappa", k)}
    return out


SCALE_SPREAD = 1.5  # the force scale that fits each test alone spreads beyond this ratio


def test_scales(fit: FitResult) -> dict | None:
    """Whether the tests share one damper: the factor k_i that best scales the simulated force
    of each test onto its measurement (k = s.f / s.s over the evaluated cycles, offsets
    removed).  Asked of the final model only, when a residual is left: one damper has k near 1
    everywhere; factors spreading by more than 1.5 between tests mean the campaign holds
    several settings (band tensions, valves, dampers), which no single card describes (on the
    base model an unmodelled valve spreads them too: the iFSD demo's Maxwell fit runs from
    0.71 to 1.82)."""
    ks = []
    for ft, sim in zip(fit.tests, fit.sims):
        m = ft.mask
        s_ = sim[m] - np.mean(sim[m])
        f_ = ft.force[m] - np.mean(ft.force[m])
        den = float(s_ @ s_)
        if den > 0:
            ks.append((float(s_ @ f_) / den, ft.name))
    if len(ks) < 3:
        return None
    ks.sort()
    lo, hi = ks[0], ks[-1]
    if lo[0] <= 0 or hi[0] / lo[0] < SCALE_SPREAD:
        return None
    return {"text": (f"the tests do not share one damper: the force scale that fits each test "
                     f"alone runs from {lo[0]:.2f} ({lo[1]}) to {hi[0]:.2f} ({hi[1]}), "
                     f"{hi[0] / lo[0]:.1f} times; a campaign of several settings (band "
                     "tension, valve setting, another damper) is diagnosed one setting at a "
                     "time — no single card describes it"),
            "tests": [lo[1], hi[1]], "magnitude_n": 0.0, "where": "between tests",
            "scale_spread": {"min": lo[0], "max": hi[0],
                             "per_test": {n: k for k, n in ks}}}


def loop_parting(fit: FitResult) -> list[tuple[str, str, float, float]]:
    """F-v hysteresis the model does not reproduce: per test and direction, the mean measured
    force on the decelerating half minus that on the accelerating half (above 0.3 of the
    test's peak speed), less the same for the simulation.  Returns (test, side, gap beyond
    the model's [N], peak force [N]) where it exceeds HYSTERESIS_SHARE of the peak force."""
    out = []
    for ft, sim in zip(fit.tests, fit.sims):
        m = ft.mask
        v = ft.dxdt()[m]
        a = np.gradient(v, ft.t[m])
        f = ft.force[m] - fit.offsets.get(ft.name, 0.0)
        peak = float(np.max(np.abs(f)))
        for sgn in (1, -1):
            s = (np.sign(v) == sgn) & (np.abs(v) > 0.3 * ft.velocity)
            acc, dec = s & (a * sgn > 0), s & (a * sgn <= 0)
            if acc.sum() > 5 and dec.sum() > 5:
                gap = float(np.mean(f[dec]) - np.mean(f[acc]))
                gap_m = float(np.mean(sim[m][dec]) - np.mean(sim[m][acc]))
                if abs(gap - gap_m) > HYSTERESIS_SHARE * peak:
                    out.append((ft.name, "rebound" if sgn > 0 else "compression",
                                gap - gap_m, peak))
    return out


def where_unexplained(fit: FitResult, holdout: float, rho: float) -> str:
    """Where the final model's residual is, when it stays large: the tests that carry it, the
    part of the cycle and the quadrant of the F-v plane where it concentrates (with its share
    of the residual energy), and whether the two branches of the loop part at equal speed (F-v
    hysteresis that no element of the model produces)."""
    tot = 0.0
    per_test = []
    quad = {"rebound, accelerating": 0.0, "rebound, decelerating": 0.0,
            "compression, accelerating": 0.0, "compression, decelerating": 0.0}
    parts = {"mid-stroke (|x| < 0.3 A)": 0.0, "between mid-stroke and the ends": 0.0,
             "near the stroke ends (|x| > 0.85 A)": 0.0}
    hyst = loop_parting(fit)
    for ft, sim in zip(fit.tests, fit.sims):
        m = ft.mask
        r = sim[m] + fit.offsets.get(ft.name, 0.0) - ft.force[m]
        e = float(r @ r)
        tot += e
        per_test.append((e, ft))
        v = ft.dxdt()[m]
        a = np.gradient(v, ft.t[m])
        x = ft.x[m] - ft.x[m].mean()
        for key, sel in (("rebound, accelerating", (v > 0) & (a > 0)),
                         ("rebound, decelerating", (v > 0) & (a <= 0)),
                         ("compression, accelerating", (v <= 0) & (a < 0)),
                         ("compression, decelerating", (v <= 0) & (a >= 0))):
            quad[key] += float(r[sel] @ r[sel])
        near = np.abs(x) > 0.85 * ft.amplitude
        mid = np.abs(x) < 0.3 * ft.amplitude
        between = ~near & ~mid
        parts["near the stroke ends (|x| > 0.85 A)"] += float(r[near] @ r[near])
        parts["mid-stroke (|x| < 0.3 A)"] += float(r[mid] @ r[mid])
        parts["between mid-stroke and the ends"] += float(r[between] @ r[between])
    per_test.sort(key=lambda z: -z[0])
    top = per_test[:3]
    share = sum(e for e, _ in top) / max(tot, 1e-300)
    q = max(quad, key=quad.get)
    p = max(parts, key=parts.get)
    text = (f"held-out NRMSE {100 * holdout:.1f} % (in-sample {100 * fit.metrics['nrmse']:.1f} %, "
            f"residual lag-1 autocorrelation {rho:.2f}) is left that no catalogue effect "
            f"explains: {100 * share:.0f} % of the residual is in "
            + ", ".join(ft.name for _, ft in top)
            + f"; by part of the cycle most {p} ({100 * parts[p] / max(tot, 1e-300):.0f} %); "
            f"in the F-v plane most in {q} ({100 * quad[q] / max(tot, 1e-300):.0f} %)")
    sc = test_scales(fit)
    if sc:
        # on the final model (a valve the base model lacked also moves the scale per test)
        text += "; " + sc["text"]
    if hyst:
        n, side, g, _ = max(hyst, key=lambda z: abs(z[2]))
        text += (f"; the loop's two branches part at equal speed in {side} ({g:+.0f} N in "
                 f"{n}, beyond the model's): F-v hysteresis that no element of the model "
                 "produces (" + (
                     "a breakaway: static friction above the sliding level right after the "
                     "reversal, or the rig ringing after the stick-slip; the catalogue has "
                     "neither" if friction_levels(fit.values) and g < 0 else
                     "of the catalogue's " + ", ".join(HYSTERESIS_EFFECTS) + ", none that "
                     "applies took it up: see 'rejected' and 'scores'") + ")")
    return text


def describe_residual(fit: FitResult) -> list[dict]:
    """Plain-language findings about where the fitted model departs from the measurement."""
    out = []
    rows = []
    for ft, s, pt in zip(fit.tests, fit.sims, fit.per_test):
        m = ft.mask
        r = s[m] + fit.offsets.get(ft.name, 0.0) - ft.force[m]
        x = ft.x[m]
        v = ft.dxdt()[m]
        peak = float(np.max(np.abs(ft.force[m])))
        half = 0.5 / ft.frequency
        tsr = time_since_reversal(ft.t[m], v)
        parts = {
            "just after a reversal": tsr < 0.15 * half,
            "mid-stroke": np.abs(x - x.mean()) < 0.3 * ft.amplitude,
            "near the stroke ends": np.abs(x - x.mean()) > 0.85 * ft.amplitude,
            "late in the stroke": tsr > 0.6 * half,
        }
        worst = max(parts, key=lambda k: np.sqrt(np.mean(r[parts[k]] ** 2)) if parts[k].any()
                    else 0)
        rms = float(np.sqrt(np.mean(r ** 2)))
        rows.append((ft, pt, rms, peak, worst, float(np.sqrt(np.mean(r[parts[worst]] ** 2)))))
    rows.sort(key=lambda z: -z[1]["nrmse"])
    overall = fit.metrics["nrmse"]
    bad = [z for z in rows if z[1]["nrmse"] > max(0.5 * overall, 0.02)]
    for ft, pt, rms, peak, worst, wrms in (bad or rows[:1])[:5]:
        out.append({
            "text": (f"{ft.name} (A = {ft.amplitude * 1e3:.3g} mm, f = {ft.frequency:.3g} Hz): "
                     f"the simulated force is off by {rms:.0f} N RMS ({100 * rms / peak:.1f} % "
                     f"of the peak force), most {worst} ({wrms:.0f} N RMS there)"),
            "tests": [ft.name], "magnitude_n": rms, "percent_of_peak": 100 * rms / peak,
            "where": worst})
    out += temperature_trends(fit)
    out += degeneracy_findings(fit)
    out += base_law_questions(fit)
    hyst = loop_parting(fit)
    if hyst:
        by_side: dict[str, list] = {}
        for z in hyst:
            by_side.setdefault(z[1], []).append(z)
        for side, zs in by_side.items():
            n, _, g, peak = max(zs, key=lambda z: abs(z[2]))
            out.append({
                "text": (f"the loop's two branches part at equal speed in {side} beyond the "
                         f"model's ({g:+.0f} N, {100 * abs(g) / peak:.0f} % of the peak force, "
                         f"in {n}; {len(zs)} test(s)): F-v hysteresis, which "
                         + ", ".join(HYSTERESIS_EFFECTS) + " produce; a valve lag is tried "
                         "whatever its score (its probes are far from linear in tau_lag), "
                         "the others as their scores rank them"),
                "tests": [z[0] for z in zs], "magnitude_n": abs(g), "where": f"F-v, {side}",
                "hysteresis": {"side": side, "gap_n": g, "tests": [z[0] for z in zs]}})
    shape = law_shape_evidence(fit) if not law_degeneracy(fit) else None
    if shape:
        out.append({"text": shape["reason"] + ": the law's shape is questioned; a digressive "
                    "law (law_shape) is tried in its place",
                    "tests": [], "magnitude_n": 0.0, "where": "law shape", "law_shape": shape})
    # the run as a whole: is the residual worse late in the run?
    if len(rows) >= 4:
        order = sorted(rows, key=lambda z: z[0].test.start_s)
        early = np.mean([z[1]["nrmse"] for z in order[: len(order) // 2]])
        late = np.mean([z[1]["nrmse"] for z in order[len(order) // 2:]])
        if late > 2 * early and late > 0.02:
            out.append({"text": f"the residual grows late in the run (NRMSE {100 * early:.1f} % "
                                f"in the first half of the tests, {100 * late:.1f} % in the second)",
                        "tests": [z[0].name for z in order[len(order) // 2:]],
                        "magnitude_n": float(np.mean([z[2] for z in order[len(order) // 2:]])),
                        "where": "late in the run"})
    return out


def cycle_energies(ft, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Loop work of every whole evaluated cycle (J) and the cycle's mean temperature (K)."""
    if ft.temperature is None:
        return np.zeros(0), np.zeros(0)
    W, T = [], []
    for sel in whole_cycles(ft, closed=True):
        x, f = ft.x[sel], force[sel]
        W.append(float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x))))
        T.append(float(np.mean(ft.temperature[sel])))
    return np.array(W), np.array(T)


def temperature_trends(fit: FitResult, everything: bool = False) -> list[dict]:
    """Tests whose measured loop work drifts with the temperature channel while the fitted
    model's does not: the signature of thermal fade, stated in %/K.  With ``everything``, also
    the tests whose temperature changed by more than 5 K without such a drift (said so)."""
    out = []
    for ft, s in zip(fit.tests, fit.sims):
        Wm, T = cycle_energies(ft, ft.force)
        Ws, _ = cycle_energies(ft, s)
        if len(T) < 6 or np.ptp(T) < 5.0 or np.any(Ws <= 0):
            continue
        ratio = Wm / Ws
        slope, icpt = np.polyfit(T, ratio, 1)
        corr = float(np.corrcoef(T, ratio)[0, 1])
        rel = slope / float(np.mean(ratio))
        change = rel * float(np.ptp(T))
        if abs(change) > 0.01 and abs(corr) > 0.6:
            out.append({
                "text": (f"{ft.name}: the measured energy per cycle {'falls' if rel < 0 else 'rises'}"
                         f" by {100 * abs(rel):.2f} % per kelvin of the temperature channel "
                         f"({T.min() - 273.15:.1f} -> {T.max() - 273.15:.1f} degC, "
                         f"{100 * change:+.1f} % relative to the model, correlation {corr:.2f}), "
                         "which the model, blind to temperature, does not follow"),
                "tests": [ft.name], "magnitude_n": float(abs(change) * ft.rms),
                "where": "against temperature", "percent_per_k": 100 * rel,
                "temperature_range_c": [float(T.min() - 273.15), float(T.max() - 273.15)],
                "correlation": corr, "fade": True})
        elif everything:
            out.append({
                "text": (f"{ft.name}: the temperature channel changed by {np.ptp(T):.1f} K "
                         f"({T.min() - 273.15:.1f} -> {T.max() - 273.15:.1f} degC) but the "
                         f"energy per cycle followed it by only {100 * change:+.1f} % "
                         f"({100 * rel:+.3f} %/K, correlation {corr:.2f}): no thermal fade shows"),
                "tests": [ft.name], "magnitude_n": float(abs(change) * ft.rms),
                "where": "against temperature", "percent_per_k": 100 * rel,
                "temperature_range_c": [float(T.min() - 273.15), float(T.max() - 273.15)],
                "correlation": corr, "fade": False})
    return out


# ---------------------------------------------------------------------------------------------
PRESSURE_UNITS = {"psi": 6894.757, "bar": 1e5, "kpa": 1e3, "mpa": 1e6}


def gas_pressure_of(name: str) -> float | None:
    """A gas pressure written in a file or test name (``..._150psi``, ``20bar``), in Pa."""
    import re
    from pathlib import Path as _P

    m = re.findall(r"(?<![a-z])(\d+(?:[.,]\d+)?)\s*(psi|bar|kpa|mpa)(?![a-z])",
                   _P(name).stem.lower())
    if len(m) != 1:
        return None
    value, unit = m[0]
    return float(value.replace(",", ".")) * PRESSURE_UNITS[unit]


def static_forces(fit: FitResult) -> dict:
    """The static (mean) force of every test that the damper model does not explain: the
    profiled per-test offset.  It is the gas force p A_rod plus any load-cell zero error, and
    one test cannot tell the two apart.  When the tests' names carry different gas pressures,
    a line through static force against pressure separates them: the slope is -A_rod (the gas
    pushes the rod out, a compressive force), the intercept the zero error."""
    rows = []
    for ft in fit.tests:
        p = gas_pressure_of(ft.source or ft.name) or gas_pressure_of(ft.name)
        rows.append({"test": ft.name, "source": ft.source,
                     "static_force_n": float(fit.offsets.get(ft.name, 0.0)),
                     "stderr_n": fit.offset_stderr.get(ft.name),
                     "gas_pressure_pa": p})
    out = {"tests": rows, "gas_fit": None}
    withp = [r for r in rows if r["gas_pressure_pa"] is not None]
    pressures = sorted({r["gas_pressure_pa"] for r in withp})
    if len(pressures) >= 2:
        pp = np.array([r["gas_pressure_pa"] for r in withp])
        ff = np.array([r["static_force_n"] for r in withp])
        A = np.column_stack([pp, np.ones_like(pp)])
        coef, *_ = np.linalg.lstsq(A, ff, rcond=None)
        slope, zero = map(float, coef)
        res = ff - A @ coef
        dof = len(ff) - 2
        se = [None, None]
        if dof > 0:
            cov = np.linalg.inv(A.T @ A) * float(res @ res) / dof
            se = [float(np.sqrt(cov[0, 0])), float(np.sqrt(cov[1, 1]))]
        area = -slope
        corr = float(np.corrcoef(pp, ff)[0, 1]) if np.ptp(ff) > 0 else 0.0
        out["gas_fit"] = {
            "slope_n_per_pa": slope, "slope_stderr": se[0], "zero_error_n": zero,
            "zero_error_stderr": se[1], "area_m2": area,
            "rod_diameter_mm": float(2e3 * np.sqrt(area / np.pi)) if area > 0 else None,
            "correlation": corr, "pressures_pa": pressures}
        grows = area > 0 and corr < -0.8
        out["text"] = (
            (f"the static force grows with the gas pressure in the names "
             f"({', '.join(f'{p / 6894.757:.0f} psi' for p in pressures)}): "
             f"{slope * 6894.757:+.3f} N per psi, as from a rod of "
             f"{out['gas_fit']['rod_diameter_mm']:.1f} mm "
             f"diameter (A = {area * 1e6:.1f} mm^2) pushed out by the gas; the line's intercept "
             f"{zero:+.1f} N is the load-cell zero error (correlation {corr:.2f})")
            if grows else
            (f"the static force does not follow the gas pressure in the names (slope "
             f"{slope * 6894.757:+.3f} N per psi, correlation {corr:.2f}): the gas force is "
             "hidden by other offsets (load-cell zero drift between runs)"))
    elif rows and all(r["stderr_n"] and abs(r["static_force_n"]) <= 3.0 * r["stderr_n"]
                      for r in rows):
        big = max(abs(r["static_force_n"]) for r in rows)
        out["text"] = (f"no static force beyond its uncertainty (at most {big:.2g} N, within "
                       "three standard errors in every test): no gas force and no load-cell "
                       "zero error to speak of")
    else:
        f = ", ".join(f"{r['test']}: {r['static_force_n']:+.1f} N" for r in rows[:6])
        out["text"] = (f"static force not explained by the damper model ({f}"
                       f"{', ...' if len(rows) > 6 else ''}): it is the gas force p A_rod plus "
                       "any load-cell zero error, which one gas pressure cannot separate; run the "
                       "same test at two gas pressures (or zero the load cell with the damper "
                       "unloaded) to split them")
    return out


# ---------------------------------------------------------------------------------------------
def _parts(fitter: Fitter, values: dict) -> list[np.ndarray]:
    _, parts, _ = fitter.residual_parts(values)
    return [p * ft.weight for p, ft in zip(parts, fitter.tests)]


def base_jacobian(fitter: Fitter, values: dict, names: list[str], r: np.ndarray) -> np.ndarray:
    """Columns d r / d log(p) of the (offset-profiled, weighted) residual for the fitted
    parameters, by forward differences: the directions the base model can already move in."""
    cols = []
    for n in names:
        v = values[n]
        h = 1e-4 * abs(v) if v != 0 else 1e-8
        try:
            rp = np.concatenate(_parts(fitter, {**values, n: v + h}))
        except models.ModelError:
            continue
        cols.append((rp - r) / h * (abs(v) if v != 0 else 1.0))
    return np.column_stack(cols) if cols else np.zeros((len(r), 0))


def delay_guesses(fit: FitResult) -> list[float]:
    """Channel delays the data suggest: the joint cross-correlation lag of the measured force
    against the model's, and the median of the per-test lags (see
    :func:`fitting.sanity.delay_from_xcorr`); lags under 0.2 ms are left to the usual start."""
    xc = delay_from_xcorr(fit)
    per = sorted(xc["per_test"].values())
    out = []
    for d in (xc["joint_s"], float(np.median(per)) if per else 0.0):
        if d > 2e-4 and all(abs(d - o) > 0.1 * o for o in out):
            out.append(float(d))
    return out


def score_effects(camp_tests, fit: FitResult, cands: list[Effect],
                  held: dict | None = None, extra_probes: dict | None = None) -> list[dict]:
    """Score test (Lagrange multiplier form) of every candidate effect against the residual of
    ``fit``: the probe's change of the residual, projected off the directions the base model's
    own parameters span (what a refit of the base could absorb anyway), and the share of the
    residual that the best positive multiple of that projection removes."""
    base_vals = dict(fit.values)
    with Fitter(fit.model, camp_tests, threads=2, h_max=fit.h_max) as f0:
        r = np.concatenate(_parts(f0, base_vals))
        names = [p.name for p in fit.model.params
                 if p.vary and p.name in base_vals and p.name not in (held or {})]
        J = base_jacobian(f0, base_vals, names, r)
    rr = float(r @ r)
    scores = []
    for eff in cands:
        probes = eff.probes(base_vals) + list((extra_probes or {}).get(eff.name, []))
        if not probes:
            # no small setting of it means "almost absent" (a law in place of another):
            # tried only when the description names it
            scores.append({"effect": eff.name, "score": 0.0, "probe": None})
            continue
        model = eff.extend(fit.model)
        fitter = Fitter(model, camp_tests, threads=2, h_max=fit.h_max)
        best = (0.0, None)
        # the base values the extended model still has (an element may replace another)
        null = {k: v for k, v in {**model.defaults(), **base_vals}.items() if k in model.params}
        for name in eff.params:  # effect switched off
            if name in ("force_ratio", "position_bypass_force_ratio"):
                null[name] = 1.0
            elif name in ("f_c", "mass", "delay", "kappa", "play", "k_gas", "f_gas"):
                null[name] = 0.0
        if eff.name == "stiffness_asymmetry":
            null["k_t"] = null["k_c"] = base_vals.get("k_s", 10e6)
        if eff.name == "friction_asymmetry":
            null["f_c_rebound"] = null["f_c_compression"] = base_vals.get("f_c", 0.0)
        try:
            r0 = np.concatenate(_parts(fitter, {**null, **eff.fixed}))
            for probe in probes:
                vals = {**null, **probe, **eff.fixed}
                if "force_ratio" in probe and "position_bypass_force_ratio" in model.params:
                    vals["position_bypass_force_ratio"] = vals.pop("force_ratio")
                d = np.concatenate(_parts(fitter, vals)) - r0
                if J.shape[1]:
                    d = d - J @ np.linalg.lstsq(J, d, rcond=None)[0]
                dd = float(d @ d)
                if dd <= 0:
                    continue
                a = -float(d @ r0) / dd  # residual becomes r0 + a d
                if a <= 0:
                    continue
                expl = (a * a * dd) / rr
                if expl > best[0]:
                    best = (min(expl, 1.0), probe)
        except models.ModelError:
            pass
        finally:
            fitter.close()
        scores.append({"effect": eff.name, "score": best[0], "probe": best[1]})
    scores.sort(key=lambda s: -s["score"])
    return scores


def folds_of(tests, k: int) -> list[list[int]]:
    """K folds over the tests, round-robin in order of frequency (each fold spans the range)."""
    order = sorted(range(len(tests)), key=lambda i: (tests[i].nominal.frequency,
                                                       tests[i].nominal.amplitude))
    k = max(2, min(k, len(tests)))
    return [order[i::k] for i in range(k)]


def cycle_blocks(test, k: int, min_per_block: int = 2) -> list:
    """A test cut into k contiguous blocks of whole evaluated cycles, each a copy of the test
    whose evaluated window is that block (the simulation still runs from the test's start, so
    the state entering each block is right).  Used for held-out data when a campaign has too
    few tests to leave tests out: the held-out block is later in the run than the training
    blocks, so effects that drift (heating) must extrapolate, not interpolate."""
    import dataclasses

    f = test.nominal.frequency
    a, b = test.evaluated if test.evaluated else (float(test.t[0]), float(test.t[-1]))
    ncyc = int(round((b - a) * f))  # the window runs from reversal to reversal
    if ncyc < min_per_block * k:
        return []
    edges = [a + round(i * ncyc / k) / f for i in range(k)] + [b]
    return [dataclasses.replace(test, name=f"{test.name}[cycles {round((edges[i] - a) * f) + 1}-"
                                f"{round((edges[i + 1] - a) * f)}]",
                                evaluated=(edges[i], edges[i + 1]))
            for i in range(k)]


def holdout_splits(camp: Campaign, k: int = 3) -> tuple[list[tuple[Campaign, Campaign]], str]:
    """(train, held-out) campaigns: K folds over the tests when there are at least K tests,
    otherwise K contiguous blocks of cycles within each test; and a sentence saying which."""
    if len(camp.tests) >= max(3, k):
        out = []
        for fold in folds_of(camp.tests, k):
            out.append((Campaign([t for i, t in enumerate(camp.tests) if i not in fold]),
                        Campaign([camp.tests[i] for i in fold])))
        return out, f"{k}-fold over the {len(camp.tests)} tests (whole tests held out)"
    # as many blocks as the shortest test allows (k, or down to 2 blocks of one cycle)
    ncyc = [int(round((t.evaluated[1] - t.evaluated[0]) * t.nominal.frequency))
            if t.evaluated else 0 for t in camp.tests if t.nominal is not None]
    k = max(2, min(k, min(ncyc) // 2 if ncyc and min(ncyc) >= 2 * k else min(ncyc or [0])))
    blocks = [cycle_blocks(t, k, min_per_block=1) for t in camp.tests if t.nominal is not None]
    if not blocks or any(not b for b in blocks):
        raise DiagnosisError(f"{len(camp.tests)} test(s) with fewer than 2 evaluated cycles "
                             "each: too little data to hold any out (give more tests or longer "
                             "tests)")
    out = []
    for i in range(k):
        out.append((Campaign([b for bl in blocks for j, b in enumerate(bl) if j != i]),
                    Campaign([bl[i] for bl in blocks])))
    return out, (f"{k} contiguous blocks of cycles within each of the {len(camp.tests)} test(s) "
                 "(too few tests to hold whole tests out)")


class DiagnosisError(ValueError):
    """The campaign cannot be diagnosed (a user error: too little data)."""


def _unseen_valves(model, train: Campaign, start: dict | None, fixed: dict | None):
    """``fixed`` plus the valve parameters that the training tests of a fold cannot see, held
    where the full fit left them: a position by-pass whose x_h lies beyond every training
    stroke, an FSD by-pass whose t_open is longer than every training half cycle (the fold
    without the one test that opens the valve would move them anywhere: x_h ran to 1 m and the
    held-out 45 mm stroke was predicted at 16.5 %)."""
    if not start:
        return fixed
    out = dict(fixed or {})
    m = models.get_model(model)
    tests = [t for t in train.tests if t.nominal is not None]
    if not tests:
        return fixed
    ratio = model_ratio_name
    if "x_h" in start and "x_h" in m.params and \
            max(t.nominal.amplitude for t in tests) < start["x_h"]:
        out.setdefault("x_h", start["x_h"])
        r = ratio(m, "position_bypass")
        if r in start:
            out.setdefault(r, start[r])
    if "t_open" in start and "t_open" in m.params and \
            max(0.5 / t.nominal.frequency for t in tests) < start["t_open"]:
        out.setdefault("t_open", start["t_open"])
        r = ratio(m, "fsd_bypass")
        if r in start:
            out.setdefault(r, start[r])
    return out or None


def holdout_nrmse(camp: Campaign, model, start: dict, k: int = 3,
                  fixed: dict | None = None) -> tuple[float, dict[str, float]]:
    """Fit on all folds but one, predict the held-out tests (their own offset profiled); the
    RMS over tests of the held-out NRMSE, and the per-test values."""
    per = {}
    fixed = dict(fixed or {})
    if start:
        # a knee beyond the fastest test of the whole campaign is not measured, nor is the
        # slope above it: held where the full fit left them, or a fold without the fastest
        # test brings the knee down into the speeds it then has to predict, with any slope
        v_top = max((t.nominal.velocity for t in camp.tests if t.nominal is not None),
                    default=0.0)
        m = models.get_model(model)
        for side in ("rebound", "compression"):
            vk, c2 = f"v_knee_{side}", f"c2_{side}"
            if vk in start and c2 in start and vk in m.params and start[vk] > v_top:
                fixed.setdefault(vk, start[vk])
                fixed.setdefault(c2, start[c2])
    fixed = fixed or None
    for train, held in holdout_splits(camp, k)[0]:
        res = identify(train, model, start=start, fixed=_unseen_valves(model, train, start, fixed),
                       progress=False)
        hts = prepare(held)
        with Fitter(res.model, hts, threads=2, h_max=res.h_max) as f:
            sims, parts, offs = f.residual_parts(res.values)
        for ft, p in zip(hts, parts):
            per[ft.name] = float(np.sqrt(np.mean(p ** 2)) / ft.rms)
    return float(np.sqrt(np.mean([v ** 2 for v in per.values()]))), per


def _screen(camp: Campaign, fit: FitResult, m2, eff: Effect, starts: list[dict],
            fixed: dict) -> FitResult | None:
    """The effect's own parameters fitted with everything else held at ``fit``'s values (a
    one- or two-parameter fit: a fraction of a full refit's cost)."""
    hold = {**{k: v for k, v in fit.values.items() if k in m2.params and k not in eff.params},
            **fixed}
    best = _best_fit(camp, m2, starts, hold)
    return best


START_SPREAD = 1.5  # starts whose first cost is within this of the best start's are fitted


def rank_starts(tests, model, starts, fixed) -> list[dict]:
    """The starts whose residual, before any fitting, is within START_SPREAD of the best
    start's, best first (one simulation each, against a full fit each: a start far worse than
    another from the outset ends in its own valley or in the other's)."""
    if len(starts) < 2:
        return list(starts)
    f = Fitter(model, tests, fixed={k: v for k, v in (fixed or {}).items() if k in model.params},
               threads=2)
    try:
        costs = []
        for st in starts:
            r = f.residual(f.make_params(st))
            costs.append(float(r @ r))
    finally:
        f.close()
    order = sorted(range(len(starts)), key=lambda i: costs[i])
    c0 = costs[order[0]]
    return [starts[i] for i in order if costs[i] <= START_SPREAD * c0]


def _best_fit(camp, model, starts, fixed, best: FitResult | None = None,
              tests=None) -> FitResult | None:
    """The fit of lowest cost from several starts (a start the model refuses is skipped);
    ``best`` is kept unless a start beats it.  With ``tests`` (the prepared campaign) only the
    starts :func:`rank_starts` keeps are fitted."""
    if tests is not None:
        try:
            starts = rank_starts(tests, model, starts, fixed)
        except models.ModelError:
            pass
    for st in starts:
        try:
            r = identify(camp, model, start=st, fixed=fixed or None, progress=False)
        except models.ModelError:
            continue
        if best is None or r.metrics["cost"] < best.metrics["cost"] * (1.0 - 1e-9):
            best = r
    return best


def _rejection(eff: Effect, reason: str, step: int, res: FitResult | None, ho_before: float,
               ho_after: float | None, what: str, in_sample_gain: float | None = None) -> dict:
    """A named cause tried and not accepted, with its measured gain (held-out, or in-sample
    when the held-out fits were spared: then ``holdout_nrmse_after`` is None)."""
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


def _fixed_for(model, *held: dict) -> dict:
    """The held parameter values that ``model`` has (a law replaced by another drops its
    own)."""
    out = {}
    for h in held:
        out.update({k: v for k, v in h.items() if k in model.params})
    return out


def _evidence(eff: Effect, fit: FitResult, before: float, after: float, ho_b: float,
              ho_a: float) -> str:
    vals = ", ".join(f"{p} = {fit.values[p]:.4g} {fit.model.params[p].unit}"
                     for p in eff.params if p in fit.values and p not in eff.fixed)
    return (f"{eff.physics} ({vals}) removes the residual signature '{eff.signature}': NRMSE "
            f"{100 * before:.2f} -> {100 * after:.2f} % in-sample, {100 * ho_b:.2f} -> "
            f"{100 * ho_a:.2f} % on held-out tests")


def control_groups(camp: Campaign):
    """The operating points of a campaign whose tests all carry a control input (a coil
    current, a command voltage) at two levels or more, else None."""
    if not camp.tests or any(getattr(t, "control", None) is None for t in camp.tests):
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
    (:func:`fitting.control.fit_by_control`: a table, a low-order law and a plot)."""
    from dampfit.fitting.control import fit_by_control

    quantity, pts = groups
    most = max(len(g) for _, g in pts)
    cands = [(u, g) for u, g in pts if len(g) == most]
    u_ref, ref = cands[len(cands) // 2]
    d = diagnose(Campaign(list(ref)), by_control=False, **kw)
    m = d.final_fit.model
    fixed = {k: v for k, v in (d.final_fit.fixed or {}).items() if k in m.params}
    cf = fit_by_control(camp, model=m, order=min(2, len(pts) - 1), fixed=fixed or None)
    d.control = cf
    d.control_reference = {"input": u_ref, "unit": cf.unit, "quantity": quantity,
                           "tests": len(ref), "operating_points": len(pts)}
    d.warnings.append(f"a device with a control input ({quantity}, {len(pts)} operating "
                      f"points): the effects were searched at {u_ref:.4g} {cf.unit} "
                      f"({len(ref)} tests); the final model {m.name} is fitted at every "
                      "operating point (see 'control')")
    d.warnings.extend(cf.warnings)
    return d


def diagnose(camp: Campaign, base: str = "maxwell", max_effects: int = 3, folds: int = 3,
             accuracy: float = ACCURACY, refit_top: int = 3, progress: bool = True,
             time_budget: float | None = None, by_control: bool = True) -> Diagnosis:
    """Diagnose ``camp`` against the ``base`` model (see the module docstring).
    ``time_budget`` [s]: stop cleanly once it is spent, saying which candidates were not
    tried (the findings so far stand; the final model is the last accepted one).  A campaign
    at two or more levels of a control input goes to :func:`diagnose_by_control`."""
    if by_control:
        groups = control_groups(camp)
        if groups:
            return diagnose_by_control(camp, groups, base=base, max_effects=max_effects,
                                       folds=folds, accuracy=accuracy, refit_top=refit_top,
                                       progress=progress, time_budget=time_budget)
    t0 = time.perf_counter()
    prog = Progress("diagnosing") if progress else None
    model = models.get_model(base)
    tests = prepare(camp)
    fit = identify(camp, model, progress=False)
    base_fit = fit
    holdout_scheme = holdout_splits(camp, folds)[1]
    ho_base, _ = holdout_nrmse(camp, model, None, folds)
    elastic = elastic_summary(camp)
    if elastic is not None:
        # nothing dissipates: a damper model can only lock its dashpot, and friction or a
        # steep law would "explain" the lock.  No damper effect is looked for; the final model
        # is what the device is, a spring (with the damping it does not show at its floor)
        spring = models.get_model(ELASTIC_MODEL)
        sfit = identify(camp, spring, progress=False)
        ho_s, _ = holdout_nrmse(camp, spring, None, folds)
        if prog:
            prog.done()
        d = Diagnosis(base, base_fit, ho_base, [], [], sfit, ho_s, [], None,
                      list(sfit.warnings), time.perf_counter() - t0,
                      [{"step": 0, "stopped": f"an elastic element: no damper effect is "
                                              f"diagnosed; fitted as {ELASTIC_MODEL}"}],
                      holdout_scheme)
        d.device = elastic + (f"; as a spring: k = {sfit.values['k_gas'] / 1e6:.4g} MN/m, "
                              f"c = {sfit.values['c']:.3g} N s/m, NRMSE "
                              f"{100 * sfit.metrics['nrmse']:.2f} %")
        return d
    wrong = describe_residual(fit)
    current_ho = ho_base
    findings: list[Finding] = []
    rejected: list[dict] = []
    all_scores = []
    history = []
    warnings = list(fit.warnings)
    step = 0
    held: dict = {}  # parameters the accepted effects hold fixed (gas preload: see effects)
    accepted: list[dict] = []  # the accepted effects in order: effect, what it holds, its fit
    tried_named: set[str] = set()
    screened_out: dict[str, tuple] = {}  # name -> (screen fit, note, gain, step)

    def over_budget() -> bool:
        return time_budget is not None and time.perf_counter() - t0 > time_budget

    named: dict = {}

    def add_finding(eff, r2, ho, fit, before_ho, s, extra="", alts=(), caveats=(),
                    gain_extra=None):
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
                                   t.nominal.frequency, 2) for t in camp.tests}) < 3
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
        findings.append(Finding(
            effect=eff.name, params=params, alternatives=alts,
            gain={"nrmse_before": fit.metrics["nrmse"], "nrmse_after": r2.metrics["nrmse"],
                  "holdout_nrmse_before": before_ho, "holdout_nrmse_after": ho,
                  **(gain_extra or {})},
            evidence=_evidence(eff, r2, fit.metrics["nrmse"], r2.metrics["nrmse"],
                               before_ho, ho) + (
                f"; named by the residual description: {named[eff.name]['reason']}"
                if eff.name in named else "") + extra,
            score=s["score"], caveats=caveats))
        warnings.extend(f"{eff.name}: {c}" for c in caveats)

    not_tried: list[str] = []
    while len(findings) < max_effects:
        if current_ho < accuracy:
            # within the bench's force accuracy: a further effect would fit the load cell
            history.append({"step": step + 1, "stopped": f"held-out NRMSE {100 * current_ho:.2f} "
                            f"% is below the stated force accuracy {100 * accuracy:.2f} %"})
            break
        step += 1
        cands = candidates(fit.model)
        if friction_device(fit):
            # the dashpot law carries next to nothing: effects that act by scaling it (valves,
            # oil temperature) could only re-inflate it; not this device's physics
            gone = [e.name for e in cands if e.name in LAW_SCALING]
            cands = [e for e in cands if e.name not in LAW_SCALING]
            if gone:
                history.append({"step": step + 1, "not_candidates": gone, "why": (
                    "a friction device: the dashpot law carries under 10 % of the friction, "
                    "and these effects act by scaling it")})
        cands = [e for e in cands if e.name not in screened_out]
        cand_names = {e.name for e in cands}
        scores = score_effects(tests, fit, cands, held,
                               extra_probes={"channel_delay": [{"delay": d}
                                                               for d in delay_guesses(fit)]})
        all_scores.append({"step": step, "scores": scores})
        # causes the residual description names are refitted whatever their score
        raw_named = named_effects(fit, describe_residual(fit) if step > 1 else wrong)
        named = {k: v for k, v in raw_named.items() if k in cand_names and k not in tried_named}
        # a cause named now that an earlier step screened out: rejected with that measurement
        for k, v in raw_named.items():
            if k in screened_out and k not in {r["effect"] for r in rejected}:
                scr, note, gain, at = screened_out[k]
                rejected.append(_rejection(EFFECTS[k], v["reason"], step, scr, current_ho, None,
                                           f"screened at step {at}: {note}",
                                           in_sample_gain=gain))
        screened: dict[str, FitResult] = {}

        def passes(name: str) -> bool:
            """A screened effect (see Effect.screen) passes when its own parameters, the
            model held, gain half of what an effect must; otherwise said and dropped."""
            eff = EFFECTS[name]
            if not eff.screen:
                return True
            m2 = eff.extend(fit.model)
            fx = _fixed_for(m2, held, eff.fixed)
            st = [{k: v for k, v in {**fit.values, **x}.items() if k in m2.params}
                  for x in eff.start(fit.values)]
            scr = _screen(camp, fit, m2, eff, st[:1], fx)
            gain = 0.0 if scr is None else 1.0 - scr.metrics["nrmse"] / fit.metrics["nrmse"]
            if gain >= 0.5 * MIN_HOLDOUT_GAIN:
                screened[name] = scr
                return True
            note = (f"{name} alone (the model held) moves the in-sample NRMSE by "
                    f"{100 * gain:+.1f} %, under half the {100 * MIN_HOLDOUT_GAIN:.0f} % an "
                    "effect must gain: not refitted in full")
            history.append({"step": step, "screened_out": name, "why": note})
            screened_out[name] = (scr, note, gain, step)  # not screened again later
            if name in named:
                rejected.append(_rejection(eff, named[name]["reason"], step, scr, current_ho,
                                           None, note, in_sample_gain=gain))
            return False

        top = []
        for s in scores:
            if s["score"] < MIN_SCORE or len(top) >= refit_top:
                break
            if passes(s["effect"]):
                top.append(s)
        # a clear leader (three times the runner-up's score) is refitted alone
        if len(top) > 1 and top[0]["score"] > 3.0 * top[1]["score"]:
            top = top[:1]
        score_of = {s["effect"]: s for s in scores}
        for k in list(named):
            if k not in {s["effect"] for s in top} and k not in screened_out and passes(k):
                top.append(score_of.get(k, {"effect": k, "score": 0.0, "probe": None}))
        if prog:
            prog.update(step, None)
        if not top:
            break
        trials = []
        for i, s in enumerate(top):
            if over_budget():
                not_tried += [z["effect"] for z in top[i:]]
                break
            eff = named.get(s["effect"], {}).get("effect") or EFFECTS[s["effect"]]
            m2 = eff.extend(fit.model)
            if {"t_open", "x_h"} & set(eff.params):
                starts = [None]  # identify() stages valve fits over its own threshold grid
            else:
                extra = named.get(eff.name, {}).get("starts", [])
                if eff.name == "channel_delay":
                    # a delay of any length the data show: from the cross-correlation of the
                    # measured force with the model's (per test and joint)
                    extra = extra + [{"delay": d} for d in delay_guesses(fit)]
                if eff.name == "backlash":
                    # free play of any size: from the smallest stroke too (a linkage's play
                    # is millimetres, a joint's a tenth of one)
                    a_min = min(ft.amplitude for ft in tests)
                    extra = extra + [{"play": 0.1 * a_min}]
                starts = [{k: v for k, v in {**fit.values, **st}.items() if k in m2.params}
                          for st in extra + eff.start(fit.values)]
            fx = _fixed_for(m2, held, eff.fixed, named.get(eff.name, {}).get("fixed", {}))
            if eff.name in screened:  # from where its screen ended
                scr = screened[eff.name]
                starts = [dict(st, **{p: scr.values[p] for p in eff.params}) for st in starts[:1]]
            best = _best_fit(camp, m2, starts[:3], fx, tests=tests)
            if best is not None:
                why = implausible(eff.name, best.values, best.stderr, best,
                                  ref_offsets=fit.offsets)
                if why:
                    # a size the tests rule out: refused, whatever it gains
                    history.append({"step": step, "implausible": eff.name, "why": why})
                    rejected.append(_rejection(
                        eff, named.get(eff.name, {}).get("reason", "its score ranked it"),
                        step, best, current_ho, None, f"refused: {why}",
                        in_sample_gain=1.0 - best.metrics["nrmse"] / fit.metrics["nrmse"]))
                    continue
                trials.append((eff, best, s))
        if not trials:
            break
        trials.sort(key=lambda z: z[1].metrics["nrmse"])
        # held-out comparison for the best in-sample candidates, and for every named cause
        judged = []
        for j, (eff, r2, s) in enumerate(trials):
            if j >= 2 and eff.name not in named:
                continue
            if over_budget():
                not_tried.append(eff.name + " (held-out check)")
                continue
            nm = named.get(eff.name, {})
            in_gain = 1.0 - r2.metrics["nrmse"] / fit.metrics["nrmse"]
            if eff.name in named and not nm.get("replaces") and not nm.get("corroborate") \
                    and in_gain < 0.5 * MIN_HOLDOUT_GAIN:
                # a named cause that does not even gain in-sample what the held-out test asks
                # of it: its gain is said, the held-out fits are spared
                rejected.append(_rejection(
                    eff, nm["reason"], step, r2, current_ho, None,
                    f"in-sample NRMSE {100 * fit.metrics['nrmse']:.2f} -> "
                    f"{100 * r2.metrics['nrmse']:.2f} % ({100 * in_gain:+.1f} %), under half the "
                    f"{100 * MIN_HOLDOUT_GAIN:.0f} % an effect must gain on held-out data: not "
                    "accepted (held-out fits not run)", in_sample_gain=in_gain))
                continue
            if eff.name not in named and in_gain < 0.5 * MIN_HOLDOUT_GAIN:
                # it cannot gain on held-out tests what it does not gain on the fitted ones
                history.append({"step": step, "not_judged": eff.name, "in_sample_gain": in_gain})
                continue
            fx = _fixed_for(r2.model, held, eff.fixed, nm.get("fixed", {}))
            ho, _ = holdout_nrmse(camp, r2.model, dict(r2.values), folds, fx or None)
            judged.append((ho, eff, r2, s))
        # a replacement (friction for a law step) is tried again while the law stays a step:
        # another effect (free play) may be what it needed
        tried_named |= {k for k in named if not named[k].get("replaces")}
        if not judged:
            break
        # a replacement (a physical element in place of what the base law imitates) that
        # predicts as well is preferred to a further effect: it removes the unphysical shape;
        # an effect corroborated by an independent channel (its parameter as that channel
        # says, a positive held-out gain) is accepted below the usual gain
        def corroborated(z):
            c = named.get(z[1].name, {}).get("corroborate")
            if not c or 1.0 - z[0] / current_ho < 0.01:
                return False
            got = z[2].values.get(c[0])
            return got is not None and c[1] > 0 and 0.5 <= got / c[1] <= 2.0

        def linear_law_holdout(name):
            """Held-out NRMSE of the present model with the law's step held out of it (the
            law made linear there, as the replacement holds it) and no friction: the
            physical model the replacement's gain is measured against."""
            nm = named[name]
            if "ho_linear_law" not in nm:
                fx = _fixed_for(fit.model, held, nm.get("fixed", {}))
                st = {k: v for k, v in {**fit.values, **nm["starts"][0]}.items()
                      if k in fit.model.params}
                try:
                    r = identify(camp, fit.model, start=st, fixed=fx or None, progress=False)
                    nm["ho_linear_law"] = holdout_nrmse(camp, r.model, dict(r.values), folds,
                                                        fx or None)[0]
                except models.ModelError:
                    nm["ho_linear_law"] = None
            return nm["ho_linear_law"]

        def replace_ok(z):
            """A replacement (a physical element in place of the law's step) is accepted when
            it predicts within REPLACE_TOLERANCE of the step law and gains what any effect
            must over the law without the step: its measured gain."""
            if not named.get(z[1].name, {}).get("replaces") or \
                    z[0] > (1.0 + REPLACE_TOLERANCE) * current_ho:
                return False
            lin = linear_law_holdout(z[1].name)
            return lin is not None and 1.0 - z[0] / lin >= MIN_HOLDOUT_GAIN

        repl = [z for z in judged if replace_ok(z)]
        judged.sort(key=lambda z: z[0])
        regular = 1.0 - judged[0][0] / current_ho >= MIN_HOLDOUT_GAIN and \
            judged[0][1].name not in named
        special = repl + [z for z in judged if corroborated(z)]
        if repl or (special and not regular):
            # a replacement that passes comes first whatever else wins this step: it is the
            # base law read for what it is (the friction the step imitated), not an addition
            judged.remove(special[0])
            judged.insert(0, special[0])
        ho, eff, r2, s = judged[0]
        gain = 1.0 - ho / current_ho
        replacing = replace_ok(judged[0])
        corrob = corroborated(judged[0])
        # a corroborated cause beaten this step by a larger effect is tried again next step
        retry = {z[1].name for z in judged if corroborated(z) and z[1] is not eff}
        tried_named -= retry
        history.append({"step": step, "candidates": [
            {"effect": e.name, "nrmse": rr.metrics["nrmse"]} for e, rr, _ in trials],
            "holdout": {e.name: h for h, e, _, _ in judged}, "holdout_before": current_ho})
        accept = replacing or corrob or not (gain < MIN_HOLDOUT_GAIN or
                                             r2.metrics["nrmse"] > 0.98 * fit.metrics["nrmse"])
        # a replacement that fails alone may need the effect that wins this step: the law's
        # step imitated the friction *and* the corner a free play makes.  The physical element
        # is then judged together with the winner, against the winner on the law's step.
        pair = None
        if accept and not replacing:
            for z in judged:
                if z[1] is eff or not named.get(z[1].name, {}).get("replaces") or over_budget():
                    continue
                peff, pres = z[1], z[2]
                m3 = eff.extend(pres.model)
                fx3 = _fixed_for(m3, held, peff.fixed, named[peff.name].get("fixed", {}),
                                 eff.fixed)
                st3 = {k: v for k, v in {**r2.values, **pres.values}.items() if k in m3.params}
                try:
                    r3 = identify(camp, m3, start=st3, fixed=fx3, progress=False)
                    ho3, _ = holdout_nrmse(camp, r3.model, dict(r3.values), folds, fx3)
                except models.ModelError:
                    continue
                history[-1]["holdout"][f"{peff.name}+{eff.name}"] = ho3
                if ho3 <= (1.0 + REPLACE_TOLERANCE) * ho and ho3 < z[0] and \
                        (linear_law_holdout(peff.name) or 0.0) * (1.0 - MIN_HOLDOUT_GAIN) >= z[0]:
                    # beside the winner it predicts as the law's step does, and alone it gains
                    # over the law without the step
                    pair = (z, r3, ho3)
                break
        # a replacement accepted on its own is tried at once with a free play beside it: the
        # law's step (and the friction's transition velocity that replaces it) also rounds
        # the corner a play makes, so the play's gain is measured on the physical model, with
        # the transition restarted sharp
        companion = None
        if accept and replacing and not fit.model.has("backlash") and \
                "backlash" in cand_names and not over_budget():
            bl = EFFECTS["backlash"]
            m3 = bl.extend(r2.model)
            fx3 = _fixed_for(m3, held, eff.fixed, named[eff.name].get("fixed", {}))
            a_min = min(ft.amplitude for ft in tests)
            sts = [{k: v for k, v in {**r2.values, "play": pl, **ve}.items() if k in m3.params}
                   for pl in (0.1 * a_min, 0.5e-3) for ve in ({}, {"v_eps": 1e-3})]
            r3 = _best_fit(camp, m3, sts, fx3, tests=tests)
            if r3 is not None and not implausible("backlash", r3.values, r3.stderr, r3,
                                                  ref_offsets=r2.offsets):
                ho3, _ = holdout_nrmse(camp, r3.model, dict(r3.values), folds, fx3 or None)
                history[-1]["holdout"][f"{eff.name}+backlash"] = ho3
                if 1.0 - ho3 / ho >= COMPANION_GAIN:
                    companion = (bl, r3, ho3)
        paired = {pair[0][1].name} if pair else set()
        for h, e, rr, _ in judged:
            if e.name in named and not (accept and e is eff) and e.name not in retry \
                    and e.name not in paired:
                rejected.append(_rejection(
                    e, named[e.name]["reason"], step, rr, current_ho, h,
                    f"held-out NRMSE {100 * current_ho:.2f} -> {100 * h:.2f} % "
                    f"({100 * (1.0 - h / current_ho):+.1f} %), "
                    + ("not enough to accept it" if not (accept and e is eff) and
                       (1.0 - h / current_ho) < MIN_HOLDOUT_GAIN else
                       f"less than {eff.name}'s")))
        if not accept:
            break

        alts = [e.name for h, e, _, _ in judged[1:] if (1.0 - h / current_ho) > 0.8 * gain]
        alts += [e.name for e, rr, _ in trials[2:]
                 if rr.metrics["nrmse"] < r2.metrics["nrmse"] * 1.05 and e.name not in alts]
        alts = [a for a in alts if a != eff.name]  # (a named cause may be tried twice)
        if pair:
            (ho_p, peff, pres, ps), r3, ho3 = pair
            # the replacement first (it is the reading of the base law), its gain measured
            # against the law without the step; then the winner, its gain measured on top
            lin = named[peff.name]["ho_linear_law"]
            add_finding(peff, pres, ho_p, fit, lin, ps, extra=(
                f"; it replaces {named[peff.name]['replaces']} (the law made linear there): "
                f"held-out {100 * lin:.2f} % with the step held out of the law, "
                f"{100 * ho_p:.2f} % with it ({100 * current_ho:.2f} % on the law's step), "
                f"judged together with {eff.name}: with {eff.name} {100 * ho3:.2f} % against "
                f"{100 * ho:.2f} % for {eff.name} on the law's step"),
                gain_extra={"holdout_nrmse_step_law": current_ho})
            add_finding(eff, r3, ho3, pres, ho_p, s,
                        alts=[a for a in alts if a != peff.name])
            held.update(named[peff.name].get("fixed", {}))
            held.update(peff.fixed)
            accepted.append({"effect": eff, "fixed": dict(eff.fixed), "values": dict(r2.values)})
            accepted.append({"effect": peff, "fixed": {**named[peff.name].get("fixed", {}),
                                                       **peff.fixed}, "values": dict(r3.values),
                             "replaces": True})
            fit, current_ho = r3, ho3
        else:
            lin = named.get(eff.name, {}).get("ho_linear_law") if replacing else None
            add_finding(eff, r2, ho, fit, lin if replacing else current_ho, s, alts=alts, extra=(
                f"; it replaces {named[eff.name]['replaces']} (the law made linear there): "
                f"held-out {100 * lin:.2f} % with the step held out of the law, "
                f"{100 * ho:.2f} % with it ({100 * current_ho:.2f} % on the law's step)"
                if replacing else "") + (
                f"; corroborated by an independent channel ({named[eff.name]['corroborate'][0]}"
                f" = {r2.values[named[eff.name]['corroborate'][0]]:.4g} against "
                f"{named[eff.name]['corroborate'][1]:.4g} from it)" if corrob else ""),
                gain_extra={"holdout_nrmse_step_law": current_ho} if replacing else None)
            fit, current_ho = r2, ho
            held.update(named.get(eff.name, {}).get("fixed", {}))
            accepted.append({"effect": eff, "fixed": {**named.get(eff.name, {}).get("fixed", {}),
                                                      **eff.fixed}, "values": dict(r2.values),
                             "replaces": bool(replacing)})
            if companion:
                bl, r3, ho3 = companion
                add_finding(bl, r3, ho3, r2, ho, {"score": 0.0}, extra=(
                    f"; tried together with {eff.name} (the law's step also rounded the corner "
                    "a play makes)"))
                accepted.append({"effect": bl, "fixed": dict(bl.fixed),
                                 "values": dict(r3.values)})
                fit, current_ho = r3, ho3
        held.update(eff.fixed)  # an accepted effect's held parameters stay held
        # an earlier effect that stood in for this one (a friction for a delay or a play) goes
        # when it no longer gains beside it
        if len(accepted) >= 2 and not over_budget():
            fit, current_ho, held = drop_stand_ins(camp, base, base_fit, accepted, findings,
                                                    fit, current_ho, folds, step, rejected,
                                                    history)
        if not_tried:
            break
    if len(accepted) >= 2 and not over_budget():
        fit, current_ho = joint_refit(camp, fit, current_ho, accepted, findings, held, folds,
                                      history)
    if not_tried:
        history.append({"step": step, "stopped": (
            f"time budget of {time_budget:g} s spent after {time.perf_counter() - t0:.0f} s: "
            f"not tried: {', '.join(not_tried)}")})
    if prog:
        prog.done()
    unexplained = None
    rho = fit.metrics.get("residual_lag1_autocorrelation", 0.0)
    ins = fit.metrics["nrmse"]
    if current_ho > UNEXPLAINED_MARGIN and ins < UNEXPLAINED_MARGIN and current_ho > 3.0 * ins:
        # the model meets every test it sees and misses the ones it does not: the tests do
        # not overlap (constant-velocity strokes each cover one speed; a programme of a few
        # far-apart tests) - a property of the programme, not a missing effect
        unexplained = (
            f"held-out NRMSE {100 * current_ho:.1f} % against {100 * ins:.2f} % in-sample: the "
            "model meets every test it is fitted to and misses the tests it did not see, so "
            "the tests do not cover each other's conditions (each its own speeds or "
            f"frequencies; held out: {holdout_scheme}); the held-out figure measures the test "
            "programme, not an effect the model lacks - more tests between these would tell")
    elif current_ho > UNEXPLAINED_MARGIN or (ins > 0.05 and rho > 0.9):
        unexplained = where_unexplained(fit, current_ho, rho)
    d = Diagnosis(base, base_fit, ho_base, wrong, findings, fit, current_ho, all_scores,
                  unexplained, warnings, time.perf_counter() - t0, history, holdout_scheme)
    d.rejected = rejected
    d.law_steps = law_degeneracy(fit)
    d.device = device_summary(fit, findings)
    return d


def _model_of(base: str, effects: list) -> models.DamperModel:
    m = models.get_model(base)
    for e in effects:
        m = e.extend(m)
    return m


def drop_stand_ins(camp, base, base_fit, accepted, findings, fit, current_ho, folds, step,
                   rejected, history):
    """Each earlier accepted effect refitted away, the later ones kept: an effect whose
    removal now costs the held-out NRMSE less than ``DROP_GAIN`` stood in for a later one (a
    friction for a delay or a free play, a stiffness asymmetry for a friction asymmetry) and
    is dropped, with its measured gain said in ``rejected``.  Returns the (possibly smaller)
    model's fit, held-out NRMSE and held parameters."""
    i = 0
    while i < len(accepted) - 1 and len(accepted) >= 2:
        gone = accepted[i]
        rest = [a for j, a in enumerate(accepted) if j != i]
        m = _model_of(base, [a["effect"] for a in rest])
        fixed = {}
        for a in rest:
            fixed.update(a["fixed"])
        fixed = _fixed_for(m, fixed)
        st = {k: v for k, v in fit.values.items() if k in m.params}
        if gone.get("replaces"):
            # a replacement is judged against the law it replaced made physical (the step
            # held out of it, as it holds it), never against the step again
            fixed.update({k: v for k, v in gone["fixed"].items() if k in m.params})
        else:
            # what the dropped effect held goes back to the base fit's values
            for k in gone["fixed"]:
                if k in m.params and k not in fixed and k in base_fit.values:
                    st[k] = base_fit.values[k]
        try:
            r = identify(camp, m, start=st, fixed=fixed or None, progress=False)
        except models.ModelError:
            i += 1
            continue
        if r.metrics["nrmse"] > (1.0 + 2.0 * DROP_GAIN) * fit.metrics["nrmse"] and \
                r.metrics["nrmse"] > ACCURACY:
            i += 1  # clearly needed in-sample: no held-out fits spent on it
            continue
        ho, _ = holdout_nrmse(camp, r.model, dict(r.values), folds, fixed or None)
        loss = 1.0 - current_ho / ho if ho > 0 else 0.0
        name = gone["effect"].name
        history.append({"step": step, "drop_check": name, "holdout_without": ho,
                        "holdout_with": current_ho})
        if loss >= DROP_GAIN:
            i += 1
            continue
        later = ", ".join(a["effect"].name for a in accepted[i + 1:])
        rej = _rejection(gone["effect"], "it was accepted at an earlier step", step, r,
                         ho, current_ho,
                         f"dropped: beside {later} it no longer gains (held-out NRMSE "
                         f"{100 * ho:.2f} % without it, {100 * current_ho:.2f} % with it, "
                         f"{100 * loss:+.1f} %): it stood in for what {later} explains")
        rej["dropped"] = True
        rejected.append(rej)
        findings[:] = [f for f in findings if f.effect != name]
        accepted.pop(i)
        fit, current_ho = r, ho
    held = {}
    for a in accepted:
        held.update(a["fixed"])
    return fit, current_ho, held


def joint_refit(camp, fit, current_ho, accepted, findings, held, folds, history):
    """The final model refitted with all accepted effects together, from the last fit and from
    starts that put each effect at its own values when it was found (its solo fit); the best
    in cost is kept, its held-out NRMSE measured, and every finding reports its final size."""
    m = fit.model
    fixed = _fixed_for(m, held) or None
    starts = []
    for a in accepted:
        st = dict(fit.values)
        st.update({p: a["values"][p] for p in a["effect"].params
                   if p in a["values"] and p in m.params})
        if st != fit.values:
            starts.append(st)
    best = _best_fit(camp, m, starts, fixed, fit)
    ho = current_ho
    if best is not fit:
        ho, _ = holdout_nrmse(camp, best.model, dict(best.values), folds, fixed)
        history.append({"joint_refit": True, "nrmse_before": fit.metrics["nrmse"],
                        "nrmse_after": best.metrics["nrmse"], "holdout_after": ho})
    for f in findings:
        f.params_when_found = dict(f.params)
        f.params = {p: {"value": best.values[p], "unit": best.model.params[p].unit,
                        "stderr": best.stderr.get(p)} for p in f.params if p in best.values}
    return best, ho


LAW_SCALING = ("fsd_bypass", "position_bypass", "thermal_fade", "law_shape", "valve_lag")


def _force(f: float) -> str:
    return f"{f / 1e3:.3g} kN" if abs(f) >= 1e3 else f"{f:.3g} N"


def law_force_max(fit: FitResult) -> tuple[float, float]:
    """The largest force the fitted dashpot law carries up to the top test speed, and that
    speed."""
    spec = fit.model.compile(fit.values)
    law = models.kernel.LAW_FUNCTIONS[spec.law_type]
    lp = spec.law_params
    v_top = max(ft.velocity for ft in fit.tests)
    worst = max(abs(law(s * v, lp)[0]) for s in (1.0, -1.0) for v in np.linspace(0, v_top, 21))
    return float(worst), float(v_top)


def friction_levels(values: dict) -> tuple[float, float] | None:
    if "f_c_rebound" in values:
        return values["f_c_rebound"], values["f_c_compression"]
    if "f_c" in values:
        return values["f_c"], values["f_c"]
    return None


def friction_device(fit: FitResult) -> bool:
    """Dry friction in the model and a dashpot law that carries under a tenth of it."""
    lv = friction_levels(fit.values)
    if lv is None or min(lv) <= 0:
        return False
    return law_force_max(fit)[0] < 0.1 * min(lv)


ELASTIC_LOSS_DEG = 2.0   # every test's loss angle under this: an elastic element
ELASTIC_MODEL = "dashpot+linear+gas_spring"   # what an elastic element is fitted as


def elastic_summary(camp) -> str | None:
    """What the device is when nothing in it dissipates (a spring, the rig's own stiffness, a
    bushing without loss): every test's first-harmonic loss angle under 2 deg.  None when any
    test dissipates, or a test has no first harmonic."""
    from dampfit.bench.characteristics import characteristics

    rows = [characteristics(t) for t in camp.tests]
    if not rows or any(r.get("k_storage_n_per_m") is None for r in rows):
        return None
    ks = np.array([r["k_storage_n_per_m"] for r in rows])
    kl = np.array([r["k_loss_n_per_m"] for r in rows])
    loss = np.degrees(np.arctan2(np.abs(kl), np.abs(ks)))
    if loss.max() >= ELASTIC_LOSS_DEG:
        return None
    fr = [t.nominal.frequency for t in camp.tests]
    txt = (f"not a damper: an elastic element; every loop encloses almost no area (loss angle "
           f"{loss.min():.2g} to {loss.max():.2g} deg over {min(fr):.3g} to {max(fr):.3g} Hz) "
           f"and the force follows the displacement with a stiffness of "
           f"{np.abs(ks).min() / 1e6:.4g} to {np.abs(ks).max() / 1e6:.4g} MN/m; there is no "
           "dissipation for a damper model to describe (a Maxwell fit locks its dashpot and "
           "reads the spring as its series stiffness), so no damper effect is diagnosed")
    if np.all(ks < 0):
        txt += ("; the force is in antiphase with the displacement: its sign convention is "
                "inverted (a dissipation-free file cannot show it), or this is a mass")
    return txt


def device_summary(fit: FitResult, findings: list[Finding]) -> str | None:
    """What the device is when it is not a hydraulic damper: friction found and the viscous
    law carrying little force at the test speeds (a friction damper, a band brake)."""
    if not any(f.effect == "friction" for f in findings):
        return None
    lv = friction_levels(fit.values)
    if lv is None:
        return None
    f_r, f_p = lv
    f_c = 0.5 * (f_r + f_p)
    worst, v_top = law_force_max(fit)
    offs = np.array(list(fit.offsets.values())) if fit.offsets else np.zeros(1)
    if f_r != f_p:
        parts = [f"dry friction {_force(f_r)} in rebound, {_force(f_p)} in compression"
                 + (f" (load-cell zero {np.mean(offs):+.0f} N)" if fit.model.has("backlash")
                    else "")]
    else:
        parts = [f"dry friction f_c = {_force(f_c)}"]
    if "v_eps" in fit.values:
        parts[0] += f", reached by {1e3 * fit.values['v_eps']:.2g} mm/s"
    if "play" in fit.values and any(f.effect == "backlash" for f in findings):
        parts.append(f"free play {2e3 * fit.values['play']:.3g} mm in all "
                     f"({1e3 * fit.values['play']:.3g} mm either side)")
    if worst < 0.1 * f_c:
        parts.append(f"no viscous law to speak of (the dashpot law carries at most {worst:.0f} N "
                     f"up to {v_top * 1e3:.0f} mm/s, {100 * worst / f_c:.1f} % of the friction)")
        return "not a hydraulic damper: " + ", ".join(parts)
    parts.append(f"beside a viscous law of up to {_force(worst)} at {v_top * 1e3:.0f} mm/s")
    return ", ".join(parts)


def diagnosis_document(d: Diagnosis) -> dict:
    def params_of(fit):
        out = fit.params_json()
        for k, v in fit.offsets.items():
            out[f"offset[{k}]"] = {"value": v, "unit": "N", "stderr": fit.offset_stderr.get(k)}
        return out

    return {
        "base_model": d.base_model,
        "base_metrics": {"nrmse": d.base_fit.metrics["nrmse"], "holdout_nrmse": d.base_holdout},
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
        "device": d.device,
        "control": d.control.to_dict() if d.control is not None else None,
        "control_reference": d.control_reference,
        "warnings": d.warnings,
        "elapsed_s": d.elapsed_s,
    }


__all__ = ["diagnose", "diagnosis_document", "describe_residual", "score_effects"]
