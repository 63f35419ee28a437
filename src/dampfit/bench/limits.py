"""Actuator and rig limits, checked test by test with the margin to each limit.

Quantities per test (peak values): stroke |mean| + A [mm], velocity 2 pi f A [mm/s],
acceleration (2 pi f)^2 A [m/s^2], force [kN] (predicted from a damper model by simulating the
test, or given), hydraulic flow = actuator piston area x velocity [l/min], frequency [Hz].
A limit left as None is not checked.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from collections.abc import Callable

from dampfit.bench.plan import Plan, PlanError, TestSpec


@dataclass(frozen=True)
class Rig:
    """Limits of a test rig (None: not checked)."""

    name: str = "rig"
    stroke_mm: float | None = None          # largest |x| around mid-stroke
    velocity_mms: float | None = None
    acceleration_ms2: float | None = None
    force_kn: float | None = None
    flow_lpm: float | None = None           # servo-valve / pump flow
    piston_area_cm2: float | None = None    # actuator piston area (for the flow)
    frequency_hz: float | None = None

    def __post_init__(self) -> None:
        for k, v in asdict(self).items():
            if k != "name" and v is not None and not (v > 0 and math.isfinite(v)):
                raise PlanError(f"rig limit {k} must be positive, got {v!r}")
        if self.flow_lpm is not None and self.piston_area_cm2 is None:
            raise PlanError("a flow limit needs the actuator piston area (--piston-area-cm2)")


# An example rig like the iFSD paper's (MTS 248.05 actuator, 50 kN load cell).  Only the force
# rating comes from the paper; the other figures are typical of such a rig: use your own.
RIGS = {
    "mts-50kn": Rig(name="mts-50kn", stroke_mm=125.0, velocity_mms=500.0, acceleration_ms2=100.0,
                    force_kn=50.0, flow_lpm=150.0, piston_area_cm2=50.0, frequency_hz=50.0),
}


@dataclass(frozen=True)
class Check:
    """One test's demand against one limit of the rig.

    Parameters
    ----------
    test : str
        Test name.
    quantity : str
        What is checked (``stroke_mm``, ``velocity_mms``, ``acceleration_ms2``,
        ``frequency_hz``, ``force_kn``, ...).
    value : float
        The test's peak demand, in ``unit``.
    limit : float
        The rig's limit, in ``unit``.
    unit : str
        Unit of both.
    """
    test: str
    quantity: str
    value: float
    limit: float
    unit: str

    @property
    def margin(self) -> float:
        """limit - value (negative: the test exceeds the limit)."""
        return self.limit - self.value

    @property
    def margin_pct(self) -> float:
        """The margin as a percentage of the limit (negative: the limit is exceeded).

        Returns
        -------
        float
        """
        return 100.0 * self.margin / self.limit

    @property
    def ok(self) -> bool:
        """Whether the demand is within the limit (to a relative 1e-12).

        Returns
        -------
        bool
        """
        return self.value <= self.limit * (1 + 1e-12)


def demands(test: TestSpec, peak_force_n: float | None = None) -> dict[str, tuple[float, str]]:
    """Peak demands of one test: name -> (value, unit)."""
    out = {"stroke_mm": ((abs(test.mean) + test.amplitude) * 1e3, "mm"),
           "velocity_mms": (test.velocity * 1e3, "mm/s"),
           "acceleration_ms2": (test.cycle.acceleration, "m/s^2"),
           "frequency_hz": (test.frequency, "Hz")}
    if peak_force_n is not None:
        out["force_kn"] = (peak_force_n / 1e3, "kN")
    return out


def check_plan(plan: Plan, rig: Rig,
               peak_force: Callable[[TestSpec], float] | float | None = None) -> list[Check]:
    """Every limit of ``rig`` against every test; ``peak_force`` is a function of the test
    (e.g. a simulation of a damper model) or one value for all tests [N]."""
    checks = []
    for test in plan.tests:
        pf = peak_force(test) if callable(peak_force) else peak_force
        d = demands(test, pf)
        for q, (val, unit) in d.items():
            lim = getattr(rig, q)
            if lim is not None:
                checks.append(Check(test.name, q, val, lim, unit))
        if rig.flow_lpm is not None:
            q = rig.piston_area_cm2 * 1e-4 * test.velocity * 60e3  # m^2 * m/s -> l/min
            checks.append(Check(test.name, "flow_lpm", q, rig.flow_lpm, "l/min"))
    return checks


def model_peak_force(model, params, sample_rate: float = 2000.0):
    """A peak-force predictor: simulate each test (ramp, settle, evaluated cycles) on a damper
    model and return max |F| [N]."""
    import numpy as np

    from dampfit import models

    from dampfit.bench.drive import test_signal

    def predict(test: TestSpec) -> float:
        fs = max(sample_rate, 50 * test.frequency)
        t = np.arange(int(test.duration * fs) + 1) / fs
        x = test_signal(t, test)
        return float(np.max(np.abs(models.simulate(model, params, t, x))))

    return predict


@dataclass
class PlanReview:
    """A test programme with its peak forces and its limit checks on a rig (what
    ``dampfit plan`` prints and writes).

    Attributes
    ----------
    plan : Plan
        The programme.
    rig : Rig or None
        The rig checked against (None: no limits checked).
    checks : list of Check
        Every limit against every test.
    forces : dict
        Test name -> predicted or given peak force [N] (empty when not known).
    """

    plan: Plan
    rig: Rig | None = None
    checks: list = field(default_factory=list)
    forces: dict = field(default_factory=dict)

    @classmethod
    def of(cls, plan: Plan, rig: Rig | None,
           peak_force: Callable[[TestSpec], float] | float | None = None) -> PlanReview:
        """Review a plan.

        Parameters
        ----------
        plan : Plan
        rig : Rig or None
        peak_force : callable, float or None
            A function of the test giving its peak force [N], one value for all, or None.

        Returns
        -------
        PlanReview
        """
        checks = check_plan(plan, rig, peak_force) if rig is not None else []
        if callable(peak_force):
            forces = {t.name: peak_force(t) for t in plan.tests}
        elif peak_force is not None:
            forces = {t.name: peak_force for t in plan.tests}
        else:
            forces = {}
        return cls(plan, rig, checks, forces)

    @property
    def violations(self) -> list:
        """The checks that fail."""
        return [c for c in self.checks if not c.ok]

    def rows(self) -> list[dict]:
        """One row per test: amplitude [mm], frequency [Hz], velocity [mm/s], mean [mm],
        cycles, duration [s], acceleration [m/s^2], what it exposes, the peak force [kN] when
        known, and its limits.

        Returns
        -------
        list of dict
        """
        rows = []
        for t in self.plan.tests:
            row = {"name": t.name, "group": t.group, "amplitude_mm": t.amplitude * 1e3,
                   "frequency_hz": t.frequency, "velocity_mms": t.velocity * 1e3,
                   "mean_mm": t.mean * 1e3, "cycles": t.cycles, "ramp_cycles": t.ramp_cycles,
                   "settle_cycles": t.settle_cycles, "duration_s": t.duration,
                   "acceleration_ms2": t.cycle.acceleration, "exposes": list(t.exposes)}
            if t.name in self.forces:
                row["peak_force_kn"] = self.forces[t.name] / 1e3
            row["limits"] = [{"quantity": c.quantity, "value": c.value, "limit": c.limit,
                              "unit": c.unit, "margin": c.margin, "margin_pct": c.margin_pct,
                              "ok": c.ok} for c in self.checks if c.test == t.name]
            rows.append(row)
        return rows

    def to_dict(self) -> dict:
        """The JSON of ``dampfit plan``.

        Returns
        -------
        dict
        """
        p, rig = self.plan, self.rig
        return {"plan": p.name, "source": p.source, "sample_rate_hz": p.sample_rate,
                "pause_s": p.pause, "duration_s": p.duration, "tests": self.rows(),
                "rig": None if rig is None else asdict(rig),
                "violations": len(self.violations)}

    def report(self) -> str:
        """The table of tests, then the limit violations or the tightest margin.

        Returns
        -------
        str
        """
        p = self.plan
        out = [f"plan {p.name}: {len(p.tests)} tests, {p.duration:.1f} s "
               f"({p.duration / 60:.1f} min) with {p.pause:g} s pauses, "
               f"{p.sample_rate:g} Hz" + (f"  [{p.source}]" if p.source else ""),
               f"{'#':>2} {'test':<18} {'A [mm]':>7} {'f [Hz]':>7} {'v [mm/s]':>8} "
               f"{'cycles':>9} {'time [s]':>8}" + (" F [kN]" if self.forces else "")
               + "  exposes"]
        for i, r in enumerate(self.rows(), 1):
            cyc = f"{r['ramp_cycles']:g}+{r['settle_cycles']}+{r['cycles']}"
            fk = f" {r['peak_force_kn']:6.2f}" if "peak_force_kn" in r else ""
            flag = " !" if any(not c["ok"] for c in r["limits"]) else ""
            out.append(f"{i:>2} {r['name']:<18} {r['amplitude_mm']:7.4g} "
                       f"{r['frequency_hz']:7.4g} {r['velocity_mms']:8.4g} {cyc:>9} "
                       f"{r['duration_s']:8.1f}{fk}  {', '.join(r['exposes']) or '-'}{flag}")
        if self.rig is None:
            return "\n".join(out)
        bad, checks = self.violations, self.checks
        if bad:
            out.append(f"\n{len(bad)} limit violation(s) on rig {self.rig.name}:")
            out += [f"  {c.test}: {c.quantity} {c.value:.4g} {c.unit} > limit {c.limit:.4g} "
                    f"{c.unit} (over by {-c.margin:.4g} {c.unit}, {-c.margin_pct:.1f} %)"
                    for c in bad]
        else:
            tight = min(checks, key=lambda c: c.margin_pct) if checks else None
            out.append(f"\nall tests within the limits of rig {self.rig.name}" +
                       (f"; tightest: {tight.test} {tight.quantity} {tight.value:.4g} of "
                        f"{tight.limit:.4g} {tight.unit} ({tight.margin_pct:.1f} % margin)"
                        if tight else ""))
        return "\n".join(out)
