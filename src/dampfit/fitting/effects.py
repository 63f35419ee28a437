"""The effect catalogue (ARCHITECTURE.md section 5) as a registry: the diagnosis vocabulary.

Each :class:`Effect` knows the model elements that add it to a base model, its parameters
(names, units, bounds come from the elements), how to start them from the data, the residual
signature it explains (in words), the tests that expose it, and *probes*: small parameter
settings around "effect absent" whose effect on the simulated force gives the regressors of a
score test (how much of the base model's residual the effect could explain, before any refit).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Callable

from dampfit import models


@dataclass(frozen=True)
class Effect:
    """One effect of the catalogue: its name, the model elements that add it, its
    parameter names, its physics and the residual signature it explains (in words), the tests
    that expose it, the probe and start settings (functions of the base model's values), the
    parameters held during its fits, whether it belongs to the bench (``measurement``) and
    whether it is screened (its own parameters fitted first, the model held).
    """
    name: str
    elements: tuple[str, ...]          # elements that extend the base model ("" = in the base)
    params: tuple[str, ...]            # the effect's parameter names (SI in JSON)
    physics: str
    signature: str                     # what the base model's residual shows
    exposed_by: str                    # tests that expose it
    probes: Callable[[dict], list[dict]] = field(default=lambda base: [])
    start: Callable[[dict], list[dict]] = field(default=lambda base: [{}])
    fixed: dict = field(default_factory=dict)  # parameters held during its fits
    measurement: bool = False          # belongs to the bench, not to the damper
    # its parameters alone are fitted first, the model held (its probes are far from linear:
    # the score test under-rates it, a full refit is dear); refitted in full only when that
    # gains what an effect must
    screen: bool = False

    def extend(self, model: models.DamperModel) -> models.DamperModel:
        """``model`` with the effect's elements it does not have yet added (the model
        itself when it has them all); raises ModelError when an element cannot sit on this base.

        Parameters
        ----------
        model : DamperModel
            The model to extend.
        """
        new = [e for e in self.elements if e and not model.has(e)]
        return model.extend(*new) if new else model


EFFECTS: dict[str, Effect] = {}


def register_effect(e: Effect) -> Effect:
    """Add an effect to the registry :data:`EFFECTS` and return it; ValueError
    when its name is taken.

    Parameters
    ----------
    e : Effect
        The effect to register.
    """
    if e.name in EFFECTS:
        raise ValueError(f"effect {e.name!r} registered twice")
    EFFECTS[e.name] = e
    return e


def _k(base):
    return base.get("k_s", base.get("k", 10e6))


register_effect(Effect(
    "series_stiffness", ("series_stiffness",), ("k_s",),
    "spring in series with the dashpot", "loop opens with frequency; force lags velocity",
    "small amplitude, high frequency"))
register_effect(Effect(
    "blow_off", ("bilinear",), ("v_knee_rebound", "c2_rebound", "v_knee_compression",
                                "c2_compression"),
    "relief valve knee", "concave F-v: over-predicts at high speed", "peak-velocity ladder"))
register_effect(Effect(
    "asymmetry", ("bilinear",), ("c1_rebound", "c1_compression"),
    "rebound differs from compression", "residual of the same sign in both directions", "any"))
register_effect(Effect(
    "stiffness_asymmetry", ("stiffness_asymmetry",), ("k_t", "k_c"),
    "series stiffness differs in tension and compression",
    "lag differs after the two reversals", "small amplitude, high frequency",
    # either side may be the stiffer one: probe both
    probes=lambda b: [{"k_t": _k(b) * 1.1, "k_c": _k(b) / 1.1},
                      {"k_t": _k(b) / 1.1, "k_c": _k(b) * 1.1}],
    start=lambda b: [{"k_t": _k(b) * 1.2, "k_c": _k(b) / 1.2},
                     {"k_t": _k(b) / 1.2, "k_c": _k(b) * 1.2}]))
register_effect(Effect(
    "inertia", ("inertia",), ("mass",),
    "moving mass seen by the load cell", "residual proportional to acceleration, grows as f^2",
    "high frequency", probes=lambda b: [{"mass": 10.0}], start=lambda b: [{"mass": 10.0}],
    measurement=True))
register_effect(Effect(
    "friction", ("friction",), ("f_c",),
    "seal friction", "step of +-f_c at velocity reversal", "slow, large stroke",
    probes=lambda b: [{"f_c": 100.0}], start=lambda b: [{"f_c": 100.0}]))
register_effect(Effect(
    "friction_asymmetry", ("friction_asymmetry",), ("f_c_rebound", "f_c_compression"),
    "dry friction of a different level in rebound and compression",
    "the force level while sliding differs by direction beyond the load-cell offset "
    "(seen against the zero-force plateau of a free play)", "slow, large stroke",
    probes=lambda b: [{"f_c_rebound": b.get("f_c", 100.0) * 1.1,
                       "f_c_compression": b.get("f_c", 100.0) / 1.1},
                      {"f_c_rebound": b.get("f_c", 100.0) / 1.1,
                       "f_c_compression": b.get("f_c", 100.0) * 1.1}],
    start=lambda b: [{"f_c_rebound": b.get("f_c", 100.0) * 1.1,
                      "f_c_compression": b.get("f_c", 100.0) / 1.1},
                     {"f_c_rebound": b.get("f_c", 100.0) / 1.1,
                      "f_c_compression": b.get("f_c", 100.0) * 1.1}]))
register_effect(Effect(
    "gas_spring", ("gas_spring",), ("f_gas", "k_gas"),
    "gas preload and its stiffness", "residual linear in position, independent of speed",
    "large stroke, slow", probes=lambda b: [{"k_gas": 2e4}], start=lambda b: [{"k_gas": 1e4}],
    # with a load-cell offset per test the preload is the offset: only the stiffness is fitted
    fixed={"f_gas": 0.0}))
register_effect(Effect(
    "backlash", ("backlash",), ("play",),
    "free play in the joints", "zero-force plateau of fixed width after each reversal",
    # a joint's play is a tenth of a millimetre, a linkage's millimetres: probed at both (a
    # tiny probe does not see the corner a 1.7 mm play makes)
    "small amplitude", probes=lambda b: [{"play": 0.05e-3}, {"play": 0.5e-3}, {"play": 1.5e-3}],
    start=lambda b: [{"play": 0.05e-3}, {"play": 0.2e-3}]))
register_effect(Effect(
    "fsd_bypass", ("fsd_bypass",), ("t_open", "force_ratio"),
    "frequency-selective by-pass",
    "force drop a fixed time after reversal in long strokes only",
    "slow large stroke vs fast short stroke at equal speed",
    probes=lambda b: [{"t_open": t, "force_ratio": 0.9} for t in (0.15, 0.3, 0.6, 1.2, 2.5)],
    start=lambda b: [{"t_open": t, "force_ratio": r} for t in (0.15, 0.3, 0.6, 1.2, 2.5)
                     for r in (0.3, 0.6)]))
register_effect(Effect(
    "position_bypass", ("position_bypass",), ("x_h", "force_ratio"),
    "position-dependent by-pass", "force drop beyond |x| > x_H at equal speed",
    "strokes above and below x_H",
    probes=lambda b: [{"x_h": x, "force_ratio": 0.9} for x in (0.01, 0.02, 0.03, 0.04, 0.06)],
    start=lambda b: [{"x_h": x, "force_ratio": 0.5} for x in (0.01, 0.02, 0.03, 0.04, 0.06)]))
register_effect(Effect(
    "thermal_fade", ("thermal_fade",), ("kappa",),
    "damping falls with oil temperature",
    "force decays cycle by cycle, correlates with temperature or dissipated energy",
    "long runs, temperature channel", probes=lambda b: [{"kappa": 0.002}],
    start=lambda b: [{"kappa": 0.002}]))
register_effect(Effect(
    "law_shape", ("power_law",), ("c_rebound", "n_rebound", "c_compression", "n_compression"),
    "the dashpot law's shape: a smooth digressive characteristic F = c |v|^n per direction "
    "in place of the bilinear knee",
    "peak forces that bend away from the bilinear law between and beyond its knee",
    "a peak-velocity ladder (four speeds or more)"))
register_effect(Effect(
    "valve_lag", ("valve_lag",), ("tau_lag",),
    "the main valve reaches the opening its pressure asks for with a time constant",
    "F-v hysteresis above the knee only: the force stays above the law while the speed rises "
    "(valve still closed), below it while the speed falls (still open)",
    "fast strokes past the knee (high frequency at moderate amplitude)",
    probes=lambda b: [{"tau_lag": t} for t in (0.002, 0.006, 0.015)],
    start=lambda b: [{"tau_lag": 0.005}], screen=True))
register_effect(Effect(
    "channel_delay", ("channel_delay",), ("delay",),
    "force channel lags displacement (DAQ, CAN latency)",
    "uniform phase lag proportional to frequency, also in the blow-off region",
    "frequency sweep", probes=lambda b: [{"delay": 1e-3}], start=lambda b: [{"delay": 1e-3}],
    measurement=True))

# effects a Maxwell base already contains (the diagnosis does not propose them again)
IN_BASE = {"maxwell": ("series_stiffness", "blow_off", "asymmetry"),
           "dashpot": ("blow_off", "asymmetry"),
           "maxwell_mass": ("series_stiffness", "blow_off", "asymmetry"),
           "ifsd": ("series_stiffness", "blow_off", "asymmetry", "fsd_bypass"),
           "pdyd": ("series_stiffness", "blow_off", "asymmetry", "position_bypass")}


def candidates(model: models.DamperModel) -> list[Effect]:
    """The registered effects the diagnosis may add to ``model``: those it does not
    already contain (in its base or as elements) and that can sit on it (a stiffness asymmetry
    needs a series spring, a valve lag a non-linear law on a spring, the law shape a bilinear
    law to replace, a friction asymmetry a friction; one by-pass valve at a time; an element
    that cannot sit on this base is left out).

    Parameters
    ----------
    model : DamperModel
        The current model.
    """
    base = model.name.split("+")[0]
    have = set(IN_BASE.get(base, ()))
    out = []
    for e in EFFECTS.values():
        if e.name in have or all(model.has(x) for x in e.elements if x):
            continue
        if e.name == "stiffness_asymmetry" and not model.has("series_stiffness"):
            continue
        if e.name == "valve_lag" and (model.rigid or model.has("linear")):
            continue  # the pressure lives in the series spring; a linear law has no lag
        if e.name == "law_shape" and not (model.has("bilinear") or
                                          model.has("smooth_bilinear")):
            continue  # it replaces the bilinear law
        if e.name == "friction" and model.has("friction_asymmetry"):
            continue
        if e.name == "friction_asymmetry" and not model.has("friction"):
            continue  # a per-direction level refines a friction already found
        if e.name in ("fsd_bypass", "position_bypass") and (
                model.has("fsd_bypass") or model.has("position_bypass")):
            continue  # one valve at a time (their force_ratio names would clash)
        try:
            e.extend(model)
        except models.ModelError:
            continue  # not on this base (a free play needs a series spring to sit in)
        out.append(e)
    return out
