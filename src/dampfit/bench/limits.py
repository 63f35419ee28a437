"""Actuator and rig limits, checked test by test with the margin to each limit.

Quantities per test (peak values): stroke |mean| + A [mm], velocity 2 pi f A [mm/s],
acceleration (2 pi f)^2 A [m/s^2], force [kN] (predicted from a damper model by simulating the
test, or given), hydraulic flow = actuator piston area x velocity [l/min], frequency [Hz].
A limit left as None is not checked.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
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
