"""A card's validity envelope: the amplitudes, frequencies, velocities (and oil temperatures,
where logged) of the tests it was fitted to, and the check that says when a run leaves it.

A model fitted at 5-50 mm and 0.1-5 Hz says nothing measured about 1 mm at 8 Hz (a yaw damper
in hunting: entrapped air, end mounts and leakage dominate there); a simulator extrapolates
without knowing it.  The card's ``validity`` section::

    {"amplitude_mm": [lo, hi], "frequency_hz": [lo, hi], "velocity_m_per_s": [lo, hi],
     "temperature_c": [lo, hi], "tests": n}

(``temperature_c`` only when the tests logged one).  :func:`outside` compares a run's own
amplitude, frequency, velocity and temperature with it; every message it returns contains the
words "outside the card's validity envelope" and says by how much.
"""
from __future__ import annotations

import math

import numpy as np

# a run within this share of an edge is inside (the tests' own scatter)
EDGE_TOLERANCE = 0.05
KEYS = (("amplitude_mm", "amplitude", "mm"), ("frequency_hz", "frequency", "Hz"),
        ("velocity_m_per_s", "peak velocity", "m/s"), ("temperature_c", "oil temperature",
                                                        "degC"))


def envelope(rows: list[dict], temperatures_c=None) -> dict | None:
    """The envelope of fitted tests.

    Parameters
    ----------
    rows : list of dict
        Per test ``amplitude_mm``, ``frequency_hz`` and ``velocity_mms`` (the fit's per-test
        metrics).
    temperatures_c : iterable of float, optional
        The oil temperatures [degC] the tests logged (their range is kept).

    Returns
    -------
    dict or None
        The ``validity`` section; None without tests.
    """
    rows = [r for r in rows if r.get("amplitude_mm") and r.get("frequency_hz")]
    if not rows:
        return None
    a = [float(r["amplitude_mm"]) for r in rows]
    f = [float(r["frequency_hz"]) for r in rows]
    v = [float(r["velocity_mms"]) * 1e-3 for r in rows if r.get("velocity_mms")]
    out = {"amplitude_mm": [min(a), max(a)], "frequency_hz": [min(f), max(f)]}
    if v:
        out["velocity_m_per_s"] = [min(v), max(v)]
    temps = [float(x) for x in (temperatures_c or []) if x is not None and math.isfinite(x)]
    if temps:
        out["temperature_c"] = [min(temps), max(temps)]
    out["tests"] = len(rows)
    return out


def run_conditions(t, x, temperature_k=None) -> dict:
    """A run's amplitude [mm] (half its stroke), dominant frequency [Hz] (of the stroke's
    spectrum), peak velocity [m/s] and oil temperature range [degC].

    Parameters
    ----------
    t, x : array_like
        Time [s] and displacement [m].
    temperature_k : float or array_like, optional
        The oil temperature [K].
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    out = {"amplitude_mm": 0.5 * float(np.ptp(x)) * 1e3}
    if len(t) >= 4:
        v = np.gradient(x, t)
        out["velocity_m_per_s"] = float(np.max(np.abs(v)))
        n = len(t)
        dt = (t[-1] - t[0]) / (n - 1)
        spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(n)))
        k = int(np.argmax(spec[1:])) + 1 if len(spec) > 1 else 0
        if k:
            out["frequency_hz"] = float(k / (n * dt))
    if temperature_k is not None:
        T = np.atleast_1d(np.asarray(temperature_k, float)) - 273.15
        out["temperature_c"] = [float(T.min()), float(T.max())]
    return out


def outside(validity: dict | None, run: dict) -> list[str]:
    """What of a run lies outside the card's envelope, one message each (empty when inside or
    when the card has no envelope).

    Parameters
    ----------
    validity : dict or None
        The card's ``validity`` section.
    run : dict
        The run's conditions (:func:`run_conditions`): values, or [lo, hi] for a range.

    Examples
    --------
    >>> from dampfit.models.validity import outside
    >>> env = {"amplitude_mm": [5.0, 20.0], "frequency_hz": [0.5, 2.0]}
    >>> outside(env, {"amplitude_mm": 10.0, "frequency_hz": 1.0})
    []
    >>> print(outside(env, {"amplitude_mm": 1.0})[0])
    amplitude 1 mm is outside the card's validity envelope (5-20 mm fitted): 80 % below its lowest
    """
    if not validity:
        return []
    out = []
    for key, what, unit in KEYS:
        if key not in validity or key not in run:
            continue
        lo, hi = validity[key]
        got = run[key]
        g_lo, g_hi = (got if isinstance(got, (list, tuple)) else (got, got))
        tol_lo = EDGE_TOLERANCE * abs(lo) if key != "temperature_c" else 2.0
        tol_hi = EDGE_TOLERANCE * abs(hi) if key != "temperature_c" else 2.0
        if g_hi > hi + tol_hi:
            by = (f"{100 * (g_hi / hi - 1):.0f} % above" if key != "temperature_c" and hi > 0
                  else f"{g_hi - hi:.3g} {unit} above")
            out.append(f"{what} {g_hi:.4g} {unit} is outside the card's validity envelope "
                       f"({lo:.4g}-{hi:.4g} {unit} fitted): {by} its highest")
        if g_lo < lo - tol_lo:
            by = (f"{100 * (1 - g_lo / lo):.0f} % below" if key != "temperature_c" and lo > 0
                  else f"{lo - g_lo:.3g} {unit} below")
            out.append(f"{what} {g_lo:.4g} {unit} is outside the card's validity envelope "
                       f"({lo:.4g}-{hi:.4g} {unit} fitted): {by} its lowest")
    return out


def describe(validity: dict | None) -> str:
    """The envelope in one line (for an export's header), or an empty string.

    Parameters
    ----------
    validity : dict or None
        The card's ``validity`` section.
    """
    if not validity:
        return ""
    parts = []
    for key, what, unit in KEYS:
        if key in validity:
            lo, hi = validity[key]
            parts.append(f"{what} {lo:.4g}-{hi:.4g} {unit}")
    return ("validity envelope (the tests it was fitted to): " + ", ".join(parts)
            + "; outside it the model is extrapolated")
