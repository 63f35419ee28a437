"""The residual of a fit described in engineering terms (which tests, which part of the
cycle, against temperature, the static force) and the causes the description names.

The named causes (:func:`named_effects`) are refitted whatever their score: an independent
channel, or the base law's own shape, is evidence the score test does not see.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from dampfit.fitting.diagnosis.device import friction_levels
from dampfit.fitting.diagnosis.lawshape import (base_law_questions, degeneracy_findings,
                                            law_degeneracy, law_shape_evidence)
from dampfit.fitting.effects import EFFECTS
from dampfit.fitting.result import FitResult
from dampfit.fitting.starts import whole_cycles
from dampfit.models.signals import time_since_reversal

HYSTERESIS_SHARE = 0.05   # loop branches parting at equal speed by this share of the peak force
# what the catalogue has that parts the loop's two branches at equal speed
HYSTERESIS_EFFECTS = ("valve_lag", "stiffness_asymmetry", "inertia", "channel_delay")
# friction steps of the two directions differing by more than this share of their mean are
# fitted as a friction level per direction
FRICTION_ASYMMETRY = 0.1
# a temperature change (K) over a test below this says nothing about thermal fade
MIN_TEMPERATURE_SPAN = 5.0


def named_effects(fit: FitResult, wrong: list[dict]) -> dict[str, dict]:
    """Effects that the description of the residual names as causes, with the reason and
    starting values from what was measured: they are always refitted and their held-out gain
    measured, whatever their score (an independent channel, or the base law's own shape, is
    evidence the score test does not see).

    Parameters
    ----------
    fit : FitResult
        The current fit.
    wrong : list of dict
        Its residual description (:func:`describe_residual`).

    Returns
    -------
    dict
        By effect name: reason (words), starts (list of dicts of SI values), and where it
        applies ``fixed`` (held values), ``effect`` (a tailored Effect), ``replaces`` (what it
        replaces) or ``corroborate`` (parameter, the independent channel's value).
    """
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
        if len(side) == 2 and abs(side["rebound"] - side["compression"]) > FRICTION_ASYMMETRY * f_c:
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
    0.71 to 1.82).

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    dict or None
        An entry of ``wrong`` with ``scale_spread`` (min, max, per_test; dimensionless), or None
        when the factors do not spread.
    """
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
    the model's [N], peak force [N]) where it exceeds HYSTERESIS_SHARE of the peak force.

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    list of tuple
    """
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
    hysteresis that no element of the model produces).

    Parameters
    ----------
    fit : FitResult
        The final fit.
    holdout : float
        Its held-out NRMSE (dimensionless).
    rho : float
        Lag-1 autocorrelation of its residual.

    Returns
    -------
    str
    """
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
                     "reversal, or the rig ringing after the stick-slip; the breakaway the tool "
                     "has is the friction family's LuGre model, judged in device.families, "
                     "and it has nothing for a ringing" if friction_levels(fit.values) and g < 0 else
                     "of the catalogue's " + ", ".join(HYSTERESIS_EFFECTS) + ", none that "
                     "applies took it up: see 'rejected' and 'scores'") + ")")
    return text


def describe_residual(fit: FitResult) -> list[dict]:
    """Plain-language findings about where the fitted model departs from the measurement.

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    list of dict
        The JSON's ``wrong``: text, tests, magnitude_n [N], where, and per kind its data
        (percent_of_peak, law_step, law_shape, hysteresis, percent_per_k...).
    """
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
    for ft, _pt, rms, peak, worst, wrms in (bad or rows[:1])[:5]:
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
                         "whatever its score (its score, taken from a small time constant, says "
                         "little of a large one), "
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
    """Loop work of every whole evaluated cycle (J) and the cycle's mean temperature (K).

    Parameters
    ----------
    ft : FitTest
        A prepared test.
    force : numpy.ndarray
        Force over the test's record [N] (measured or simulated).

    Returns
    -------
    work : numpy.ndarray
        Loop work per cycle [J] (empty without a temperature channel).
    temperature : numpy.ndarray
        Mean temperature per cycle [K].
    """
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
    the tests whose temperature changed by more than 5 K without such a drift (said so).

    Parameters
    ----------
    fit : FitResult
    everything : bool
        Also the tests whose temperature changed without a drift.

    Returns
    -------
    list of dict
        Entries of ``wrong`` (and of the JSON's ``temperature``): percent_per_k [%/K],
        temperature_range_c [degC], correlation, fade.
    """
    out = []
    for ft, s in zip(fit.tests, fit.sims):
        Wm, T = cycle_energies(ft, ft.force)
        Ws, _ = cycle_energies(ft, s)
        if len(T) < 6 or np.ptp(T) < MIN_TEMPERATURE_SPAN or np.any(Ws <= 0):
            continue
        ratio = Wm / Ws
        slope, _icpt = np.polyfit(T, ratio, 1)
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
    """A gas pressure written in a file or test name (``..._150psi``, ``20bar``), in Pa.

    Parameters
    ----------
    name : str
        A file or test name.

    Returns
    -------
    float or None
        The pressure [Pa], None unless exactly one is written.
    """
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
    pushes the rod out, a compressive force), the intercept the zero error.

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    dict
        The JSON's ``static_force``: tests (static_force_n [N], stderr_n, gas_pressure_pa [Pa]),
        gas_fit (slope [N/Pa], zero_error_n [N], area_m2 [m^2], rod_diameter_mm [mm]...) or
        None, and text.
    """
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

