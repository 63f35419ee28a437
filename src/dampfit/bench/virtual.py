"""The virtual bench: run a plan on any damper model and record like a DAQ.

The whole plan is simulated as one continuous record (tests back to back with their pauses),
so valve states and oil temperature carry from test to test as on a real rig.  The damper's
temperature comes from a lumped thermal mass heated by the dissipated power (the model's own
``thermal_mass`` element, added with the bench's thermal settings when the model has none), so
a model with ``thermal_fade`` fades as the run heats it.  Bench-level terms (moving mass seen by
the load cell, load-cell offset, force-channel delay) are added as the model's measurement
elements.  The DAQ then adds white noise and quantises each channel.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from dampfit import models

from dampfit.common.overrides import Overridable
from dampfit.bench.campaign import Campaign, Excitation, Test
from dampfit.bench.drive import Drive, build_drive
from dampfit.bench.plan import Plan

KELVIN = 273.15


@dataclass(frozen=True)
class DAQ:
    """How the bench records: sample rate [Hz] (None: the plan's), white-noise RMS and
    quantisation step (LSB) per channel, SI units; seed of the noise."""

    sample_rate: float | None = None
    force_noise: float = 5.0          # N rms
    displacement_noise: float = 2e-6  # m rms
    temperature_noise: float = 0.05   # K rms
    force_lsb: float = 0.5            # N
    displacement_lsb: float = 1e-6    # m
    temperature_lsb: float = 0.01     # K
    seed: int = 0


@dataclass(frozen=True)
class Thermal:
    """The damper's thermal environment (used when the model has no thermal_mass)."""

    ambient_c: float = 20.0
    heat_capacity: float = 5000.0     # J/K
    heat_transfer: float = 5.0        # W/K


@dataclass(frozen=True)
class BenchTerms:
    """Measurement chain of the rig: not part of the damper."""

    moving_mass: float = 0.0          # kg seen by the load cell
    offset: float = 0.0               # N load-cell zero error
    delay: float = 0.0                # s force-channel delay
    # N/m: the rig's own spring in series with the damper (frame, fixtures, load cell); the
    # recorded stroke is the damper's plus the rig's deflection F / k (None: a rigid rig)
    rig_stiffness: float | None = None

    def elements(self) -> dict[str, dict[str, float]]:
        """The measurement-chain elements these terms add to a model, with their values.

        Returns
        -------
        dict
            Element name -> ``{parameter: value}`` (SI): ``inertia`` (``mass`` [kg]), ``offset``
            (``offset`` [N]), ``channel_delay`` (``delay`` [s]); only the non-zero ones.
        """
        out = {}
        if self.moving_mass:
            out["inertia"] = {"mass": self.moving_mass}
        if self.offset:
            out["offset"] = {"offset": self.offset}
        if self.delay:
            out["channel_delay"] = {"delay": self.delay}
        return out


@dataclass
class BenchRun:
    """Result of a virtual-bench run: the continuous record, the campaign, the truth."""

    drive: Drive
    t: np.ndarray
    x_true: np.ndarray
    force_true: np.ndarray
    temperature_true: np.ndarray
    x: np.ndarray                  # recorded displacement [m]
    force: np.ndarray              # recorded force [N]
    temperature: np.ndarray        # recorded temperature [K]
    campaign: Campaign
    truth: dict = field(default_factory=dict)


def _quantise(v: np.ndarray, lsb: float) -> np.ndarray:
    return np.round(v / lsb) * lsb if lsb > 0 else v


def bench_model(model, params, terms: BenchTerms, thermal: Thermal):
    """The model the bench simulates: damper + thermal mass + measurement terms."""
    m = models.get_model(model)
    values = dict(params or {})
    if not m.has("thermal_mass"):
        m = m.extend("thermal_mass")
        values.update(heat_capacity=thermal.heat_capacity, heat_transfer=thermal.heat_transfer,
                      t_ambient=thermal.ambient_c + KELVIN)
    for el, vals in terms.elements().items():
        if not m.has(el):
            m = m.extend(el)
        values.update(vals)
    return m, values


def on_compliant_rig(model, values, t, x, stiffness: float, tol: float = 1e-11,
                     max_iter: int = 200):
    """The damper on a rig that is itself a spring: the actuator moves ``x`` (what its LVDT
    records), the damper strokes x_d = x - F / k_rig.  Found as the fixed point of the whole
    record (simulate on x_d, deflect the rig by the force, again): it converges while the
    damper's dynamic stiffness is below the rig's (the map contracts by about |K*| / k_rig),
    to ``tol`` of the stroke.  The measurement chain's moving mass follows the actuator.

    Parameters
    ----------
    model : DamperModel
        The damper with its measurement chain.
    values : dict
        Its parameter values (SI).
    t, x : ndarray
        Time [s] and the actuator's displacement [m].
    stiffness : float
        k_rig [N/m].
    tol : float
        Convergence on the stroke, relative to the largest |x|.
    max_iter : int
        Iterations at most.

    Returns
    -------
    SimResult
        With the damper's stroke as ``piston_displacement`` of a rigid damper's record.

    Raises
    ------
    ValueError
        When it does not converge (a damper stiffer than the rig).
    """
    from dampfit.models.simulation import derivative

    acc = derivative(t, x, 2)
    xd = np.array(x, dtype=float)
    scale = float(np.max(np.abs(x))) or 1.0
    for _ in range(max_iter):
        r = models.simulate(model, values, t, xd, states=True, acceleration=acc)
        new = x - r.damper_force / stiffness
        step = float(np.max(np.abs(new - xd)))
        xd = new
        if step <= tol * scale:
            return models.simulate(model, values, t, xd, states=True, acceleration=acc)
    raise ValueError(f"the damper on a rig of {stiffness / 1e6:.4g} MN/m does not settle in "
                     f"{max_iter} passes (last change {step:.3g} m): a damper as stiff as the "
                     "rig")


def run_plan(plan: Plan, model, params=None, daq: DAQ = DAQ(), terms: BenchTerms = BenchTerms(),
             thermal: Thermal = Thermal()) -> BenchRun:
    """Run ``plan`` on the damper ``model`` with ``params`` (the truth)."""
    base = models.get_model(model)
    truth_values = base.params.resolve(params)
    m, values = bench_model(base, truth_values, terms, thermal)
    drive = build_drive(plan, daq.sample_rate)
    if terms.rig_stiffness is not None:
        res = on_compliant_rig(m, values, drive.t, drive.x, terms.rig_stiffness)
    else:
        res = models.simulate(m, values, drive.t, drive.x, states=True)
    rng = np.random.default_rng(daq.seed)
    n = len(drive.t)
    x_rec = _quantise(drive.x + rng.normal(0, daq.displacement_noise, n), daq.displacement_lsb)
    f_rec = _quantise(res.force + rng.normal(0, daq.force_noise, n), daq.force_lsb)
    T_rec = _quantise(res.temperature + rng.normal(0, daq.temperature_noise, n),
                      daq.temperature_lsb)
    truth = {
        "model": base.name,
        "params": {p.name: {"value": truth_values[p.name], "unit": p.unit} for p in base.params},
        "bench_terms": asdict(terms),
        "thermal": asdict(thermal),
        "daq": asdict(daq) | {"sample_rate": daq.sample_rate or plan.sample_rate},
    }
    tests = []
    for i, a, _b in drive.test_windows:
        spec = plan.tests[i]
        sl = drive.test_slice(len(tests))
        ev = next(s for s in drive.segments if s.test_index == i and s.phase == "evaluated")
        tt = drive.t[sl] - a
        tests.append(Test(
            name=spec.name, t=tt, x=x_rec[sl], force=f_rec[sl], temperature=T_rec[sl],
            nominal=Excitation(spec.amplitude, spec.frequency, spec.velocity, spec.mean),
            source=f"virtual bench: plan {plan.name}", start_s=float(drive.t[sl][0]),
            evaluated=(ev.start - a, ev.end - a),
            meta={"cycles": spec.cycles, "exposes": list(spec.exposes), "group": spec.group}))
    camp = Campaign(tests, meta={"plan": plan.name, "truth": truth})
    return BenchRun(drive=drive, t=drive.t, x_true=drive.x, force_true=res.force,
                    temperature_true=res.temperature, x=x_rec, force=f_rec, temperature=T_rec,
                    campaign=camp, truth=truth)


@dataclass(frozen=True)
class LotOptions(Overridable):
    """How a virtual lot is made (:func:`make_lot`).

    Attributes
    ----------
    scatter_pct : float
        Normal scatter of each parameter [%] (one standard deviation).
    plan : Plan or None
        The test programme each damper runs (default en13802-routine).
    seed : int
        Seed of the scatter, the offsets and the bench's noise.
    deviants : dict or None
        Serial -> factors on its parameters (a damper made 30 % too stiff in rebound:
        ``{"D0003": {"c1_rebound": 1.3, "c2_rebound": 1.3}}``).
    dialect : str
        The CSV dialect the campaigns are written in.
    rig : dict or None
        The rig every damper is measured on, as :class:`BenchTerms` fields
        (``rig_stiffness``, ``delay``, ``moving_mass``).
    """

    scatter_pct: float = 3.0
    plan: Plan | None = None
    seed: int = 0
    deviants: dict | None = None
    dialect: str = "plain"
    rig: dict | None = None


def make_lot(folder, n: int, model: str, nominal: dict, options: LotOptions | None = None,
             **overrides) -> dict:
    """A virtual production lot: ``n`` dampers of ``model``, each parameter of ``nominal``
    drawn with a normal scatter, each run on a plan and written as one campaign folder per
    serial (``D0001``, ...) under ``folder``.

    Parameters
    ----------
    folder : str or pathlib.Path
        Where the campaigns go.
    n : int
        Dampers.
    model : str
        Their model.
    nominal : dict
        Nominal parameter values (SI).
    options : LotOptions, optional
        The scatter, the plan, the seed, deviant dampers, the dialect, the rig.
    **overrides
        Its fields to change (``scatter_pct=2.0``, ``seed=5``).

    Returns
    -------
    dict
        The truth: serial -> its parameter values.
    """
    o = LotOptions.of(options, **overrides)
    scatter_pct, plan, seed, deviants, dialect, rig = (o.scatter_pct, o.plan, o.seed,
                                                       o.deviants, o.dialect, o.rig)
    from pathlib import Path

    from dampfit.bench import presets, writers

    plan = plan or presets.preset("en13802-routine")
    rng = np.random.default_rng(seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    truth = {}
    for i in range(1, n + 1):
        serial = f"D{i:04d}"
        vals = {k: float(v * (1 + scatter_pct / 100 * rng.standard_normal()))
                for k, v in nominal.items()}
        for k, f in (deviants or {}).get(serial, {}).items():
            vals[k] *= f
        run = run_plan(plan, model, vals, DAQ(seed=seed * 1000 + i),
                       BenchTerms(offset=float(rng.uniform(-200, 200)), **(rig or {})))
        writers.write_campaign(run.campaign, folder / serial, dialect, force=True)
        truth[serial] = vals
    return truth


@dataclass
class ControlRun:
    """A virtual device with a control input run at several operating points: one bench run
    per input value, the campaign of all their tests, the truth (the law and the inputs)."""

    runs: list[BenchRun]
    inputs: list[float]
    campaign: Campaign
    truth: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ControlBench(Overridable):
    """The virtual bench of :func:`run_control_plan`.

    Attributes
    ----------
    daq : DAQ
        Sampling, noise and quantisation (its seed moves per operating point).
    terms : BenchTerms
        The rig's terms (offset, delay, moving mass, compliance).
    thermal : Thermal
        The oil's heating.
    control_noise : float
        RMS of the white noise on the recorded control channel (A or V).
    offsets : sequence of float or None
        A load-cell offset [N] per operating point (the zero drifting between runs), instead
        of ``terms.offset``.
    """

    daq: DAQ = DAQ()
    terms: BenchTerms = BenchTerms()
    thermal: Thermal = Thermal()
    control_noise: float = 0.0
    offsets: tuple | list | None = None


def run_control_plan(plan: Plan, model, law, inputs, params=None,
                     bench: ControlBench | None = None, **overrides) -> ControlRun:
    """A virtual MR damper (or any device whose parameters follow a control input): ``plan``
    run once per value of ``inputs`` on ``model`` with the parameters ``law.values_at(u,
    params)``.  Each test records a ``control`` channel (the input plus white noise of RMS
    ``control_noise``) and carries its operating point; test names get ``@<input>``.

    Parameters
    ----------
    plan : Plan
        The programme run at each operating point.
    model : str or DamperModel
        The device's model.
    law : ControlLaw
        The truth: each parameter against the input (:class:`dampfit.models.control.ControlLaw`).
    inputs : sequence of float
        The operating points (SI: A for a current, V for a voltage).
    params : dict, optional
        The other parameters (SI).
    bench : ControlBench, optional
        The DAQ, the rig's terms, the heating, the control channel's noise, the offsets.
    **overrides
        Its fields to change (``daq=DAQ(seed=3)``, ``offsets=[100.0, 120.0]``).

    Returns
    -------
    ControlRun
    """
    from dataclasses import replace

    b = ControlBench.of(bench, **overrides)
    daq, terms, thermal, control_noise, offsets = (b.daq, b.terms, b.thermal, b.control_noise,
                                                   b.offsets)

    from dampfit.bench.campaign import OperatingPoint

    base = models.get_model(model)
    if offsets is not None and len(offsets) != len(inputs):
        raise ValueError("one offset per operating point")
    runs, tests = [], []
    for k, u in enumerate(inputs):
        vals = law.values_at(float(u), base.params.resolve(params))
        tk = terms if offsets is None else replace(terms, offset=float(offsets[k]))
        run = run_plan(plan, base, vals, replace(daq, seed=daq.seed + 7919 * k), tk, thermal)
        rng = np.random.default_rng(daq.seed + 104729 * (k + 1))
        label = f"{float(u):.4g}{law.unit}"
        for t in run.campaign.tests:
            c = float(u) + rng.normal(0.0, control_noise, len(t.t)) if control_noise else \
                np.full(len(t.t), float(u))
            t.channels["control"] = c
            if t.evaluated:
                sel = (t.t >= t.evaluated[0]) & (t.t <= t.evaluated[1])
            else:
                sel = np.ones(len(t.t), dtype=bool)
            t.control = OperatingPoint(float(np.mean(c[sel])), law.quantity,
                                       float(np.std(c[sel])), "channel 'control' (virtual bench)")
            t.name = f"{t.name}@{label}"
            t.source = f"{t.source} at {label}"
            tests.append(t)
        runs.append(run)
    truth = {"model": base.name, "control": law.to_dict(),
             "inputs": [float(u) for u in inputs], "unit": law.unit,
             "params": {k: v for k, v in base.params.resolve(params).items()
                        if k not in law.laws},
             "offsets_n": [r.truth["bench_terms"]["offset"] for r in runs]}
    return ControlRun(runs, [float(u) for u in inputs],
                      Campaign(tests, meta={"plan": plan.name, "truth": truth}), truth)
