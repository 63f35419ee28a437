r"""Test planning: sinusoidal cycles, tests and ordered plans (EN 13802 style).

A sinusoidal cycle :math:`x = x_m + A \sin(2\pi f t)` is defined by any two of amplitude A [m],
frequency f [Hz] and peak velocity v = 2 pi f A [m/s].  A test is a cycle run for
``ramp_cycles`` of smooth amplitude ramp-in, ``settle_cycles`` at full amplitude that are
recorded but not evaluated, ``cycles`` evaluated cycles and ``ramp_cycles`` of ramp-out, around
an optional mean position.  A plan is an ordered list of tests with pauses between them.

The amplitude ramp is a raised cosine :math:`E(s) = (1 - \cos \pi s)/2` over the ramp, so the
envelope and its slope are continuous: the drive never steps in velocity.
"""
from __future__ import annotations

from dampfit.common.errors import InputError

import math
from dataclasses import dataclass, field, replace


class PlanError(InputError):
    """A test or plan is not physically meaningful (message names the test and the field)."""


@dataclass(frozen=True)
class Cycle:
    """A sinusoidal cycle, SI units: amplitude [m], frequency [Hz], velocity [m/s] (peak).

    Build it from any two quantities with :meth:`of`; ``defined_by`` remembers which two were
    given, so that a plan file writes back exactly what the user wrote."""

    amplitude: float
    frequency: float
    velocity: float
    defined_by: tuple[str, str] = ("amplitude", "frequency")

    @classmethod
    def of(cls, amplitude: float | None = None, frequency: float | None = None,
           velocity: float | None = None, where: str = "cycle") -> Cycle:
        """A sine cycle from any two of amplitude, frequency and peak velocity (v = 2 pi f A).

        Parameters
        ----------
        amplitude : float, optional
            Amplitude A [m] (half of peak-to-peak).
        frequency : float, optional
            Frequency f [Hz].
        velocity : float, optional
            Peak velocity v [m/s].
        where : str
            What to name in an error message (the test, the plan file's table).

        Returns
        -------
        Cycle
            With the third quantity computed and ``defined_by`` naming the two given.

        Raises
        ------
        PlanError
            Unless exactly two are given, each finite and positive.
        """
        given = {k: v for k, v in (("amplitude", amplitude), ("frequency", frequency),
                                   ("velocity", velocity)) if v is not None}
        if len(given) != 2:
            raise PlanError(f"{where}: give exactly two of amplitude, frequency and velocity "
                            f"(got {', '.join(given) or 'none'})")
        for k, v in given.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise PlanError(f"{where}: {k} must be a finite number, got {v!r}")
            if v <= 0:
                raise PlanError(f"{where}: {k} must be positive, got {v!r}")
        if amplitude is None:
            amplitude = velocity / (2 * math.pi * frequency)
        elif frequency is None:
            frequency = velocity / (2 * math.pi * amplitude)
        else:
            velocity = 2 * math.pi * frequency * amplitude
        order = ("amplitude", "frequency", "velocity")
        return cls(float(amplitude), float(frequency), float(velocity),
                   tuple(k for k in order if k in given))

    @property
    def period(self) -> float:
        """The period 1/f [s].

        Returns
        -------
        float
        """
        return 1.0 / self.frequency

    @property
    def acceleration(self) -> float:
        """Peak acceleration (2 pi f)^2 A [m/s^2]."""
        return (2 * math.pi * self.frequency) ** 2 * self.amplitude


@dataclass(frozen=True)
class TestSpec:
    """One excitation condition of a plan."""

    name: str
    cycle: Cycle
    cycles: int = 3              # evaluated cycles
    ramp_cycles: float = 1.0     # ramp-in and ramp-out, each
    settle_cycles: int = 1       # recorded at full amplitude, not evaluated
    mean: float = 0.0            # mean position [m] (0 = mid-stroke)
    exposes: tuple[str, ...] = ()  # effects (ARCHITECTURE.md section 5) this test exposes
    group: str = ""
    note: str = ""

    __test__ = False  # not a pytest class

    def __post_init__(self) -> None:
        w = f"test {self.name!r}"
        if not self.name:
            raise PlanError("a test needs a name")
        if not (isinstance(self.cycles, int) and self.cycles >= 1):
            raise PlanError(f"{w}: cycles must be a whole number >= 1, got {self.cycles!r}")
        if not (isinstance(self.settle_cycles, int) and self.settle_cycles >= 0):
            raise PlanError(f"{w}: settle_cycles must be a whole number >= 0")
        if not (math.isfinite(self.ramp_cycles) and self.ramp_cycles >= 0):
            raise PlanError(f"{w}: ramp_cycles must be >= 0")
        if not math.isfinite(self.mean):
            raise PlanError(f"{w}: mean position must be finite")

    @property
    def amplitude(self) -> float:
        """Amplitude A [m] of the test's cycle.

        Returns
        -------
        float
        """
        return self.cycle.amplitude

    @property
    def frequency(self) -> float:
        """Frequency f [Hz] of the test's cycle.

        Returns
        -------
        float
        """
        return self.cycle.frequency

    @property
    def velocity(self) -> float:
        """Peak velocity 2 pi f A [m/s] of the test's cycle.

        Returns
        -------
        float
        """
        return self.cycle.velocity

    @property
    def total_cycles(self) -> float:
        """All cycles the test runs: two ramps, the settle cycles and the evaluated ones.

        Returns
        -------
        float
        """
        return 2 * self.ramp_cycles + self.settle_cycles + self.cycles

    @property
    def duration(self) -> float:
        """Run time of the test [s] (ramps, settle and evaluated cycles)."""
        return self.total_cycles / self.frequency

    def phases(self) -> list[tuple[str, float, float]]:
        """(phase, start, end) in seconds from the start of the test."""
        T = self.cycle.period
        out, t = [], 0.0
        for name, n in (("ramp_in", self.ramp_cycles), ("settle", self.settle_cycles),
                        ("evaluated", self.cycles), ("ramp_out", self.ramp_cycles)):
            if n > 0:
                out.append((name, t, t + n * T))
                t += n * T
        return out

    def with_(self, **kw) -> TestSpec:
        """A copy with some fields replaced (``dataclasses.replace``).

        Parameters
        ----------
        **kw
            Field names and their new values.

        Returns
        -------
        TestSpec
        """
        return replace(self, **kw)


@dataclass(frozen=True)
class Plan:
    """An ordered characterisation programme."""

    name: str
    tests: tuple[TestSpec, ...]
    pause: float = 5.0           # pause between tests [s] (the drive moves to the next mean)
    sample_rate: float = 1000.0  # bench sample rate [Hz]
    description: str = ""
    source: str = ""             # where the numbers come from (paper, standard)
    printed: tuple = field(default=(), compare=False)  # the published table, for presets

    def __post_init__(self) -> None:
        if not self.tests:
            raise PlanError(f"plan {self.name!r} has no tests")
        names = [t.name for t in self.tests]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise PlanError(f"plan {self.name!r}: test names must be unique, repeated: "
                            f"{', '.join(sorted(dup))}")
        if not (self.pause >= 0 and math.isfinite(self.pause)):
            raise PlanError(f"plan {self.name!r}: pause must be >= 0 s")
        if not (self.sample_rate > 0 and math.isfinite(self.sample_rate)):
            raise PlanError(f"plan {self.name!r}: sample rate must be positive")
        for t in self.tests:
            # at least 20 samples per cycle so that a cycle is a cycle
            if self.sample_rate < 20 * t.frequency:
                raise PlanError(f"test {t.name!r}: {t.frequency:g} Hz needs a sample rate of at "
                                f"least {20 * t.frequency:g} Hz (plan has {self.sample_rate:g})")

    @property
    def duration(self) -> float:
        """Total run time [s]: tests plus the pauses between them."""
        return sum(t.duration for t in self.tests) + self.pause * (len(self.tests) - 1)

    def schedule(self) -> list[tuple[TestSpec, float, float]]:
        """(test, start, end) of each test in plan time [s]."""
        out, t0 = [], 0.0
        for t in self.tests:
            out.append((t, t0, t0 + t.duration))
            t0 += t.duration + self.pause
        return out
