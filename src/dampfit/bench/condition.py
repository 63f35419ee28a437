r"""Conditioning: raw records into the tests of a :class:`~dampfit.bench.campaign.Campaign`.

1. **Pieces.** A record is cut at gaps in its time base (an interval longer than 5 median
   sample periods): nothing is interpolated across a gap.
2. **Cycles.** Turning points of the displacement are found with a hysteresis band (a reversal
   counts once the signal has come back by more than h from its running extreme; h is 8 times
   the noise, estimated from the median absolute second difference, and at least 0.1 % of the
   stroke).  Consecutive half-cycles are half-periods of the excitation.
3. **Tests.** Half-cycles of equal amplitude (within 3 %) and duration (within 8 %: a crank
   rig's speed wanders) form a steady group; a
   group of at least ``min_cycles`` whole cycles (default one: a slow test of 16 s per cycle
   is often run for three cycles, one of them the ramp) is a test.  The half-cycles before and
   after it
   with the same duration and smaller amplitude are its ramp-in and ramp-out; up to one period of
   the rest before the ramp is kept so that a simulation starts from rest.  Pauses, moves
   between mean positions and anything else non-periodic are dropped and reported.
4. **Evaluated cycles.** By default the ramps and the first ``settle_cycles`` steady cycles are
   not evaluated (they stay in the test, so that a simulation of it starts from the right
   state); ``keep_ramps`` evaluates the whole test.  The evaluated window always holds whole
   cycles, from turning point to turning point.
5. **Excitation.** Amplitude = half the median peak-to-peak of the evaluated cycles; frequency
   by least squares of a sine refined around the half-cycle estimate; mean position likewise.
   The test's velocity is 2 pi f A, unless the median speed at mid-stroke (where the F-v
   reading is taken) differs from it by more than 3 %: a stroke that is not a sine (a dyno's
   constant-velocity triangles, a crank), whose measured speed is then used, and said.
6. **Mean position.** Displacement is referred to mid-stroke: the median of the test means of a
   file (``mid`` overrides it).
7. **Sign.** A passive damper dissipates: the loop work over the evaluated cycles is positive.
   A negative one means an inverted sign convention; it is judged per file (all its tests
   together, each normalised by its force range x stroke), reported, and the force is flipped
   unless ``sign_fix`` is False.  A single test whose loop has the other sign than its file is
   reported, not flipped (a nearly elastic fast test under a channel delay can do that).  An
   inverted sign mirrors the whole complex stiffness, storage part included: a file whose loop
   work is negative while its force is in phase with the displacement (a positive storage
   part) lags by more than a quarter period - a delay or filter in the force channel on top of
   the series spring's lag, as in fast tests - and is left as recorded, and said.  A
   file that dissipates almost nothing (mean loop work under 1 % of force range x stroke per
   cycle, a loss angle under 0.7 deg: a spring, the rig's calibration) is not judged: its sign
   is left as recorded, and said.
8. **Derivatives.** Velocity from the displacement after a zero-phase Butterworth low-pass at
   25 times the test frequency (at most 0.4 of the sample rate); acceleration likewise at 6
   times the test frequency (twice differentiated, the noise would swamp it above).
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from dampfit.bench.dsp import fminbound, lowpass
from dampfit.models import units as U
from dampfit.common.notes import Note, kind_of
from dampfit.models.signals import loop_work

from dampfit.bench.campaign import (Campaign, Excitation, OperatingPoint, Test, control_from_name,
                       number_duplicates, parse_control)
from dampfit.bench.record import IngestError, RawRecord
import itertools

# below this mean loop work per cycle (over force range x stroke) a file's sign is not judged
SIGN_MIN_WORK = 0.01
# a mid-stroke speed this far (relative) from 2 pi f A: not a sinusoidal stroke
NON_SINE = 0.03


@dataclass
class ConditionOptions:
    """How raw records are cut into tests and conditioned (``dampfit ingest`` flags).

    Parameters
    ----------
    keep_ramps : bool
        Keep the ramps at the start and end of a test.
    settle_cycles : int
        Cycles after the ramp dropped as settling.
    min_cycles : int
        Whole steady cycles a test needs after its ramp.
    keep_cycles : int
        Settle cycles are dropped only while this many remain.
    sign_fix : bool
        Flip the force of a file whose loop work is negative (an inverted convention).
    mid : float, optional
        Mid-stroke position [m] in the raw record; None: found from the record.
    keep_mean : bool
        Keep the raw displacement (no mean removal).
    tolerance : float
        Relative tolerance of half-cycle durations within one steady group.
    amplitude_tolerance : float
        Relative tolerance of half-cycle amplitudes within one steady group.
    gap_factor : float
        A sample interval longer than this times the median one is a gap.
    names : list of str, optional
        Test names to use, in order (from a plan or manifest).
    control : str, optional
        The control input stated for every test (``"0.87V"``).
    """
    keep_ramps: bool = False
    settle_cycles: int = 1
    min_cycles: int = 1                # whole steady cycles a test needs (after the ramp)
    keep_cycles: int = 1               # settle cycles are dropped only while this many remain
    sign_fix: bool = True
    mid: float | None = None           # mid-stroke position [m] in the raw record; None: auto
    keep_mean: bool = False            # keep the raw displacement (no mean removal)
    tolerance: float = 0.08            # half-cycle duration tolerance in a steady group
    amplitude_tolerance: float = 0.03  # half-cycle amplitude tolerance in a steady group
    gap_factor: float = 5.0            # a sample interval longer than this x median is a gap
    names: list[str] | None = None     # test names to use, in order (e.g. from a manifest)
    control: str | None = None         # the control input stated for every test ("0.87V")


# a steady test's rising and falling half-cycles may differ this much in duration (relative
# to their mean), each direction repeating within the cycle tolerance: a shaking table's or a
# crank's stroke (Labcontrol's MR damper: ~12 %); said in the test's quality beyond the tolerance
ASYMMETRY_MAX = 0.35
# a control channel varying by more than this (std / |mean|) over a test: not one operating point
CONTROL_SPREAD = 0.05


def stated_control(rec: RawRecord, opts: ConditionOptions) -> tuple[OperatingPoint | None, str]:
    """The control input of a record without a control channel: the --control flag, else
    what the lab logged of the file (a test matrix's row, the lab's name pattern:
    ``rec.meta["facts"]``), else what the file name states (mr_0.87V_...); and a note saying
    where it came from."""
    named = control_from_name(rec.source)
    facts = rec.meta.get("facts")
    logged = getattr(facts, "control", None)
    if opts.control is not None:
        v, q = parse_control(opts.control)
        note = f"control input {opts.control} for every test (--control)"
        if logged is not None and not math.isclose(logged[0], v, rel_tol=1e-3):
            note += f"; {facts.where} says {logged[2]}"
        elif named is not None and not math.isclose(named[0], v, rel_tol=1e-3):
            note += f"; the file name says {named[2]}"
        return OperatingPoint(v, q, 0.0, "--control"), note
    if logged is not None:
        v, q, written = logged
        op = OperatingPoint(v, q, 0.0, facts.where)
        note = f"control input {op.label()} ({written}, {facts.where}); no control channel"
        if named is not None and (named[1] != q or not math.isclose(named[0], v, rel_tol=1e-3,
                                                                     abs_tol=1e-9)):
            note += f"; the file name says {named[2]}"
        return op, note
    if named is not None:
        v, q, tok = named
        op = OperatingPoint(v, q, 0.0, f"file name ({tok})")
        return op, (f"control input {op.label()} from the file name ({tok!r}); no control "
                    "channel")
    return None, ""


@njit(cache=True)
def turning_points(x, h):
    """Indices of alternating extrema of x with hysteresis h (rainflow-style peak picking)."""
    n = x.shape[0]
    out = np.empty(n, dtype=np.int64)
    k = 0
    if n < 3:
        return out[:0]
    imax = 0
    imin = 0
    direction = 0  # +1 looking for a max, -1 looking for a min
    for i in range(1, n):
        if direction >= 0:
            if x[i] > x[imax]:
                imax = i
            if direction == 0 and x[i] < x[imin]:
                imin = i
            if direction == 0:
                if x[imax] - x[imin] > h:
                    if imax > imin:
                        out[k] = imin
                        k += 1
                        direction = 1
                    else:
                        out[k] = imax
                        k += 1
                        direction = -1
                        imin = i
                continue
            if x[imax] - x[i] > h:
                out[k] = imax
                k += 1
                direction = -1
                imin = i
        else:
            if x[i] < x[imin]:
                imin = i
            if x[i] - x[imin] > h:
                out[k] = imin
                k += 1
                direction = 1
                imax = i
    return out[:k]


# the cap of a turning point fitted for its time: the samples within this fraction of the
# smaller neighbouring stroke of the extreme
CAP_FRACTION = 0.15
# the fit's vertex is taken only where the cap is the two parabolas within twice the noise
# plus this fraction of the stroke (a sine's cap departs from them by 6e-4 of the stroke at
# CAP_FRACTION): a reversal of another shape (a slow creep into a sharp turn, as the
# Labcontrol rig's) keeps the time of its extreme sample
CAP_MISFIT = 1e-3
# at most about this many samples of a cap are fitted (every k-th of a longer one)
CAP_SAMPLES = 40


@njit(cache=True)
def _solve_small(a, b, k):
    """b := the solution of a[:k, :k] y = b[:k] (Gaussian elimination with partial pivoting,
    in place: no allocation, no LAPACK call, for the cap fit's 3 and 4 unknowns).  False
    where a is singular."""
    for c in range(k):
        piv = c
        for r in range(c + 1, k):
            if abs(a[r, c]) > abs(a[piv, c]):
                piv = r
        if a[piv, c] == 0.0:
            return False
        if piv != c:
            for j in range(k):
                a[c, j], a[piv, j] = a[piv, j], a[c, j]
            b[c], b[piv] = b[piv], b[c]
        for r in range(c + 1, k):
            f = a[r, c] / a[c, c]
            for j in range(c, k):
                a[r, j] -= f * a[c, j]
            b[r] -= f * b[c]
    for c in range(k - 1, -1, -1):
        acc = b[c]
        for j in range(c + 1, k):
            acc -= a[c, j] * b[j]
        b[c] = acc / a[c, c]
    return True


@njit(cache=True)
def _cap_fit(t, x, i, lo, hi, stride):
    """Gauss-Newton fit of x = x0 + aL min(s - s0, 0)^2 + aR max(s - s0, 0)^2 (s = t - t[i])
    to every ``stride``-th sample of lo..hi: a reversal whose two sides may curve differently
    (a crank's).  Returns s0 and the RMS of the fit's residual, or nan (and inf) when it does
    not converge inside the cap."""
    n = (hi - lo) // stride + 1
    s0 = 0.0
    p = np.zeros(4)      # x0, aL, aR, s0
    g = np.empty(4)
    jtj = np.empty((4, 4))
    jtr = np.empty(4)
    # the first step: the linear fit of x0, aL, aR with s0 = 0; then Gauss-Newton on all four
    for it in range(8):
        k = 3 if it == 0 else 4
        jtj[:, :] = 0.0
        jtr[:] = 0.0
        for j in range(n):
            u = t[lo + j * stride] - t[i] - s0
            m = u if u < 0.0 else 0.0
            q = u if u > 0.0 else 0.0
            g[0] = 1.0
            g[1] = m * m
            g[2] = q * q
            g[3] = -2.0 * p[1] * m - 2.0 * p[2] * q
            r = x[lo + j * stride] - (p[0] + p[1] * m * m + p[2] * q * q)
            for a in range(k):
                jtr[a] += g[a] * r
                for c in range(k):
                    jtj[a, c] += g[a] * g[c]
        if not _solve_small(jtj, jtr, k):
            return np.nan, np.inf
        for c in range(k):
            p[c] += jtr[c]
        if k == 4:
            s0 = p[3]
            if not (t[lo] - t[i] < s0 < t[hi] - t[i]):
                return np.nan, np.inf
            if abs(jtr[3]) < 1e-6 * (t[hi] - t[lo]):
                break
    if p[1] * p[2] <= 0.0:          # both sides must curve the same way
        return np.nan, np.inf
    r2 = 0.0
    for j in range(n):
        u = t[lo + j * stride] - t[i] - s0
        m = u if u < 0.0 else 0.0
        q = u if u > 0.0 else 0.0
        r2 += (x[lo + j * stride] - (p[0] + p[1] * m * m + p[2] * q * q)) ** 2
    return s0, np.sqrt(r2 / n)


@njit(cache=True)
def turning_times(t, x, tp, sigma):
    """The times of the turning points ``tp`` refined below one sample: each reversal's cap
    (the samples within :data:`CAP_FRACTION` of the smaller neighbouring stroke of the extreme)
    fitted by a parabola on either side with a common vertex, whose time is the reversal's.
    The sample at the extreme of a noisy stroke is off the true reversal by up to
    ``sqrt(2 sigma / (A w^2))`` (1 ms of a 33 ms half-cycle at 15 Hz, 0.6 mm and a 2 um noise),
    enough to split one steady test in two; the fitted vertex is not.  Two curvatures, not one,
    so that a crank's reversal (its two sides curve differently) is not moved towards its
    gentler side.  Where a side has fewer than two samples, the fit fails, or the cap is not
    the two parabolas (its residual above ``2 sigma + CAP_MISFIT * stroke``), the sample's own
    time is kept.

    Parameters
    ----------
    t, x : ndarray
        Time [s] and displacement [m] of one contiguous piece.
    tp : ndarray of int64
        Indices of alternating extrema (:func:`turning_points`).
    sigma : float
        The displacement's white-noise RMS [m] (:func:`noise_sigma`).

    Returns
    -------
    ndarray
        The refined times [s], one per turning point.
    """
    m = tp.shape[0]
    out = np.empty(m)
    n = x.shape[0]
    for k in range(m):
        i = tp[k]
        out[k] = t[i]
        stroke = 1e300
        if k > 0:
            stroke = min(stroke, abs(x[i] - x[tp[k - 1]]))
        if k + 1 < m:
            stroke = min(stroke, abs(x[i] - x[tp[k + 1]]))
        if stroke == 1e300:
            continue
        band = CAP_FRACTION * stroke
        lo_lim = tp[k - 1] if k > 0 else 0
        hi_lim = tp[k + 1] if k + 1 < m else n - 1
        lo = i
        while lo - 1 > lo_lim and abs(x[lo - 1] - x[i]) <= band:
            lo -= 1
        hi = i
        while hi + 1 < hi_lim and abs(x[hi + 1] - x[i]) <= band:
            hi += 1
        if i - lo < 2 or hi - i < 2:
            continue
        # a slow test's cap holds thousands of samples: CAP_SAMPLES of them fix its vertex
        # as well (where a cap is that long, its samples are far apart in x from one another)
        s0, rms = _cap_fit(t, x, i, lo, hi, max(1, (hi - lo) // CAP_SAMPLES))
        if rms <= 2.0 * sigma + CAP_MISFIT * stroke:
            out[k] = t[i] + s0
    return out


def drop_small_reversals(x: np.ndarray, tp: np.ndarray, frac: float = 0.1) -> np.ndarray:
    """Remove reversal pairs whose half-cycle is smaller than ``frac`` of the median of the
    half-cycles around it (a stall or a glitch near a stroke end), keeping the larger
    extreme.  The first and last half-cycles (ramps from rest) are left alone."""
    tp = list(tp)
    changed = True
    while changed and len(tp) >= 4:
        changed = False
        amp = np.abs(np.diff(x[tp]))
        local = _local_medians(amp)
        small = np.flatnonzero(amp[1:len(amp) - 1] < frac * local[1:len(amp) - 1]) + 1
        for k in small[:1]:  # the first small half-cycle of this pass
                # tp[k], tp[k+1] bound the small half-cycle; tp[k-1]..tp[k+2] alternate
                is_max = x[tp[k]] > x[tp[k + 1]]
                a, b = tp[k], tp[k + 2]
                keep_first = (x[a] >= x[b]) if is_max else (x[a] <= x[b])
                drop = {tp[k + 1], b if keep_first else a}
                tp = [i for i in tp if i not in drop]
                changed = True
                break
    return np.asarray(tp, dtype=np.int64)


def _local_medians(amp: np.ndarray) -> np.ndarray:
    """median(amp[max(0, k - 3):k + 4]) for every k, the full windows of seven at once (the
    4th smallest of seven: the same number np.median gives window by window)."""
    n = len(amp)
    out = np.empty(n)
    if n >= 7:
        out[3:n - 3] = np.median(np.lib.stride_tricks.sliding_window_view(amp, 7), axis=1)
    for k in [*range(min(3, n)), *range(max(3, n - 3), n)]:
        out[k] = np.median(amp[max(0, k - 3):k + 4])
    return out


def _median_sorted(v: list) -> float:
    """np.median of the values in the sorted list v (the middle one, or the mean of the two
    middle ones, as np.median computes it)."""
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2.0


def gradient_of(t: np.ndarray):
    """``np.gradient(y, t, edge_order=2)`` for many y on one time base: the weights of the
    non-uniform three-point formula computed once, the arithmetic as numpy does it (so the
    same numbers).  Interior: y'_i = a y_{i-1} + b y_i + c y_{i+1} with
    a = -h2 / (h1 (h1 + h2)), b = (h2 - h1) / (h1 h2), c = h1 / (h2 (h1 + h2)),
    h1 = t_i - t_{i-1}, h2 = t_{i+1} - t_i; one-sided second order at the ends."""
    dx = np.diff(t)
    if len(t) < 3 or (np.diff(dx) == 0).all():  # uniform: numpy's scalar formula is fast
        return lambda y: np.gradient(y, t, edge_order=2)
    dx1, dx2 = dx[:-1], dx[1:]
    a = -(dx2) / (dx1 * (dx1 + dx2))
    b = (dx2 - dx1) / (dx1 * dx2)
    c = dx1 / (dx2 * (dx1 + dx2))
    h1, h2 = dx[0], dx[1]
    e0 = (-(2. * h1 + h2) / (h1 * (h1 + h2)), (h1 + h2) / (h1 * h2), - h1 / (h2 * (h1 + h2)))
    h1, h2 = dx[-2], dx[-1]
    e1 = ((h2) / (h1 * (h1 + h2)), - (h2 + h1) / (h1 * h2), (2. * h2 + h1) / (h2 * (h1 + h2)))

    def grad(y):
        y = np.asarray(y, dtype=float)
        out = np.empty_like(y)
        out[1:-1] = a * y[:-2] + b * y[1:-1] + c * y[2:]
        out[0] = e0[0] * y[0] + e0[1] * y[1] + e0[2] * y[2]
        out[-1] = e1[0] * y[-3] + e1[1] * y[-2] + e1[2] * y[-1]
        return out
    return grad


def noise_sigma(x: np.ndarray) -> float:
    """White-noise RMS from the median absolute second difference (robust to the signal)."""
    if len(x) < 5:
        return 0.0
    d2 = np.diff(x, 2)
    if not np.isfinite(d2).all():
        return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6.0))
    # np.median's numbers, on the one scratch array (partitioned in place, no copies)
    med = _median_in_place(d2)
    np.subtract(d2, med, out=d2)
    np.abs(d2, out=d2)
    return float(1.4826 * _median_in_place(d2) / math.sqrt(6.0))


def _median_in_place(a: np.ndarray) -> float:
    """The median of a finite 1-D array as np.median computes it, reordering ``a``."""
    k = a.size // 2
    if a.size % 2:
        a.partition(k)
        return a[k]
    a.partition([k - 1, k])
    return (a[k - 1] + a[k]) / 2.0


@dataclass
class Window:
    """One detected test inside a record piece (sample indices into the piece)."""

    start: int
    end: int
    steady_start: int
    steady_end: int
    eval_start: int
    eval_end: int
    ramp_in: int            # half-cycles
    ramp_out: int
    steady_half_cycles: int
    dropped: list[str] = field(default_factory=list)
    # median durations of the rising and the falling half-cycles of the steady part [s]
    half_durations: tuple[float, float] | None = None

    @property
    def asymmetry(self) -> float:
        """How much the rising and falling halves differ in duration, relative to their mean
        (0 for a sine)."""
        if not self.half_durations:
            return 0.0
        up, down = self.half_durations
        return abs(up - down) / (0.5 * (up + down))


def _pieces(t: np.ndarray, factor: float, cuts=()) -> list[slice]:
    if len(t) < 3:
        return [slice(0, len(t))]
    dt = np.diff(t)
    med = float(np.median(dt))
    cut = np.flatnonzero(dt > factor * med) + 1
    bounds = [0, *sorted(set(cut.tolist()) | {c for c in cuts if 0 < c < len(t)}), len(t)]
    return [slice(a, b) for a, b in itertools.pairwise(bounds) if b - a > 2]


def _half_cycle_groups(amp: np.ndarray, dur: np.ndarray, opts: ConditionOptions
                       ) -> list[tuple[int, int]]:
    """Consecutive half-cycles of equal amplitude and duration, as (first, end) index pairs
    into ``amp`` (half the stroke of each half-cycle) and ``dur`` (its duration)."""
    nh = len(amp)
    tol = opts.tolerance
    # group consecutive half-cycles of equal amplitude and duration.  A half-cycle belongs to
    # the group when its duration is within the tolerance of the group's median, or, for a
    # stroke whose rising and falling halves differ (a crank, a shaking table: Labcontrol's
    # by ~12 %), when the cycle it closes (with the half before it) is within the tolerance of
    # the group's median period and the half within the tolerance of the median of its
    # direction.  A
    # group that starts with two halves further apart than the tolerance must repeat them
    # (the third and fourth halves within the tolerance of the first and second), or it ends
    # after its first half (the second may be the first of the next test).
    # (the medians of the growing group from sorted lists: np.median of amp[s:i] and dur[s:i]
    # for every i was the hot spot of a long record, quadratic in its half-cycles)
    groups = []
    amps, durs = amp.tolist(), dur.tolist()
    s = 0
    while s < nh:
        sa, sd, sp = [amps[s]], [durs[s]], []
        par = ([durs[s]], [])            # the durations of each direction
        asym_start = False
        i = s + 1
        while i < nh:
            if abs(amps[i] / _median_sorted(sa) - 1) > opts.amplitude_tolerance:
                break
            md = _median_sorted(sd)
            ok = abs(durs[i] / md - 1) <= tol
            if i == s + 1:
                if not ok and abs(durs[i] / durs[s] - 1) <= ASYMMETRY_MAX:
                    ok = asym_start = True
            elif asym_start and i <= s + 3:
                ok = abs(durs[i] / durs[i - 2] - 1) <= tol
            elif not ok:
                ok = (abs((durs[i - 1] + durs[i]) / _median_sorted(sp) - 1) <= tol
                      and abs(durs[i] / _median_sorted(par[(i - s) % 2]) - 1) <= tol)
            if not ok:
                break
            bisect.insort(sa, amps[i])
            bisect.insort(sd, durs[i])
            bisect.insort(sp, durs[i - 1] + durs[i])
            bisect.insort(par[(i - s) % 2], durs[i])
            i += 1
        if asym_start and i - s < 4:
            groups.append((s, s + 1))
            s += 1
        else:
            groups.append((s, i))
            s = i
    return groups


# samples above which stroke_derivatives filters in two threads
PARALLEL_SAMPLES = 200_000


def stroke_derivatives(t: np.ndarray, x: np.ndarray, frequency: float):
    """The stroke's velocity and acceleration: zero-phase low-passes at 25 times the test
    frequency (at most 0.4 of the sample rate), the acceleration at 6 times it (differentiated
    twice, the displacement noise grows as f^2 and would swamp it in fast small tests).

    Parameters
    ----------
    t, x : ndarray
        Time [s] and displacement [m].
    frequency : float
        The test's frequency [Hz].

    Returns
    -------
    (ndarray, ndarray, float, float)
        Velocity [m/s], acceleration [m/s^2] and the two cut-offs [Hz].
    """
    cutoff = min(25.0 * frequency, 0.4 * (len(t) - 1) / (t[-1] - t[0]))
    grad = gradient_of(t)
    acc_cut = min(6.0 * frequency, cutoff)
    if len(x) < PARALLEL_SAMPLES:
        vel = grad(lowpass(t, x, cutoff))
        acc = grad(lowpass(t, grad(lowpass(t, x, acc_cut)), acc_cut))
        return vel, acc, cutoff, acc_cut
    # a long record: the velocity's filter in a second thread beside the acceleration's two
    # (the filters release the interpreter; the same numbers either way)
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=1) as pool:
        smooth = pool.submit(lowpass, t, x, cutoff)
        acc = grad(lowpass(t, grad(lowpass(t, x, acc_cut)), acc_cut))
        vel = grad(smooth.result())
    return vel, acc, cutoff, acc_cut


def find_tests(t: np.ndarray, x: np.ndarray, opts: ConditionOptions) -> tuple[list[Window],
                                                                              list[str]]:
    """Steady sinusoidal tests in one contiguous piece; also what was dropped."""
    notes = []
    if len(x) < 10:
        return [], ["piece too short"]
    hi, lo = np.percentile(x, [99.5, 0.5])  # one partition for both (the same numbers)
    rng = float(hi - lo)
    sigma = noise_sigma(x)
    h = max(8.0 * sigma, 1e-3 * rng, 1e-9)
    tp = drop_small_reversals(x, turning_points(np.ascontiguousarray(x), h))
    if len(tp) < 3:
        return [], [f"no cycles (fewer than 3 reversals larger than {h * 1e3:.3g} mm)"]
    amp = np.abs(np.diff(x[tp])) / 2.0
    # the half-cycles' durations from the refined reversal times (the samples' own are off
    # by the noise) for the grouping and the rising and falling halves; the ramps (a 25 %
    # tolerance) and the lead of rest before a test from the samples' own, as before
    dur_raw = np.diff(t[tp])
    dur = np.diff(turning_times(t, np.ascontiguousarray(x), tp, sigma))
    nh = len(amp)
    tol = opts.tolerance
    groups = _half_cycle_groups(amp, dur, opts)
    windows = []
    used_until = 0
    min_half = 2 * opts.min_cycles
    # a test is a sine the record resolves: at least 10 samples per cycle and an amplitude of
    # at least three hysteresis bands (quantisation or sample-and-hold noise in a pause forms
    # "periodic" half-cycles of a few micrometres at a few samples each)
    dt_med = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    steady = [(a, b) for a, b in groups if b - a >= min_half
              and float(np.median(dur_raw[a:b])) >= 5.0 * dt_med
              and float(np.median(amp[a:b])) >= 3.0 * h]
    for gi, (a, b) in enumerate(steady):
        ga, gd = float(np.median(amp[a:b])), float(np.median(dur_raw[a:b]))
        # ramps: adjacent half-cycles with the same duration and a smaller amplitude
        ra = a
        while ra - 1 >= 0 and abs(dur_raw[ra - 1] / gd - 1) <= 0.25 and amp[ra - 1] < ga * (1 + tol) \
                and tp[ra - 1] >= used_until:
            ra -= 1
        rb = b
        nxt = steady[gi + 1][0] if gi + 1 < len(steady) else nh
        while rb < nxt and abs(dur_raw[rb] / gd - 1) <= 0.25 and amp[rb] < ga * (1 + tol):
            rb += 1
        # even number of half cycles in the steady part: whole cycles
        nsteady = b - a
        if nsteady % 2:
            nsteady -= 1
        # settle cycles count from the end of the ramp: the half-cycle that straddles it (the
        # first full-amplitude reversal comes a quarter period after the ramp ends) is part of
        # the settling time.  They are dropped only while min_cycles evaluated cycles remain.
        settle = opts.settle_cycles
        while True:
            skip = max(0, 2 * settle - (1 if ra < a else 0)) if settle else 0
            n_eval = (b - a - skip) // 2
            if settle == 0 or n_eval >= max(opts.min_cycles, opts.keep_cycles):
                break
            settle -= 1
        ev_a = a + skip
        ev_b = ev_a + 2 * n_eval
        i_start = int(tp[ra])
        # keep up to one period of the rest before the test (the model starts at rest)
        lead = int(np.searchsorted(t, t[i_start] - 2 * gd))
        i_start = max(lead, used_until)
        i_end = int(tp[rb])
        w = Window(start=i_start, end=i_end, steady_start=int(tp[a]), steady_end=int(tp[a + nsteady]),
                   eval_start=int(tp[ev_a]), eval_end=int(tp[ev_b]), ramp_in=a - ra,
                   ramp_out=rb - b, steady_half_cycles=nsteady)
        # the rising and the falling halves' durations over the steady part
        rising = np.diff(x[tp[a:b + 1]]) > 0
        if rising.any() and (~rising).any():
            w.half_durations = (float(np.median(dur[a:b][rising])),
                                float(np.median(dur[a:b][~rising])))
        if settle:
            w.dropped.append(f"{settle} settle cycle(s) not evaluated")
        if settle < opts.settle_cycles:
            w.dropped.append(f"{opts.settle_cycles - settle} settle cycle(s) evaluated all the "
                             f"same: only {(b - a) // 2} steady cycle(s)")
        if ra < a:
            w.dropped.append(f"{(a - ra) / 2:g} ramp-in cycle(s) not evaluated")
        if rb > b:
            w.dropped.append(f"{(rb - b) / 2:g} ramp-out cycle(s) not evaluated")
        if opts.keep_ramps:
            w.eval_start, w.eval_end = int(tp[ra]), int(tp[rb - ((rb - ra) % 2)])
            w.dropped = []
        windows.append(w)
        used_until = i_end
    short = [(a, b) for a, b in groups if 2 <= b - a < min_half]
    if short:
        notes.append(f"{len(short)} periodic stretch(es) shorter than {opts.min_cycles} cycles "
                     "dropped")
    return windows, notes


SEARCH_SAMPLES = 100_000   # samples the frequency search of a long record runs on


def estimate_excitation(t: np.ndarray, x: np.ndarray, f0: float) -> Excitation:
    """Least-squares sine: frequency refined around f0, amplitude as half the peak-to-peak of
    the fundamental fit, mean position.

    The search interval is +-3 % of f0, narrowed to +-0.5 / T for a record of T seconds: the
    sum of squares against f has a main lobe about 1/T wide and side lobes beyond it, so a
    long record (a thousand cycles) searched over +-3 % lands on a side lobe.  f0 from the
    reversal times of many cycles is far closer than 0.5 / T already."""
    tt = t - t[0]
    span = max(float(tt[-1]), 1e-12)
    rel = min(0.03, 0.5 / (span * f0))

    xm = float(np.mean(x))
    # a long record is searched on every k-th sample (at least SEARCH_SAMPLES of them, over
    # the same span: the frequency's resolution is set by the span, not the density), then
    # the amplitude and mean are fitted on every sample at the frequency found
    k = max(1, len(tt) // SEARCH_SAMPLES)
    ts, xcs = tt[::k], x[::k] - xm
    full_t, full_xc = tt, x - xm
    tt, xc = ts, xcs
    n = len(tt)

    # work arrays for every evaluation (a long record: no fresh 16 MB arrays per frequency)
    sn, cs, res = np.empty(n), np.empty(n), np.empty(n)

    def fit(f):
        # normal equations of [1, sin, cos] (3 x 3): no n x 3 matrix for a long record
        w = 2 * np.pi * f
        np.multiply(w, tt, out=sn)  # the phase w t, then its cosine and sine
        np.cos(sn, out=cs)
        np.sin(sn, out=sn)
        ss, cc, sc = sn @ sn, cs @ cs, sn @ cs
        s1, c1 = sn.sum(), cs.sum()
        A = np.array([[n, s1, c1], [s1, ss, sc], [c1, sc, cc]])
        rhs = np.array([xc.sum() if k > 1 else 0.0, sn @ xc, cs @ xc])
        c = np.linalg.solve(A, rhs)
        # r = xc - c0 - c1 sin - c2 cos, in place (the same operations in the same order)
        np.subtract(xc, c[0], out=res)
        np.multiply(sn, c[1], out=sn)
        np.subtract(res, sn, out=res)
        np.multiply(cs, c[2], out=cs)
        np.subtract(res, cs, out=res)
        out = np.array([c[0] + xm, c[1], c[2]]), float(res @ res)
        seen[f] = out[0]
        return out

    seen: dict[float, np.ndarray] = {}  # the coefficients at each frequency tried
    f = fminbound(lambda f: fit(f)[1], (1 - rel) * f0, (1 + rel) * f0,
                  xatol=f0 * min(1e-7, rel * 1e-3))
    if k == 1:
        c = seen[f] if f in seen else fit(f)[0]
    else:
        tt, xc, n = full_t, full_xc, len(full_t)
        sn, cs, res = np.empty(n), np.empty(n), np.empty(n)
        c = fit(f)[0]
    return Excitation(amplitude=float(np.hypot(c[1], c[2])), frequency=f,
                      velocity=float(2 * np.pi * f * np.hypot(c[1], c[2])), mean=float(c[0]))


@dataclass
class _FileContext:
    """What every test of one record shares: the options, the record's notes, where its
    control input comes from, its mid-stroke position and its force sign judgement."""

    rec: RawRecord
    opts: ConditionOptions
    warnings: list
    notes: list
    op_stated: object = None
    c_q: str | None = None
    c_col: str | None = None
    mid: float = 0.0
    judged: bool = False
    lagging: bool = False
    inverted: bool = False
    n_tests: int = 0


def _control_source(ctx: _FileContext) -> None:
    """Where the record's control input comes from: the file's channel (checked against what
    the lab's facts and ``--control`` state) or the stated operating point."""
    rec, opts = ctx.rec, ctx.opts
    C_all = rec.channels.get("control")
    if C_all is None:
        ctx.op_stated, note = stated_control(rec, opts)
        if note:
            ctx.notes.append(note)
        return
    c_q = ctx.c_q = U.unit_quantity(rec.units.get("control")) or "current"
    c_col = ctx.c_col = rec.columns.get("control", "control")
    ctx.notes.append(f"control input from the channel {c_col!r} ({c_q}): per test its mean "
                     "over the evaluated cycles")
    mean = float(np.nanmean(C_all))
    logged = getattr(rec.meta.get("facts"), "control", None)
    if logged is not None and (logged[1] != c_q or not math.isclose(
            mean, logged[0], rel_tol=0.05, abs_tol=1e-3)):
        ctx.warnings.append(Note("ingest.control",
                                 f"{rec.source}: {rec.meta['facts'].where} states "
                                 f"{logged[2]}, the control channel {c_col!r} reads "
                                 f"{mean:.4g} (the channel is used)"))
    if opts.control is not None:
        v, q = parse_control(opts.control)
        if q != c_q or not math.isclose(mean, v, rel_tol=0.05):
            ctx.warnings.append(Note("ingest.control",
                                     f"{rec.source}: --control {opts.control} ignored: the file "
                                     f"has a control channel {c_col!r} (mean {mean:.4g})"))


def _windows(ctx: _FileContext) -> tuple[list, float]:
    """The tests' windows in each piece of the record between gaps, and the time outside
    them [s]."""
    rec, opts, warnings = ctx.rec, ctx.opts, ctx.warnings
    found = []
    pieces = _pieces(rec.t, opts.gap_factor, rec.cuts)
    if len(pieces) > 1:
        warnings.append(Note("ingest.gaps",
                             f"{rec.source}: {len(pieces) - 1} gap(s) or dropout(s); the record "
                             "is cut there (nothing interpolated across)"))
    dropped_time = 0.0
    for sl in pieces:
        t, x = rec.t[sl], rec.channels["displacement"][sl]
        wins, notes = find_tests(t, x, opts)
        for n in notes:
            warnings.append(Note(kind_of(n) if kind_of(n) != "other" else "ingest.reader",
                                 f"{rec.source}: {n}"))
        covered = sum(t[w.end] - t[w.start] for w in wins)
        dropped_time += (t[-1] - t[0]) - covered
        found += [(sl, w) for w in wins]
    if not found:
        raise IngestError(f"{rec.source}: no steady sinusoidal test found (need at least "
                          f"{opts.min_cycles} whole cycles of equal amplitude and period); "
                          + "; ".join(warnings[-2:]))
    return found, dropped_time


def _excitations(rec: RawRecord, found: list) -> list:
    """Each window's excitation: its frequency and mean, and the amplitude from the 0.1 and
    99.9 percentiles of the stroke (robust to a spike)."""
    exc = []
    for sl, w in found:
        t, x = rec.t[sl], rec.channels["displacement"][sl]
        e_sl = slice(w.eval_start, w.eval_end + 1)
        half = np.diff(t[[w.steady_start, w.steady_end]])[0] / max(w.steady_half_cycles, 1)
        e = estimate_excitation(t[e_sl], x[e_sl], 1.0 / (2 * half))
        hi, lo = np.percentile(x[e_sl], [99.9, 0.1])
        p2p = float(hi - lo) / 2
        exc.append(Excitation(amplitude=p2p, frequency=e.frequency,
                              velocity=2 * np.pi * e.frequency * p2p, mean=e.mean))
    return exc


def _judge_sign(ctx: _FileContext, found: list, exc: list) -> None:
    """The force sign convention of the file, judged on the loop work per cycle of all its
    tests together (normalised by each test's force amplitude x stroke), so that one nearly
    elastic fast test whose force lags (a channel delay) is not flipped on its own."""
    rec = ctx.rec
    t_all, x_all, f_all = rec.t, rec.channels["displacement"], rec.channels["force"]
    works, storage = [], []
    for (sl, w), e in zip(found, exc):
        a, b = sl.start + w.eval_start, sl.start + w.eval_end + 1
        xx, ff = x_all[a:b], f_all[a:b]
        ncyc = max(1, int(round((t_all[b - 1] - t_all[a]) * e.frequency)))
        scale = max(np.ptp(ff) * np.ptp(xx), 1e-300)
        works.append(loop_work(xx, ff) / ncyc / scale)
        # the in-phase part of the force (the cosine of its phase to the displacement): the
        # storage stiffness's sign
        xc, fc = xx - xx.mean(), ff - ff.mean()
        storage.append(float(xc @ fc) / max(float(np.sqrt((xc @ xc) * (fc @ fc))), 1e-300))
    # a loop work near zero says nothing of the sign: an elastic element (a spring, a
    # bushing, the rig's calibration) dissipates too little to tell it from the noise.  The
    # mean normalised work is pi/4 sin(loss angle): under 0.01 (0.7 deg) it is not judged.
    mean_work = float(np.mean(works)) if works else 0.0
    ctx.judged = judged = abs(mean_work) >= SIGN_MIN_WORK
    # an inverted sign mirrors the whole complex stiffness: the loss *and* the storage part
    # turn negative.  A negative loss with a positive storage part is a force that lags the
    # displacement by more than a quarter period (a channel delay or a filter on top of the
    # series spring's lag, in fast tests): not a sign convention, and flipping it would turn a
    # delay into a damper that generates energy at the other end
    ctx.lagging = judged and mean_work < 0 and float(np.mean(storage)) > 0
    ctx.inverted = judged and mean_work < 0 and not ctx.lagging
    if works and not judged:
        ctx.warnings.append(Note("ingest.sign",
                                 f"{rec.source}: loop work {mean_work:+.2g} of the force range "
                                 "x stroke per cycle: too little dissipation to judge the force "
                                 "sign convention (an elastic element?); left as recorded"))
    if ctx.lagging:
        phase = float(np.degrees(np.arctan2(np.mean(works) * 4 / np.pi, np.mean(storage))))
        ctx.warnings.append(Note("ingest.sign",
                                 f"{rec.source}: the loop work is negative but the force is in "
                                 f"phase with the displacement (phase {phase:+.0f} deg): the "
                                 "force lags the displacement by more than a quarter period (a "
                                 "delay or filter in the force channel, on top of the series "
                                 "spring's lag), not an inverted sign convention; left as "
                                 "recorded"))


def _sign_notes(ctx: _FileContext, k: int, work: float, ncyc: int, force, conditioning,
                quality):
    """A test's sign notes, and its force flipped when the file's convention is inverted
    (and ``--no-sign-fix`` not given)."""
    src, opts = ctx.rec.source, ctx.opts
    if ctx.judged and (work < 0) != ctx.inverted and not ctx.lagging:
        quality.append(f"loop work {work:.4g} J over {ncyc} cycles has the other sign than "
                       "the rest of the file: a nearly elastic test whose force lags the "
                       "displacement (channel delay?), not a sign convention")
        ctx.warnings.append(Note("ingest.sign", f"{src}: test {k + 1}: " + quality[-1]))
    if ctx.inverted:
        msg = (f"loop work {work:.4g} J over {ncyc} cycles is negative: the force sign "
               "convention is inverted (a passive damper dissipates)")
        if opts.sign_fix:
            force = -force
            conditioning.append("force sign flipped: " + msg)
            ctx.warnings.append(Note("ingest.sign", f"{src}: {msg}; force flipped (turn off "
                                     "with --no-sign-fix)"))
        else:
            quality.append("sign inverted: " + msg + "; left as recorded")
            ctx.warnings.append(Note("ingest.sign", f"{src}: {msg}; left as recorded "
                                     "(--no-sign-fix)"))
    return force


def _mid_speed(e, x, vel, sel, mid, quality) -> tuple[float, bool]:
    """The speed the piston has at mid-stroke, where the F-v reading is taken: that of a sine
    (2 pi f A) unless the stroke is not one (constant-velocity triangles of a dyno, a crank's
    stroke): then the measured one, said."""
    near = sel & (np.abs(x - (e.mean - mid)) < 0.1 * e.amplitude)
    if near.any():
        v_mid = float(np.median(np.abs(vel[near])))
        if abs(v_mid / e.velocity - 1.0) > NON_SINE:
            quality.append(f"the speed at mid-stroke is {v_mid * 1e3:.4g} mm/s, not the "
                           f"{e.velocity * 1e3:.4g} mm/s of a sine of this amplitude and "
                           "frequency (not a sinusoidal stroke): the test's velocity is "
                           "the measured one")
            return v_mid, True
    return e.velocity, False


def _operating_point(ctx: _FileContext, seg, sel, channels, quality, conditioning):
    """A test's operating point: the mean of the control channel over its evaluated cycles
    (its spread said when it is not one point), or the stated one."""
    C_all = ctx.rec.channels.get("control")
    op = ctx.op_stated
    if C_all is not None:
        c = C_all[seg]
        ce = c[sel]
        op = OperatingPoint(float(np.mean(ce)), ctx.c_q, float(np.std(ce)),
                            f"channel {ctx.c_col!r}")
        channels["control"] = np.asarray(c, dtype=float)
        if op.spread > CONTROL_SPREAD * max(abs(op.value), 1e-12):
            quality.append(f"the control input varies over the evaluated cycles "
                           f"({op.label()}, standard deviation {op.spread:.3g} {op.unit}): "
                           "not one operating point")
    if op is not None:
        conditioning.append(f"operating point {op.label()}"
                            + (f" +- {op.spread:.3g} {op.unit}" if op.spread else "")
                            + f" ({op.source})")
    return op


def _make_test(ctx: _FileContext, k: int, sl: slice, w, e) -> Test:
    """One test of the record: its samples referred to mid-stroke, the sign judged, the
    velocity and acceleration, the operating point, its notes."""
    rec, opts, mid = ctx.rec, ctx.opts, ctx.mid
    t_all, T_all = rec.t, rec.channels.get("temperature")
    seg = slice(sl.start + w.start, sl.start + w.end + 1)
    t = t_all[seg]
    t0 = float(t[0])
    x = rec.channels["displacement"][seg] - mid
    ev = (float(t_all[sl.start + w.eval_start] - t0), float(t_all[sl.start + w.eval_end] - t0))
    sel = (t - t0 >= ev[0] - 1e-12) & (t - t0 <= ev[1] + 1e-12)
    ncyc = int(round((ev[1] - ev[0]) * e.frequency))
    force = rec.channels["force"][seg].copy()
    work = loop_work(x[sel], force[sel])
    conditioning, quality = list(ctx.notes), []
    if ncyc == 1:
        quality.append("1 evaluated cycle")
    if w.asymmetry > opts.tolerance:
        up, down = w.half_durations
        quality.append(f"the stroke rises in {up:.4g} s and falls in {down:.4g} s "
                       f"({100 * w.asymmetry:.0f} % apart: not a sine, a crank's or a "
                       "shaking table's stroke); each direction repeats, so it is one "
                       "steady test")
    force = _sign_notes(ctx, k, work, ncyc, force, conditioning, quality)
    if not opts.keep_mean:
        conditioning.append(f"displacement referred to mid-stroke {mid * 1e3:.4g} mm")
    vel, acc, cutoff, acc_cut = stroke_derivatives(t, x, e.frequency)
    conditioning.append(f"velocity from displacement, zero-phase low-pass {cutoff:.4g} Hz; "
                        f"acceleration likewise at {acc_cut:.4g} Hz")
    conditioning += w.dropped
    v_peak, non_sine = _mid_speed(e, x, vel, sel, mid, quality)
    name = (opts.names[k] if opts.names and k < len(opts.names) else
            f"{_stem(rec.source)}" + (f"-{k + 1}" if ctx.n_tests > 1 else ""))
    channels = {"velocity": vel, "acceleration": acc}
    op = _operating_point(ctx, seg, sel, channels, quality, conditioning)
    inverted = ctx.inverted
    return Test(
        name=name, t=t - t0, x=x, force=force,
        temperature=None if T_all is None else T_all[seg], channels=channels,
        nominal=Excitation(e.amplitude, e.frequency, v_peak, e.mean - mid),
        source=rec.source, start_s=t0, evaluated=ev, conditioning=conditioning,
        quality=quality,
        meta={"cycles": ncyc, "sign_inverted": bool(inverted), "non_sine": non_sine,
              "sign_corrected": bool(inverted and opts.sign_fix), "mid_position": mid,
              "ramp_in_half_cycles": w.ramp_in, "ramp_out_half_cycles": w.ramp_out,
              "start_time": None if rec.start is None else rec.start.isoformat(),
              "columns": dict(rec.columns), "units": dict(rec.units),
              **_lab_meta(rec)},
        control=op)


def condition(rec: RawRecord, opts: ConditionOptions | None = None) -> tuple[list[Test], list[str]]:
    """Tests found in one raw record, and warnings.

    Parameters
    ----------
    rec : RawRecord
        The record as read (SI units).
    opts : ConditionOptions, optional
        How tests are found and conditioned.

    Returns
    -------
    tuple
        ``(tests, warnings)``: the steady sinusoidal tests, each referred to the file's
        mid-stroke position, its force sign judged with the whole file's, its velocity and
        acceleration derived; the warnings (``Note`` strings) naming the file.

    Raises
    ------
    IngestError
        No steady test in the record.
    """
    opts = opts or ConditionOptions()
    ctx = _FileContext(rec, opts, [f"{rec.source}: {q}" for q in rec.quality], list(rec.notes))
    _control_source(ctx)
    found, dropped_time = _windows(ctx)
    exc = _excitations(rec, found)
    if opts.keep_mean:
        ctx.mid = 0.0
    elif opts.mid is not None:
        ctx.mid = opts.mid
    else:
        ctx.mid = float(np.median([e.mean for e in exc]))
    _judge_sign(ctx, found, exc)
    ctx.n_tests = len(found)
    tests = [_make_test(ctx, k, sl, w, e) for k, ((sl, w), e) in enumerate(zip(found, exc))]
    t_all = rec.t
    if dropped_time > max(1.0, 0.1 * (t_all[-1] - t_all[0])):
        ctx.warnings.append(Note("ingest.unused_time",
                                 f"{rec.source}: {dropped_time:.1f} s outside any test (pauses, "
                                 "moves, ramps between tests) not used"))
    return tests, ctx.warnings


def _lab_meta(rec: RawRecord) -> dict:
    """What the lab logged of the record's file, for its tests' meta: ``lab`` (the facts as
    JSON) and ``lab_filter`` (the preprocessing and the rate it ran at, for the fit)."""
    out = {}
    facts = rec.meta.get("facts")
    if facts is not None:
        out["lab"] = facts.to_dict()
    if rec.meta.get("lab_filter"):
        out["lab_filter"] = dict(rec.meta["lab_filter"])
    return out


def _stem(source: str) -> str:
    from pathlib import Path

    s = source.split("#")
    return Path(s[0]).stem + (f"-{s[1]}" if len(s) > 1 else "")


def resample_for_fit(test: Test, points_per_cycle: int = 200) -> Test:
    """A copy of the test decimated to about ``points_per_cycle`` samples per cycle, after a
    zero-phase anti-alias low-pass at 0.4 of the new sample rate: it never aliases.  A test
    already at or below that rate is returned as it is."""
    if test.nominal is None or len(test.t) < 10:
        return test
    fs = test.sample_rate
    q = int(fs // (points_per_cycle * test.nominal.frequency))
    if q < 2:
        return test
    new_fs = fs / q
    cut = 0.4 * new_fs
    idx = np.arange(0, len(test.t), q)

    def dec(y):
        return lowpass(test.t, y, cut)[idx]

    # the temperature is decimated alone (a slow channel: no low-pass needed), as before
    out = test.resampled(idx, dec, note=f"decimated by {q} to {new_fs:.4g} Hz after a "
                                        f"zero-phase low-pass at {cut:.4g} Hz")
    if test.temperature is not None:
        out.temperature = test.temperature[idx]
    return out


def condition_records(records: list[RawRecord], opts: ConditionOptions | None = None) -> Campaign:
    """Condition raw records into one campaign of tests.

    Parameters
    ----------
    records : list of RawRecord
        What the readers returned.
    opts : ConditionOptions, optional
        Conditioning options (defaults when None).

    Returns
    -------
    Campaign
        The tests of all records, names shared by one file's tests numbered, and the
        conditioning's warnings.
    """
    tests, warnings = [], []
    for rec in records:
        ts, ws = condition(rec, opts)
        tests += ts
        warnings += ws
    # tests of one name from one conditioning are expected (one file stem): numbered, no warning
    number_duplicates(tests)
    return Campaign(tests, warnings=warnings)
