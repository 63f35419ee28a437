"""The conditioning's zero-phase Butterworth low-pass equals scipy.signal's (which it replaces
to spare every command 0.6 s of importing scipy.signal)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import butter, sosfilt, sosfiltfilt

from dampfit.bench.dsp import butter_lowpass_sos, lowpass, sosfiltfilt_odd


@pytest.mark.parametrize("order", [2, 4, 6])
@given(wn=st.floats(0.002, 0.95))
@settings(max_examples=25, deadline=None)
def test_design_equals_scipy(order, wn):
    ours = butter_lowpass_sos(order, wn)
    ref = butter(order, wn, output="sos")
    # the same cascade: the same impulse response (section order may differ)
    imp = np.zeros(400)
    imp[0] = 1.0
    np.testing.assert_allclose(sosfilt(ours, imp), sosfilt(ref, imp), rtol=0,
                               atol=1e-10 * np.abs(sosfilt(ref, imp)).max())


@given(seed=st.integers(0, 10_000), wn=st.floats(0.005, 0.9), n=st.integers(30, 3000))
@settings(max_examples=40, deadline=None)
def test_zero_phase_filtering_equals_scipy(seed, wn, n):
    y = np.cumsum(np.random.default_rng(seed).normal(size=n))
    pad = min(n - 1, 81)
    ref = sosfiltfilt(butter(4, wn, output="sos"), y, padtype="odd", padlen=pad)
    got = sosfiltfilt_odd(butter_lowpass_sos(4, wn), y, pad)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * max(np.abs(ref).max(), 1.0))


def test_lowpass_keeps_a_slow_sine_and_removes_noise():
    t = np.arange(0, 4, 1e-3)
    clean = np.sin(2 * np.pi * 2 * t)
    noisy = clean + 0.05 * np.random.default_rng(3).normal(size=len(t))
    out = lowpass(t, noisy, 30.0)
    assert np.sqrt(np.mean((out - clean) ** 2)) < 0.012
    # zero phase: the first harmonic keeps its phase (a one-sample shift would be 12.6 mrad)
    w = 2 * np.pi * 2
    ph = [np.angle(np.sum(s * np.exp(-1j * w * t))) for s in (out, clean)]
    assert abs(ph[0] - ph[1]) < 2e-3
