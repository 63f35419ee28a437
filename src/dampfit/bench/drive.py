r"""Drive signals: the displacement time history a plan asks of the actuator.

Each test is :math:`x(t) = x_m + E(t)\,A \sin(2\pi f t)` with t from the start of the test and an
envelope E that rises as a raised cosine over the ramp-in, stays at 1, and falls the same way over
the ramp-out.  Since E and dE/dt are continuous, the velocity never steps.  Between tests the
actuator holds, and moves to the next test's mean position along a raised cosine lasting the
pause (so a plan with different mean positions has no velocity step either).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dampfit.common.output import atomic_write

from dampfit.bench.plan import Plan, TestSpec


def envelope(tt: np.ndarray, test: TestSpec) -> np.ndarray:
    """Amplitude envelope 0..1 of one test at times tt [s] from the test start."""
    T = test.cycle.period
    tr = test.ramp_cycles * T
    dur = test.duration
    e = np.ones_like(tt)
    if tr > 0:
        up = tt < tr
        e[up] = 0.5 * (1 - np.cos(np.pi * tt[up] / tr))
        down = tt > dur - tr
        e[down] = 0.5 * (1 - np.cos(np.pi * (dur - tt[down]) / tr))
    e[(tt < 0) | (tt > dur)] = 0.0
    return e


def test_signal(tt: np.ndarray, test: TestSpec) -> np.ndarray:
    """Displacement [m] of one test at times tt [s] from its start."""
    return test.mean + envelope(tt, test) * test.amplitude * np.sin(
        2 * np.pi * test.frequency * tt)


test_signal.__test__ = False  # not a pytest function


@dataclass(frozen=True)
class Segment:
    """One phase of one test in plan time."""

    test_index: int
    test: str
    phase: str           # ramp_in, settle, evaluated, ramp_out
    start: float         # s
    end: float           # s


@dataclass
class Drive:
    """A sampled drive: time [s], displacement [m], and the segment table."""

    plan: Plan
    t: np.ndarray
    x: np.ndarray
    segments: list[Segment]
    test_windows: list[tuple[int, float, float]]  # (test index, start, end) [s]

    def test_slice(self, i: int) -> slice:
        """The samples of one test of the plan.

        Parameters
        ----------
        i : int
            Position of the test in ``test_windows``.

        Returns
        -------
        slice
            Into ``t`` and ``x``: the samples from the test's start to its end [s], both included.
        """
        _, a, b = self.test_windows[i]
        ia = int(np.searchsorted(self.t, a - 1e-9))
        ib = int(np.searchsorted(self.t, b + 1e-9, side="right"))
        return slice(ia, ib)


def build_drive(plan: Plan, sample_rate: float | None = None, tests: list[int] | None = None,
                lead_in: float = 0.0) -> Drive:
    """Sample the whole plan (or the listed tests, in order) at the bench sample rate."""
    fs = float(sample_rate or plan.sample_rate)
    chosen = list(range(len(plan.tests))) if tests is None else list(tests)
    windows, segments = [], []
    t0 = lead_in
    for k, i in enumerate(chosen):
        test = plan.tests[i]
        t0 = math.ceil(t0 * fs - 1e-6) / fs  # a test starts on a sample
        windows.append((i, t0, t0 + test.duration))
        for phase, a, b in test.phases():
            segments.append(Segment(i, test.name, phase, t0 + a, t0 + b))
        t0 += test.duration + (plan.pause if k < len(chosen) - 1 else 0.0)
    n = int(math.floor(t0 * fs + 1e-9)) + 1
    t = np.arange(n) / fs
    x = np.full(n, plan.tests[chosen[0]].mean)
    for k, (i, a, b) in enumerate(windows):
        test = plan.tests[i]
        sel = (t >= a) & (t <= b)
        x[sel] = test_signal(t[sel] - a, test)
        if k + 1 < len(windows):  # hold, then move to the next mean during the pause
            j, a2, _ = windows[k + 1]
            m0, m1 = test.mean, plan.tests[j].mean
            gap = (t > b) & (t < a2)
            s = (t[gap] - b) / max(a2 - b, 1e-12)
            x[gap] = m0 + (m1 - m0) * 0.5 * (1 - np.cos(np.pi * s))
    return Drive(plan, t, x, segments, windows)


def write_drive_csv(drive: Drive, path, force: bool = False):
    """CSV: ``time_s,displacement_mm`` (no comment line: it reads with pandas.read_csv and no
    options; the plan is saved with ``--save``)."""
    lines = ["time_s,displacement_mm"]
    lines += [f"{a:.6f},{b * 1e3:.6f}" for a, b in zip(drive.t, drive.x)]
    return atomic_write(path, "\n".join(lines) + "\n", force=force)


def write_drive_profile(drive: Drive, path, force: bool = False):
    """Tab-separated text profile for a controller: names row, units row, data."""
    lines = ["Time\tDisplacement", "s\tmm"]
    lines += [f"{a:.6f}\t{b * 1e3:.6f}" for a, b in zip(drive.t, drive.x)]
    return atomic_write(path, "\n".join(lines) + "\n", force=force)


def segment_table(drive: Drive) -> list[dict]:
    """The drive's segments as table rows, one per phase of each test (ramp_in, settle,
    evaluated, ramp_out).

    Parameters
    ----------
    drive : Drive
        A sampled drive.

    Returns
    -------
    list of dict
        ``test``, ``phase``, ``start_s``, ``end_s`` [s], and the test's ``amplitude_mm``,
        ``frequency_hz``, ``velocity_mms`` and ``mean_mm``.
    """
    rows = []
    for s in drive.segments:
        test = drive.plan.tests[s.test_index]
        rows.append({"test": s.test, "phase": s.phase, "start_s": round(s.start, 6),
                     "end_s": round(s.end, 6), "amplitude_mm": test.amplitude * 1e3,
                     "frequency_hz": test.frequency, "velocity_mms": test.velocity * 1e3,
                     "mean_mm": test.mean * 1e3})
    return rows


def write_segment_table(drive: Drive, path, force: bool = False):
    """Write the segment table (:func:`segment_table`) as CSV, atomically.

    Parameters
    ----------
    drive : Drive
        A sampled drive.
    path : str or Path
        Output file (``plan --segments``).
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path
        The path written.
    """
    rows = segment_table(drive)
    cols = list(rows[0])
    lines = [",".join(cols)] + [",".join(f"{r[c]}" if not isinstance(r[c], float) else
                                         f"{r[c]:.9g}" for c in cols) for r in rows]
    return atomic_write(path, "\n".join(lines) + "\n", force=force)
