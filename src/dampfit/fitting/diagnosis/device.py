"""What the device is when it is not a hydraulic damper: an elastic element (nothing
dissipates), a friction device (a dashpot law carrying little beside dry friction)."""
from __future__ import annotations

import numpy as np

from dampfit.fitting.diagnosis.lawshape import law_force_max
from dampfit.fitting.result import FitResult

# a friction device: its dashpot law carries less than this share of the friction level
FRICTION_DEVICE_SHARE = 0.1
# effects that act by scaling the dashpot law (valves, oil temperature): not candidates for a
# friction device, whose law they could only re-inflate
LAW_SCALING = ("fsd_bypass", "position_bypass", "thermal_fade", "law_shape", "valve_lag")


def _force(f: float) -> str:
    return f"{f / 1e3:.3g} kN" if abs(f) >= 1e3 else f"{f:.3g} N"

def friction_levels(values: dict) -> tuple[float, float] | None:
    """The dry-friction levels of fitted values (one level, or one per direction).

    Parameters
    ----------
    values : dict
        Fitted values.

    Returns
    -------
    (float, float) or None
        Rebound and compression friction levels [N] (LuGre's sliding levels); None without
        friction in the model.
    """
    if "f_c_rebound" in values:
        return values["f_c_rebound"], values["f_c_compression"]
    if "f_c" in values:
        return values["f_c"], values["f_c"]
    if "fc_lg" in values:   # LuGre's sliding levels
        return values["fc_lg"], values.get("fc_lg_compression", values["fc_lg"])
    return None


def friction_device(fit: FitResult) -> bool:
    """Dry friction in the model and a dashpot law that carries under a tenth of it.

    Parameters
    ----------
    fit : FitResult

    Returns
    -------
    bool
    """
    lv = friction_levels(fit.values)
    if lv is None or min(lv) <= 0:
        return False
    return law_force_max(fit)[0] < FRICTION_DEVICE_SHARE * min(lv)


ELASTIC_LOSS_DEG = 2.0   # every test's loss angle under this: an elastic element
ELASTIC_MODEL = "dashpot+linear+gas_spring"   # what an elastic element is fitted as


def elastic_summary(camp) -> str | None:
    """What the device is when nothing in it dissipates (a spring, the rig's own stiffness, a
    bushing without loss): every test's first-harmonic loss angle under 2 deg.  None when any
    test dissipates, or a test has no first harmonic.

    Parameters
    ----------
    camp : Campaign

    Returns
    -------
    str or None
        What the device is, in words.
    """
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


def device_summary(fit: FitResult, findings: list) -> str | None:
    """What the device is when it is not a hydraulic damper: friction found and the viscous
    law carrying little force at the test speeds (a friction damper, a band brake).

    Parameters
    ----------
    fit : FitResult
        The final fit.
    findings : list of Finding
        The accepted findings.

    Returns
    -------
    str or None
    """
    if fit.model.has("lugre"):
        return _lugre_summary(fit)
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
    if worst < FRICTION_DEVICE_SHARE * f_c:
        parts.append(f"no viscous law to speak of (the dashpot law carries at most {worst:.0f} N "
                     f"up to {v_top * 1e3:.0f} mm/s, {100 * worst / f_c:.1f} % of the friction)")
        return "not a hydraulic damper: " + ", ".join(parts)
    parts.append(f"beside a viscous law of up to {_force(worst)} at {v_top * 1e3:.0f} mm/s")
    return ", ".join(parts)


def _lugre_summary(fit: FitResult) -> str:
    """The friction family's own model in words: its levels, play and viscous share."""
    v = fit.values
    f_c, f_s = v["fc_lg"], v["fs_lg"]
    if "fc_lg_compression" in v:
        # levels per direction: said both ways, the mean carried on as the friction
        parts = [f"LuGre dry friction {_force(f_c)} sliding in rebound (breaking away at "
                 f"{_force(f_s)}), {_force(v['fc_lg_compression'])} in compression (at "
                 f"{_force(v['fs_lg_compression'])}), below {1e3 * v['vs_lg']:.2g} mm/s, "
                 f"pre-sliding stiffness {v['sigma0_lg'] / 1e6:.3g} MN/m"]
        f_c = 0.5 * (f_c + v["fc_lg_compression"])
        return _lugre_rest(fit, parts, f_c)
    parts = [f"LuGre dry friction {_force(f_c)} sliding, "
             + (f"breaking away at {_force(f_s)} below {1e3 * v['vs_lg']:.2g} mm/s"
                if f_s > f_c else f"{_force(f_s)} at low speed (no breakaway: the level rises "
                                  f"with the speed, over {1e3 * v['vs_lg']:.2g} mm/s)")
             + f", pre-sliding stiffness {v['sigma0_lg'] / 1e6:.3g} MN/m"]
    return _lugre_rest(fit, parts, f_c)


def _lugre_rest(fit: FitResult, parts: list, f_c: float) -> str:
    """The LuGre summary's play and viscous share."""
    v = fit.values
    if v.get("play_lg", 0.0) > 0.0:
        parts.append(f"free play {2e3 * v['play_lg']:.3g} mm in all "
                     f"({1e3 * v['play_lg']:.3g} mm either side)")
    worst, v_top = law_force_max(fit)
    if worst < FRICTION_DEVICE_SHARE * f_c:
        parts.append(f"no viscous law to speak of (the viscous friction carries at most "
                     f"{worst:.0f} N up to {v_top * 1e3:.0f} mm/s, {100 * worst / f_c:.1f} % of "
                     "the friction)")
        return "not a hydraulic damper: " + ", ".join(parts)
    parts.append(f"beside a viscous friction of up to {_force(worst)} at {v_top * 1e3:.0f} mm/s")
    return ", ".join(parts)
