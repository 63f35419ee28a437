"""Small signal measures every package uses on a record (numpy only, light to import)."""
from __future__ import annotations

import numpy as np


def loop_work(x: np.ndarray, f: np.ndarray) -> float:
    """Loop integral of F dx (trapezoidal) [J]: the energy a damper dissipates over the
    cycles of the record."""
    x = np.asarray(x, dtype=float)
    f = np.asarray(f, dtype=float)
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def time_since_reversal(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Time since the velocity last changed sign [s], per sample (0 up to the first one)."""
    t = np.asarray(t, dtype=float)
    s = np.sign(v)
    flip = np.zeros(len(t), dtype=bool)
    flip[1:] = (s[1:] != 0) & (s[1:] != s[:-1])
    idx = np.where(flip, np.arange(len(t)), 0)
    last = np.maximum.accumulate(idx)
    return t - t[last]
