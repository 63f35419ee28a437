"""Shared test helpers."""
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REAL_DATA = ROOT.parent / "shared" / "real-data"


def sine(amplitude, frequency, cycles=6, rate=None, points_per_cycle=400):
    """Sampled sine drive: t [s], x [m]."""
    if rate is None:
        rate = points_per_cycle * frequency
    n = int(round(cycles * rate / frequency))
    t = np.arange(n + 1) / rate
    return t, amplitude * np.sin(2 * np.pi * frequency * t)


def nrmse(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))
