"""Signal processing the conditioning needs, written here rather than imported from scipy
(whose import costs 0.9 s of every command that reads data): a Butterworth low-pass designed
as second-order sections, the zero-phase filter (forward and backward, odd extension at the
ends, the initial conditions of a step response: scipy.signal's ``sosfiltfilt``), a low-pass
of a sampled channel at a cutoff frequency, and Brent's bounded scalar minimiser (scipy's
``minimize_scalar(method="bounded")``).  Each is checked against scipy's own in
``tests/bench/test_lowpass.py`` and ``tests/bench/test_long_records.py``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


def fminbound(func, x1: float, x2: float, xatol: float = 1e-5, maxiter: int = 500) -> float:
    """Minimum of a scalar function on [x1, x2]: Brent's bounded method, golden-section steps
    with parabolic interpolation, step for step as scipy.optimize.minimize_scalar(
    method="bounded") does it (BSD-licensed SciPy, _minimize_scalar_bounded), so the same
    points are evaluated and the same minimum returned (checked against it in the tests;
    scipy.optimize costs 0.4-0.6 s to import, paid by every command that reads bench data)."""
    sqrt_eps = math.sqrt(2.2e-16)
    golden_mean = 0.5 * (3.0 - math.sqrt(5.0))
    a, b = x1, x2
    fulc = a + golden_mean * (b - a)
    nfc, xf = fulc, fulc
    rat = e = 0.0
    x = xf
    fx = func(x)
    num = 1
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    while abs(xf - xm) > (tol2 - 0.5 * (b - a)):
        golden = True
        if abs(e) > tol1:  # a parabola through the three best points
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if abs(p) < abs(0.5 * q * r) and p > q * (a - xf) and p < q * (b - xf):
                rat = (p + 0.0) / q
                x = xf + rat
                if (x - a) < tol2 or (b - x) < tol2:
                    rat = tol1 * (-1.0 if xm - xf < 0 else 1.0)
            else:
                golden = True
        if golden:
            e = (a - xf) if xf >= xm else (b - xf)
            rat = golden_mean * e
        x = xf + (-1.0 if rat < 0 else 1.0) * max(abs(rat), tol1)
        fu = func(x)
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= maxiter:
            break
    return float(xf)


def butter_lowpass_sos(order: int, wn: float) -> np.ndarray:
    """Digital Butterworth low-pass as second-order sections, ``wn`` the cutoff over the
    Nyquist frequency: the analog prototype's poles exp(i pi (2k + N - 1) / 2N), the cutoff
    pre-warped to 4 tan(pi wn / 2), the bilinear transform at fs = 2 (zeros at z = -1), the
    gain in the first section — scipy.signal.butter(order, wn, output="sos") (checked against
    it in the tests; scipy.signal itself costs 0.6 s to import, paid by every command that
    reads bench data)."""
    if order % 2:
        raise ValueError("even orders only")
    k = np.arange(1, order + 1)
    p = np.exp(1j * np.pi * (2 * k + order - 1) / (2 * order)) * 4.0 * math.tan(math.pi * wn / 2)
    pz = (4.0 + p) / (4.0 - p)
    gain = float(np.real(np.prod(4.0 * math.tan(math.pi * wn / 2) / (4.0 - p))))
    upper = pz[pz.imag > 0]
    upper = upper[np.argsort(np.abs(upper))]  # the poles nearest the unit circle last
    sos = np.zeros((len(upper), 6))
    for i, q in enumerate(upper):
        sos[i] = [1.0, 2.0, 1.0, 1.0, -2.0 * q.real, abs(q) ** 2]
    sos[0, :3] *= gain
    return sos


@njit(cache=True, nogil=True)
def _sosfilt(sos, x, zi):
    """Second-order sections, direct form II transposed, from the initial states ``zi``."""
    z = zi.copy()
    y = np.empty_like(x)
    for n in range(x.shape[0]):
        v = x[n]
        for s in range(sos.shape[0]):
            w = sos[s, 0] * v + z[s, 0]
            z[s, 0] = sos[s, 1] * v - sos[s, 4] * w + z[s, 1]
            z[s, 1] = sos[s, 2] * v - sos[s, 5] * w
            v = w
        y[n] = v
    return y


def _sos_zi(sos: np.ndarray) -> np.ndarray:
    """Steady-state initial states of the cascade for a unit step (scipy's sosfilt_zi)."""
    zi = np.empty((len(sos), 2))
    scale = 1.0
    for i, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        # (I - A^T) z = b[1:] - a[1:] b0, A the companion matrix of [1, a1, a2]
        m = np.array([[1.0 + a1, -1.0], [a2, 1.0]])
        zi[i] = scale * np.linalg.solve(m, [b1 - a1 * b0, b2 - a2 * b0])
        scale *= (b0 + b1 + b2) / (1.0 + a1 + a2)
    return zi


def sosfiltfilt_odd(sos: np.ndarray, y: np.ndarray, padlen: int) -> np.ndarray:
    """Forward-backward filtering with an odd extension of ``padlen`` samples at each end and
    steady-state initial conditions (scipy.signal.sosfiltfilt with padtype="odd")."""
    y = np.asarray(y, dtype=float)
    n = padlen
    ext = np.concatenate((2 * y[0] - y[n:0:-1], y, 2 * y[-1] - y[-2:-(n + 2):-1]))
    zi = _sos_zi(sos)
    f = _sosfilt(sos, ext, zi * ext[0])
    b = _sosfilt(sos, f[::-1].copy(), zi * f[-1])[::-1]
    return b[n:len(b) - n].copy() if n > 0 else b.copy()


def lowpass(t: np.ndarray, y: np.ndarray, cutoff: float) -> np.ndarray:
    """Zero-phase 4th-order Butterworth low-pass (forward-backward); no-op above 0.45 fs."""
    fs = (len(t) - 1) / (t[-1] - t[0])
    if cutoff >= 0.45 * fs or len(y) < 30:
        return y.copy()
    sos = butter_lowpass_sos(4, cutoff / (fs / 2))
    return sosfiltfilt_odd(sos, y, padlen=min(len(y) - 1, 3 * 27))
