"""What the data allow an effect to be: sizes that make physical sense for the tests, and the
channel delay read off the data by cross-correlation.

A fitted effect whose size the tests themselves rule out is refused, whatever it gains: a dry
friction above the smallest peak force any test carries (the damper would never have moved in
that test), a delay beyond half the shortest period (a lag of more than 180 degrees reads as an
inversion, not a delay), a free play wider than the smallest stroke (that test would carry no
force), a moving mass whose inertial force exceeds the fastest test's peak force, a by-pass
that opens in no test, a gas spring stiffer than the whole force of a test, a per-direction
friction whose two levels do not differ beyond their uncertainty.  Each refusal is one
sentence naming the parameter, its value and the bound the data set.
"""
from __future__ import annotations

import math

import numpy as np

# a fitted size may exceed a bound read off the data by this share before it is refused (the
# peak forces carry noise, the fitted value its uncertainty)
MARGIN = 0.05


def data_bounds(fit) -> dict:
    """Bounds the tests set: per test the peak force (offset removed), amplitude, frequency,
    peak acceleration; and over the campaign the extremes.

    Parameters
    ----------
    fit : FitResult
        The fit whose tests and offsets are read.
    """
    rows = []
    for ft in fit.tests:
        m = ft.mask
        f = ft.force[m] - fit.offsets.get(ft.name, 0.0)
        w = 2 * math.pi * ft.frequency
        rows.append({"test": ft.name, "peak_n": float(np.max(np.abs(f))),
                     "amplitude_m": float(ft.amplitude), "frequency_hz": float(ft.frequency),
                     "acceleration": float(w * w * ft.amplitude)})
    lo_peak = min(rows, key=lambda r: r["peak_n"])
    fast = max(rows, key=lambda r: r["frequency_hz"])
    small = min(rows, key=lambda r: r["amplitude_m"])
    return {"rows": rows, "min_peak": lo_peak, "fastest": fast, "smallest": small,
            "max_amplitude_m": max(r["amplitude_m"] for r in rows),
            "longest_half_period_s": max(0.5 / r["frequency_hz"] for r in rows)}


def _f(v: float, unit: str) -> str:
    if unit == "N":
        return f"{v / 1e3:.3g} kN" if abs(v) >= 1e3 else f"{v:.3g} N"
    if unit == "s":
        return f"{v * 1e3:.3g} ms" if abs(v) < 1 else f"{v:.3g} s"
    if unit == "m":
        return f"{v * 1e3:.3g} mm"
    return f"{v:.4g} {unit}"


# a candidate that moves a test's static force (its profiled offset) away from zero by more
# than this share of the test's peak force makes the offset carry what the effect cannot
OFFSET_SHIFT = 0.5


def implausible(effect: str, values: dict, stderr: dict, fit,
                ref_offsets: dict | None = None) -> str | None:
    """One sentence why the fitted size of ``effect`` makes no physical sense for the tests of
    ``fit`` (its own fit: offsets and tests), or None.  With ``ref_offsets`` (the per-test
    offsets of the model it extends) a candidate that shifts a test's static force by more
    than half its peak force is refused too: the load-cell zero does not move because an
    effect was added (a stiffness asymmetry once read -8 kN of 'static force' per test off a
    friction damper whose friction differs by direction).

    Parameters
    ----------
    effect : str
        The effect's name.
    values : dict
        The fitted values (SI).
    stderr : dict
        Their standard errors.
    fit : FitResult
        The effect's own fit.
    ref_offsets : dict, optional
        Load-cell offsets [N] by test of the model it extends.
    """
    b = data_bounds(fit)
    lp = b["min_peak"]
    if ref_offsets:
        for r in b["rows"]:
            if r["test"] in ref_offsets and r["test"] in fit.offsets:
                new, ref = fit.offsets[r["test"]], ref_offsets[r["test"]]
                shift = new - ref
                # a static force grown to half the peak force (a shift back towards zero is
                # the model taking over what the offset carried: no objection)
                if abs(new) > OFFSET_SHIFT * r["peak_n"] and abs(new) > abs(ref) and \
                        abs(shift) > OFFSET_SHIFT * r["peak_n"]:
                    return (f"with it the static force of {r['test']} moves by "
                            f"{_f(shift, 'N')} ({100 * abs(shift) / r['peak_n']:.0f} % of its "
                            f"peak force {_f(r['peak_n'], 'N')}): the load-cell offset would "
                            "carry what the effect cannot")
    se = {k: (v or 0.0) for k, v in stderr.items()}
    if effect in ("friction", "friction_asymmetry"):
        levels = [values[k] for k in ("f_c", "f_c_rebound", "f_c_compression") if k in values]
        top = max(levels) if levels else 0.0
        if top > (1 + MARGIN) * lp["peak_n"]:
            return (f"a dry friction of {_f(top, 'N')} is above the smallest peak force of the "
                    f"tests ({_f(lp['peak_n'], 'N')} in {lp['test']}): with it that damper "
                    "would not have moved; the friction stands in for something else")
        if effect == "friction_asymmetry" and {"f_c_rebound", "f_c_compression"} <= set(values):
            d = abs(values["f_c_rebound"] - values["f_c_compression"])
            s = math.hypot(se.get("f_c_rebound", 0.0), se.get("f_c_compression", 0.0))
            if d < 3.0 * s:
                return (f"the two friction levels ({_f(values['f_c_rebound'], 'N')} rebound, "
                        f"{_f(values['f_c_compression'], 'N')} compression) differ by less "
                        f"than three standard errors ({_f(3 * s, 'N')}): no asymmetry beyond "
                        "the uncertainty")
    if effect == "channel_delay" and "delay" in values:
        half = 0.5 / b["fastest"]["frequency_hz"]
        if values["delay"] > (1 + MARGIN) * half:
            return (f"a delay of {_f(values['delay'], 's')} is beyond half the shortest period "
                    f"({_f(half, 's')} at {b['fastest']['frequency_hz']:.3g} Hz in "
                    f"{b['fastest']['test']}): a lag of more than 180 degrees is no delay")
    if effect == "backlash" and "play" in values:
        sm = b["smallest"]
        if values["play"] > sm["amplitude_m"]:
            return (f"a free play of {_f(values['play'], 'm')} either side is wider than the "
                    f"smallest stroke ({_f(sm['amplitude_m'], 'm')} amplitude in {sm['test']}), "
                    "which would then carry no force at all")
    if effect == "inertia" and "mass" in values:
        m = values["mass"]
        if m < -(1.0 + 3.0 * se.get("mass", 0.0)):
            return (f"a moving mass of {m:.3g} kg is negative beyond its uncertainty: no "
                    "fixture weighs less than nothing (the acceleration term stands in for a "
                    "stiffness)")
        worst = max(b["rows"], key=lambda r: abs(m) * r["acceleration"] / max(r["peak_n"], 1e-9))
        if abs(m) * worst["acceleration"] > (1 + MARGIN) * worst["peak_n"]:
            return (f"a moving mass of {m:.3g} kg would carry {_f(abs(m) * worst['acceleration'], 'N')}"
                    f" of inertial force in {worst['test']}, more than the whole measured peak "
                    f"force there ({_f(worst['peak_n'], 'N')})")
    if effect == "gas_spring" and "k_gas" in values:
        k = values["k_gas"]
        worst = max(b["rows"], key=lambda r: abs(k) * r["amplitude_m"] / max(r["peak_n"], 1e-9))
        if abs(k) * worst["amplitude_m"] > (1 + MARGIN) * worst["peak_n"]:
            return (f"a gas stiffness of {k:.3g} N/m would carry "
                    f"{_f(abs(k) * worst['amplitude_m'], 'N')} at the stroke end of "
                    f"{worst['test']}, more than its whole peak force ({_f(worst['peak_n'], 'N')})")
        if k < -3.0 * se.get("k_gas", 0.0) and k < -0.02 * lp["peak_n"] / b["max_amplitude_m"]:
            return (f"a negative gas stiffness ({k:.3g} N/m) pulls the rod in as it extends: no "
                    "gas spring does that")
    if effect == "fsd_bypass" and "t_open" in values:
        if values["t_open"] > b["longest_half_period_s"]:
            return (f"t_open = {_f(values['t_open'], 's')} is longer than the longest half cycle "
                    f"of the tests ({_f(b['longest_half_period_s'], 's')}): the by-pass opens in "
                    "no test, so its force ratio is not measured")
    if effect == "position_bypass" and "x_h" in values:
        if values["x_h"] > b["max_amplitude_m"]:
            return (f"x_h = {_f(values['x_h'], 'm')} lies beyond the largest stroke "
                    f"({_f(b['max_amplitude_m'], 'm')} amplitude): the by-pass opens in no test")
        end = values["x_h"] + 0.5 * values.get("x_width", 0.0)
        if end > b["max_amplitude_m"]:
            # its ramp (x_h -+ x_width / 2) not passed in any test: the opening never reaches
            # 1, so the force ratio it reports is extrapolated (as an FSD by-pass that opens in
            # no test); a by-pass at x_h = 19.4 mm, 98 % of the force, "found" on a plain
            # damper's 20 mm strokes was this
            return (f"the by-pass's ramp ends at {_f(end, 'm')} (x_h = {_f(values['x_h'], 'm')}"
                    f" + half its width), beyond the largest stroke "
                    f"({_f(b['max_amplitude_m'], 'm')} amplitude): it opens fully in no test, "
                    "so its force ratio is not measured")
    if effect == "stiffness_asymmetry" and {"k_t", "k_c"} <= set(values):
        r = values["k_t"] / max(values["k_c"], 1e-9)
        if r > 20 or r < 0.05:
            return (f"series stiffnesses of {values['k_t']:.3g} N/m in tension and "
                    f"{values['k_c']:.3g} N/m in compression differ by a factor "
                    f"{max(r, 1 / r):.0f}: no mount or oil column does that (something else "
                    "parts the two branches)")
    return None


def delay_from_xcorr(fit, max_share: float = 0.5) -> dict:
    """The force channel's delay read off the data: the shift tau >= 0 of the base model's
    simulated force that best correlates with the measured force (offset removed), per test
    over 0 <= tau < max_share of its period, and jointly over every test (the summed
    normalised correlations on one grid up to max_share of the shortest period).  Sub-grid
    by a parabola through the best three points.  Returns {"joint_s", "per_test": {name: s}}.

    Parameters
    ----------
    fit : FitResult
        The base model's fit.
    max_share : float
        The largest delay searched, as a share of the period.
    """
    tmax = max_share / max(ft.frequency for ft in fit.tests)
    grid = np.linspace(0.0, tmax, 121)
    total = np.zeros_like(grid)
    per = {}
    for ft, sim in zip(fit.tests, fit.sims):
        m = ft.mask
        meas = ft.force[m] - fit.offsets.get(ft.name, 0.0)
        meas = meas - meas.mean()
        tm = ft.t[m]
        cc = np.empty_like(grid)
        for i, tau in enumerate(grid):
            s = np.interp(tm - tau, ft.t, sim)
            s = s - s.mean()
            den = math.sqrt(float(s @ s) * float(meas @ meas))
            cc[i] = float(s @ meas) / den if den > 0 else 0.0
        own = grid < max_share / ft.frequency
        j = int(np.argmax(np.where(own, cc, -np.inf)))
        per[ft.name] = _vertex(grid, cc, j)
        total += cc
    j = int(np.argmax(total))
    return {"joint_s": _vertex(grid, total, j), "per_test": per}


def _vertex(x, y, j) -> float:
    if 0 < j < len(x) - 1:
        a, b, c = y[j - 1], y[j], y[j + 1]
        den = a - 2 * b + c
        if den < 0:
            return float(x[j] + 0.5 * (a - c) / den * (x[1] - x[0]))
    return float(x[j])
