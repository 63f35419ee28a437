r"""What a lab already did to a file's signals before it exported them, as a linear filter.

Labs smooth before they export: a causal moving average of N samples on every channel, or a
Butterworth low-pass run by the DAQ (causal) or afterwards (zero-phase, MATLAB's ``filtfilt``).
A damper model cannot reproduce a smeared reversal, so a fit of such data must compare
like with like: the simulated force goes through the same filter before it is compared
(:meth:`LabFilter.matrix`), and the stroke that drives the model is the lab's stroke
restored (:meth:`LabFilter.restore`), since the filter delayed and attenuated it too.

The filters (``text`` as written in a manifest's ``preprocessing`` column), with y the
output, u the input, T the file's sample interval:

* ``moving_average:N``: :math:`y_n = \frac1N \sum_{k=0}^{N-1} u_{n-k}`, frequency response
  :math:`H(f) = e^{-i\pi f (N-1) T}\,\frac{\sin(\pi f N T)}{N \sin(\pi f T)}`: a delay of
  (N - 1) T / 2 and zeros at multiples of 1 / (N T).
* ``butterworth:ORDER:HZ``: the digital Butterworth low-pass of that order and cut-off
  (bilinear transform, ``scipy.signal.butter``) run forward once (causal).
* ``zero_phase_butterworth:ORDER:HZ``: the same run forward and backward,
  :math:`|H|^2`, no delay.
* ``none``.

Restoring the stroke is a regularised deconvolution over the whole record (constant padding
at both ends), :math:`\hat U = Y\,\bar H / (|H|^2 + \epsilon^2 (1 - |H|^2))`: exact where
:math:`|H| = 1`, :math:`1/H` within :math:`\epsilon^2 (1-|H|^2)/|H|^2` where the filter
passes (0.04 % at a stroke's fundamental under a moving average of a tenth of its period),
and never more than :math:`1/(2\epsilon)` = 5 where it blocks (no division by its zeros).
A stroke has few harmonics, all well inside the pass band; a force with a step at each
reversal does not, which is why the force is never restored but the model's force filtered.

Only numpy for the moving average; the Butterworth forms import ``scipy.signal`` when used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

KINDS = ("moving_average", "butterworth", "zero_phase_butterworth", "none")
# regularisation of the restoring inverse (see the module docstring)
RESTORE_EPS = 0.1
# an IIR filter's impulse response is cut where its tail holds less than this share of |h|
IMPULSE_TAIL = 1e-6
IMPULSE_MAX = 200_000


@dataclass(frozen=True)
class LabFilter:
    """A linear filter a lab applied to every channel of a file before export.

    Attributes
    ----------
    kind : str
        ``moving_average``, ``butterworth``, ``zero_phase_butterworth`` or ``none``.
    n : int
        Samples of a moving average.
    order : int
        Order of a Butterworth low-pass.
    cutoff_hz : float
        Cut-off (-3 dB of one pass) of a Butterworth low-pass [Hz].
    """

    kind: str
    n: int = 0
    order: int = 0
    cutoff_hz: float = 0.0

    @classmethod
    def parse(cls, text: str) -> LabFilter:
        """The filter a manifest cell states (``moving_average:25``, ``butterworth:4:20``,
        ``zero_phase_butterworth:2:10``, ``none``; empty is ``none``).

        Parameters
        ----------
        text : str

        Returns
        -------
        LabFilter

        Raises
        ------
        ValueError
            Naming what was expected.
        """
        s = (text or "").strip().lower().replace(" ", "")
        if s in ("", "none", "raw", "-"):
            return cls("none")
        parts = s.split(":")
        kind = parts[0].replace("-", "_")
        kind = {"movingaverage": "moving_average", "ma": "moving_average",
                "filtfilt": "zero_phase_butterworth",
                "zerophase_butterworth": "zero_phase_butterworth"}.get(kind, kind)
        try:
            if kind == "moving_average" and len(parts) == 2:
                n = int(parts[1])
                if n < 1:
                    raise ValueError
                return cls(kind, n=n) if n > 1 else cls("none")
            if kind in ("butterworth", "zero_phase_butterworth") and len(parts) == 3:
                order, hz = int(parts[1]), float(parts[2])
                if not (1 <= order <= 12 and hz > 0 and math.isfinite(hz)):
                    raise ValueError
                return cls(kind, order=order, cutoff_hz=hz)
        except ValueError:
            pass
        raise ValueError(f"preprocessing {text!r}: expected moving_average:N (N samples), "
                         "butterworth:ORDER:HZ (causal), zero_phase_butterworth:ORDER:HZ "
                         "(forward and backward) or none")

    @property
    def active(self) -> bool:
        """Whether the filter changes a signal (not ``none``)."""
        return self.kind != "none"

    def text(self) -> str:
        """The filter as a manifest writes it (``moving_average:25``)."""
        if self.kind == "moving_average":
            return f"moving_average:{self.n}"
        if self.kind in ("butterworth", "zero_phase_butterworth"):
            return f"{self.kind}:{self.order}:{self.cutoff_hz:g}"
        return "none"

    def describe(self, fs: float | None = None) -> str:
        """In words, with what it does to a signal at sample rate ``fs`` [Hz] when given.

        Parameters
        ----------
        fs : float, optional
            The file's sample rate [Hz]: the moving average's span and delay in ms.

        Returns
        -------
        str
        """
        if self.kind == "moving_average":
            s = f"a causal moving average of {self.n} samples"
            if fs:
                s += (f" ({1e3 * self.n / fs:.4g} ms, a delay of "
                      f"{1e3 * (self.n - 1) / (2 * fs):.4g} ms)")
            return s
        if self.kind == "butterworth":
            return f"a causal Butterworth low-pass of order {self.order} at {self.cutoff_hz:g} Hz"
        if self.kind == "zero_phase_butterworth":
            return (f"a zero-phase (forward and backward) Butterworth low-pass of order "
                    f"{self.order} at {self.cutoff_hz:g} Hz")
        return "no filter"

    def _check_rate(self, fs: float) -> None:
        if self.kind in ("butterworth", "zero_phase_butterworth") and \
                not self.cutoff_hz < 0.5 * fs:
            raise ValueError(f"preprocessing {self.text()}: the cut-off must lie below half "
                             f"the file's sample rate ({fs:.6g} Hz)")

    def _ba(self, fs: float):
        from scipy.signal import butter  # only for a Butterworth preprocessing

        self._check_rate(fs)
        return butter(self.order, self.cutoff_hz, btype="low", fs=fs)

    def impulse(self, fs: float) -> tuple[np.ndarray, np.ndarray]:
        """The filter as taps at integer lags: y_n = sum_k taps_k u_{n - lags_k}.

        A moving average has N taps of 1/N at lags 0..N-1; a Butterworth filter its impulse
        response cut where the tail holds less than 1e-6 of it; a zero-phase one the
        autocorrelation of that (lags of both signs).

        Parameters
        ----------
        fs : float
            Sample rate of the file [Hz].

        Returns
        -------
        (ndarray of int, ndarray of float)
            Lags [samples] and taps (summing to 1).
        """
        if self.kind == "none":
            return np.zeros(1, dtype=np.int64), np.ones(1)
        if self.kind == "moving_average":
            return np.arange(self.n, dtype=np.int64), np.full(self.n, 1.0 / self.n)
        from scipy.signal import lfilter

        b, a = self._ba(fs)
        m = 256
        while True:
            d = np.zeros(m)
            d[0] = 1.0
            h = lfilter(b, a, d)
            tail = np.abs(h[m // 2:]).sum()
            if tail <= IMPULSE_TAIL * np.abs(h).sum() or m >= IMPULSE_MAX:
                break
            m *= 2
        cum = np.cumsum(np.abs(h)[::-1])[::-1]
        keep = int(np.searchsorted(-cum, -IMPULSE_TAIL * cum[0])) + 1
        h = h[:max(keep, 1)]
        if self.kind == "zero_phase_butterworth":
            h = np.convolve(h, h[::-1])
            lags = np.arange(len(h), dtype=np.int64) - (len(h) - 1) // 2
            return lags, h / h.sum()
        return np.arange(len(h), dtype=np.int64), h / h.sum()

    def response(self, f, fs: float) -> np.ndarray:
        """The complex frequency response H(f) at frequencies ``f`` [Hz] for sample rate
        ``fs``.

        Parameters
        ----------
        f : array_like
        fs : float

        Returns
        -------
        ndarray of complex
        """
        f = np.asarray(f, dtype=float)
        if self.kind == "none":
            return np.ones_like(f, dtype=complex)
        if self.kind == "moving_average":
            n = self.n
            w = np.pi * f / fs
            with np.errstate(invalid="ignore", divide="ignore"):
                mag = np.where(np.abs(np.sin(w)) < 1e-12, 1.0,
                               np.sin(n * w) / (n * np.sin(w)))
            return mag * np.exp(-1j * w * (n - 1))
        from scipy.signal import freqz

        b, a = self._ba(fs)
        _, h = freqz(b, a, worN=f, fs=fs)
        return np.abs(h) ** 2 + 0j if self.kind == "zero_phase_butterworth" else h

    def apply(self, y, fs: float) -> np.ndarray:
        """The signal as the lab's filter leaves it (what a lab exports; the tests' and the
        virtual bench's way of making such data).  The filter starts in the steady state of
        the first sample (a record that starts at rest is not pulled towards zero).

        Parameters
        ----------
        y : array_like
            Samples at rate ``fs``.
        fs : float
            [Hz].

        Returns
        -------
        ndarray
        """
        y = np.asarray(y, dtype=float)
        if self.kind == "none" or len(y) == 0:
            return y.copy()
        if self.kind == "moving_average":
            n = self.n
            c = np.cumsum(np.concatenate([np.full(n, y[0]), y]))
            return (c[n:] - c[:-n]) / n
        from scipy.signal import filtfilt, lfilter, lfilter_zi

        b, a = self._ba(fs)
        if self.kind == "zero_phase_butterworth":
            return filtfilt(b, a, y)
        return lfilter(b, a, y, zi=lfilter_zi(b, a) * y[0])[0]

    def restore(self, y, fs: float) -> np.ndarray:
        """The signal before the filter, by a regularised deconvolution over the whole record
        (see the module docstring): for a smooth signal (a stroke) whose harmonics the
        filter passes; not for one with steps (a force).

        Parameters
        ----------
        y : array_like
            The filtered samples at rate ``fs`` (uniformly spaced).
        fs : float
            [Hz].

        Returns
        -------
        ndarray
        """
        y = np.asarray(y, dtype=float)
        if self.kind == "none" or len(y) < 4:
            return y.copy()
        lags, _taps = self.impulse(fs)
        pad = int(max(64, 4 * (int(lags.max()) - int(lags.min()) + 1)))
        ext = np.concatenate([np.full(pad, y[0]), y, np.full(pad, y[-1])])
        m = len(ext)
        nfft = 1 << int(math.ceil(math.log2(m)))
        f = np.fft.rfftfreq(nfft, 1.0 / fs)
        H = self.response(f, fs)
        a2 = np.abs(H) ** 2
        G = np.conj(H) / (a2 + RESTORE_EPS ** 2 * np.clip(1.0 - a2, 0.0, None))
        base = ext[0]
        u = np.fft.irfft(np.fft.rfft(ext - base, nfft) * G, nfft)[:m] + base
        return u[pad:pad + len(y)]

    def matrix(self, t, fs: float):
        """The filter as a sparse matrix W on a (decimated) time grid: W @ F gives the
        filtered F at the grid's times, the taps at the file's sample interval 1/fs read off
        the cubic Hermite interpolant of the grid's samples (slopes the second-order
        differences of ``numpy.gradient``), held at the first (last) sample before (after)
        the record.

        Parameters
        ----------
        t : ndarray
            The grid's times [s], increasing.
        fs : float
            The file's sample rate [Hz] (the rate the lab filtered at).

        Returns
        -------
        scipy.sparse.csr_matrix
            (len(t), len(t)).
        """
        from scipy import sparse

        t = np.asarray(t, dtype=float)
        n = len(t)
        lags, taps = self.impulse(fs)
        if n < 3:
            return sparse.identity(n, format="csr")
        rows0, cols0, vals0 = [], [], []
        rows1, cols1, vals1 = [], [], []
        j = np.arange(n)
        for lag, w in zip(lags, taps):
            tq = t - lag / fs
            i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, n - 2)
            h = t[i + 1] - t[i]
            s = np.clip((tq - t[i]) / h, 0.0, 1.0)
            s2, s3 = s * s, s * s * s
            rows0 += [j, j]
            cols0 += [i, i + 1]
            vals0 += [w * (2 * s3 - 3 * s2 + 1), w * (3 * s2 - 2 * s3)]
            rows1 += [j, j]
            cols1 += [i, i + 1]
            vals1 += [w * (s3 - 2 * s2 + s) * h, w * (s3 - s2) * h]
        A = sparse.csr_matrix((np.concatenate(vals0), (np.concatenate(rows0),
                                                       np.concatenate(cols0))), shape=(n, n))
        B = sparse.csr_matrix((np.concatenate(vals1), (np.concatenate(rows1),
                                                       np.concatenate(cols1))), shape=(n, n))
        return (A + B @ gradient_matrix(t)).tocsr()


def gradient_matrix(t):
    """``numpy.gradient(y, t, edge_order=2)`` as a sparse matrix D (D @ y), for n >= 3.

    Parameters
    ----------
    t : array_like
        Sample times [s], increasing (not necessarily evenly spaced).

    Returns
    -------
    scipy.sparse.csr_matrix
        (n, n): second-order central differences inside, one-sided at the ends.
    """
    from scipy import sparse

    t = np.asarray(t, dtype=float)
    n = len(t)
    h = np.diff(t)
    h1, h2 = h[:-1], h[1:]
    r = np.arange(1, n - 1)
    rows = [r, r, r]
    cols = [r - 1, r, r + 1]
    vals = [-h2 / (h1 * (h1 + h2)), (h2 - h1) / (h1 * h2), h1 / (h2 * (h1 + h2))]
    a, b = h[0], h[1]
    rows.append(np.zeros(3, dtype=int))
    cols.append(np.array([0, 1, 2]))
    vals.append(np.array([-(2 * a + b) / (a * (a + b)), (a + b) / (a * b), -a / (b * (a + b))]))
    a, b = h[-1], h[-2]
    rows.append(np.full(3, n - 1))
    cols.append(np.array([n - 3, n - 2, n - 1]))
    vals.append(np.array([a / (b * (a + b)), -(a + b) / (a * b), (2 * a + b) / (a * (a + b))]))
    return sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(n, n))
