"""Reading bench data compiles nothing: the line scan of text files, the turning points and
the CAN streams' checks are numpy, checked here against the sample-by-sample loops they
replace (written out below as they were, in plain Python)."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dampfit.bench.condition import turning_points
from dampfit.bench.readers import canlog
from dampfit.bench.readers.csvtext import _scan_lines


def turning_points_loop(x, h):
    n = x.shape[0]
    out = []
    if n < 3:
        return np.asarray(out, dtype=np.int64)
    imax = imin = 0
    direction = 0
    for i in range(1, n):
        if direction >= 0:
            if x[i] > x[imax]:
                imax = i
            if direction == 0 and x[i] < x[imin]:
                imin = i
            if direction == 0:
                if x[imax] - x[imin] > h:
                    if imax > imin:
                        out.append(imin)
                        direction = 1
                    else:
                        out.append(imax)
                        direction = -1
                        imin = i
                continue
            if x[imax] - x[i] > h:
                out.append(imax)
                direction = -1
                imin = i
        else:
            if x[i] < x[imin]:
                imin = i
            if x[i] - x[imin] > h:
                out.append(imin)
                direction = 1
                imax = i
    return np.asarray(out, dtype=np.int64)


def scan_lines_loop(a, ok, sep):
    n = int(np.count_nonzero(a == 10)) + (1 if len(a) and a[-1] != 10 else 0)
    starts, ends = np.empty(n, np.int64), np.empty(n, np.int64)
    flagged, digit = np.zeros(n, bool), np.zeros(n, bool)
    nsep = np.zeros(n, np.int64)
    k = s = 0
    for i, c in enumerate(a.tolist()):
        if c == 10:
            starts[k], ends[k] = s, i
            k += 1
            s = i + 1
            continue
        if 48 <= c <= 57:
            digit[k] = True
        elif c == sep:
            nsep[k] += 1
        elif not ok[c]:
            flagged[k] = True
    if k < n:
        starts[k], ends[k] = s, len(a)
    return starts, ends, flagged, digit, nsep


@given(seed=st.integers(0, 100_000), n=st.integers(0, 3000), noise=st.floats(0.0, 0.5),
       h=st.floats(1e-3, 2.0), steps=st.booleans())
@settings(max_examples=150, deadline=None)
def test_turning_points_are_those_of_the_loop(seed, n, noise, h, steps):
    """Sines with noise, random walks and signals of plateaus (ties: the first sample of a
    tie is the turning point), short and long."""
    rng = np.random.default_rng(seed)
    t = np.arange(n)
    x = np.sin(2 * np.pi * t / rng.uniform(5, 400)) + noise * rng.normal(size=n)
    if steps:
        x = np.round(x * 4) / 4  # plateaus
    if seed % 3 == 0:
        x = np.cumsum(rng.normal(size=n))
    np.testing.assert_array_equal(turning_points(x, h), turning_points_loop(x, h))


def test_turning_points_of_a_long_fast_record():
    """Two million samples of a 20 Hz stroke at 1 kHz (80,000 reversals) and of a slow one."""
    rng = np.random.default_rng(1)
    t = np.arange(2_000_000) / 1000.0
    for f in (20.0, 0.5):
        x = np.sin(2 * np.pi * f * t) + 1e-3 * rng.normal(size=len(t))
        got = turning_points(x, 0.05)
        assert abs(len(got) - 2 * f * t[-1]) <= 2
        np.testing.assert_array_equal(got[:200], turning_points_loop(x[:got[199] + 1500], 0.05)[:200])


@given(data=st.binary(max_size=400), sep=st.sampled_from([44, 59, 9, -1]),
       okset=st.sampled_from(["0123456789+-.eE \t\r\n", "0123456789+-.eE \t\r\n\":/T,"]))
@settings(max_examples=200, deadline=None)
def test_line_scan_is_that_of_the_loop(data, sep, okset):
    a = np.frombuffer(data, dtype=np.uint8)
    ok = np.zeros(256, dtype=np.bool_)
    for ch in okset:
        ok[ord(ch)] = True
    got = _scan_lines(a, ok, sep)
    ref = scan_lines_loop(a, ok, sep)
    for g, r in zip(got, ref, strict=True):
        np.testing.assert_array_equal(g, r)


def test_line_scan_of_text_lines():
    text = b"time,force\r\n0.1,2\n\nx;y,3\n1e-3,,4"
    a = np.frombuffer(text, dtype=np.uint8)
    ok = np.zeros(256, dtype=np.bool_)
    for ch in "0123456789+-.eE \t\r\n":
        ok[ord(ch)] = True
    for g, r in zip(_scan_lines(a, ok, 44), scan_lines_loop(a, ok, 44), strict=True):
        np.testing.assert_array_equal(g, r)


@given(seed=st.integers(0, 10_000), n=st.integers(0, 500))
@settings(max_examples=60, deadline=None)
def test_can_stream_checks_are_those_of_the_loops(seed, n):
    rng = np.random.default_rng(seed)
    t = np.sort(np.round(rng.uniform(0, 1, n), 2))  # repeated stamps
    v = rng.normal(size=n)
    assert canlog._is_sorted(t) and (n < 2 or not canlog._is_sorted(t[::-1]) or
                                     np.all(t == t[0]))
    keep_t, keep_v = [], []
    for ti, vi in zip(t.tolist(), v.tolist()):
        if not keep_t or ti > keep_t[-1]:
            keep_t.append(ti)
            keep_v.append(vi)
    tt, vv = t.copy(), v.copy()
    k = canlog._dedupe(tt, vv)
    assert k == len(keep_t)
    np.testing.assert_array_equal(tt[:k], keep_t)
    np.testing.assert_array_equal(vv[:k], keep_v)
    d = np.diff(np.asarray(keep_t))
    ngap, longest = canlog._gaps(np.asarray(keep_t), 0.05)
    assert ngap == int(np.sum(d > 0.05)) and longest == (max(0.0, float(d.max())) if len(d) else 0.0)
