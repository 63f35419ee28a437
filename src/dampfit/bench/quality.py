"""Data-quality checks of a conditioned test: what a test engineer looks at before trusting it.

Each check adds a plain sentence to ``test.quality`` when it finds something, and a number to
the returned dict in any case.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from dampfit.bench.campaign import Test
from dampfit.bench.condition import noise_sigma


def clip_run(y: np.ndarray, value: float) -> tuple[int, bool]:
    """The longest run of samples at ``value`` (an extreme of y), and whether the signal
    *arrives* at it like a clipped one: a saturated channel reaches its limit with a step of
    several quanta (the signal would have gone on), a smooth extreme recorded with a coarse
    quantum (a flat-topped damper force on a CAN signal of 10 N per bit) only with one or two.
    The quantum is the smallest step of the channel.

    Parameters
    ----------
    y : ndarray
        The channel.
    value : float
        Its extreme (max or min).

    Returns
    -------
    (int, bool)
        The longest run at the value (samples) and whether the signal arrives at it in steps
        larger than two quanta (over the runs of 5 samples or more).
    """
    y = np.ascontiguousarray(y, dtype=float)
    tol = 1e-12 * max(1.0, abs(value))
    longest, quantum, into = _runs_at(y, float(value), tol)
    if longest == 0:
        return 0, False
    arrives = into.size > 0 and float(np.median(into)) > 2.0 * quantum
    return int(longest), bool(arrives)


@njit(cache=True, nogil=True)
def _runs_at(y, value, tol):
    """One pass: the longest run with |y - value| <= tol, the smallest step above tol (the
    quantum; 0 if none) and |y - value| just outside every run of 5 samples or more."""
    n = y.shape[0]
    longest = 0
    quantum = np.inf
    into = np.empty(2 * (n // 5 + 1))
    k = 0
    start = -1
    for i in range(n):
        if i > 0:
            st = abs(y[i] - y[i - 1])
            if st > tol and st < quantum:
                quantum = st
        at = abs(y[i] - value) <= tol
        if at and start < 0:
            start = i
        if start >= 0 and (not at or i == n - 1):
            end = i + 1 if at else i          # the run is [start, end)
            run = end - start
            if run > longest:
                longest = run
            if run >= 5:
                if start - 1 >= 0:
                    into[k] = abs(y[start - 1] - value)
                    k += 1
                if end < n:
                    into[k] = abs(y[end] - value)
                    k += 1
            start = -1
    if quantum == np.inf:
        quantum = 0.0
    return longest, quantum, into[:k]


def assess(test: Test) -> dict:
    """Data-quality checks of a test; findings in words are appended to ``test.quality``.

    Checks the time base (sample-rate jitter over 1 %, dropouts longer than 2.5 sample
    periods), clipping of force and displacement (a flat run of 5 samples or more at an extreme
    that the signal arrives at in steps larger than two quanta), the noise of force and
    displacement, and over the evaluated cycles the drift of mean force, mean position and
    temperature.

    Parameters
    ----------
    test : Test
        A conditioned test (changed in place: ``quality`` notes).

    Returns
    -------
    dict
        ``sample_rate_hz``, ``sample_jitter_pct``, ``gaps``, ``longest_gap_s``,
        ``force_noise_n``, ``displacement_noise_mm``, ``sign_inverted``, and when they apply
        ``force_clipped``, ``displacement_clipped``, ``force_drift_n``, ``position_drift_mm``,
        ``temperature_rise_k``.
    """
    q: dict = {}
    notes = test.quality
    t = test.t
    dt = np.diff(t)
    med = float(np.median(dt))
    q["sample_rate_hz"] = 1.0 / med
    jitter = float(np.std(dt) / med)
    q["sample_jitter_pct"] = 100 * jitter
    if jitter > 0.01:
        notes.append(f"sample-rate jitter {100 * jitter:.1f} % of the period")
    gaps = dt > 2.5 * med
    q["gaps"] = int(gaps.sum())
    q["longest_gap_s"] = float(dt.max()) if gaps.any() else 0.0
    if gaps.any():
        notes.append(f"{int(gaps.sum())} dropout(s) in the time base, longest "
                     f"{dt.max() * 1e3:.1f} ms")
    s = test.steady()
    hi, lo = np.percentile(s.force, [99.5, 0.5])  # one partition for both (the same numbers)
    amp_f = 0.5 * float(hi - lo)
    for ch, y, unit, scale in (("force", test.force, "N", 1.0),
                               ("displacement", test.x, "mm", 1e3)):
        for name, val in (("max", y.max()), ("min", y.min())):
            run, arrives = clip_run(y, val)
            if run >= 5 and arrives:
                notes.append(f"{ch} clipped at its {name} {val * scale:.4g} {unit} "
                             f"({run} samples in a row): saturation?")
                q[f"{ch}_clipped"] = True
    nf = noise_sigma(test.force)
    nx = noise_sigma(test.x)
    q["force_noise_n"] = nf
    q["displacement_noise_mm"] = nx * 1e3
    if amp_f > 0 and nf > 0.05 * amp_f:
        notes.append(f"force noise {nf:.3g} N is {100 * nf / amp_f:.0f} % of the force amplitude")
    # drift: mean force and position of the first and last evaluated cycle
    if test.nominal is not None and len(s.t) > 10:
        T = 1.0 / test.nominal.frequency
        first = s.t <= s.t[0] + T
        last = s.t >= s.t[-1] - T
        dF = float(s.force[last].mean() - s.force[first].mean())
        dX = float(s.x[last].mean() - s.x[first].mean())
        q["force_drift_n"] = dF
        q["position_drift_mm"] = dX * 1e3
        if amp_f > 0 and abs(dF) > 0.02 * amp_f:
            notes.append(f"mean force drifts by {dF:+.3g} N over the evaluated cycles "
                         f"({100 * dF / amp_f:+.1f} % of the amplitude)")
        if abs(dX) > 0.02 * test.nominal.amplitude:
            notes.append(f"mean position drifts by {dX * 1e3:+.3g} mm over the evaluated cycles")
        if test.temperature is not None:
            dT = float(s.temperature[last].mean() - s.temperature[first].mean())
            q["temperature_rise_k"] = dT
            if abs(dT) > 2.0:
                notes.append(f"temperature changes by {dT:+.1f} K over the evaluated cycles")
    q["sign_inverted"] = bool(test.meta.get("sign_inverted", False))
    return q
