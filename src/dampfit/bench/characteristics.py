"""Characteristic values of a conditioned test and the F-v characteristic of a campaign.

Per test, over its evaluated cycles:

- peak rebound / compression force at peak velocity: median force where the piston passes
  mid-stroke (|x - mean| < 10 % of the amplitude, i.e. within 0.5 % of the peak velocity),
  moving in rebound (v > 0) and in compression (v < 0); compression forces are negative;
- maximum tension and compression forces;
- energy per cycle E = loop work of F dx / cycles [J], c_eq = E / (pi omega A^2) [N s/m];
- first-harmonic K', K'' [N/m] and loss angle (models.frequency.first_harmonic).
"""
from __future__ import annotations

import numpy as np

from dampfit.models.frequency import first_harmonic

from dampfit.bench.campaign import Campaign, Test
from dampfit.bench.condition import loop_work


def characteristics(test: Test) -> dict:
    """The engineering characteristics of a test's evaluated (steady) cycles.

    The forces at peak velocity are the medians of the force where the piston passes
    mid-stroke (within 10 % of the amplitude of the mean position), per direction.

    Parameters
    ----------
    test : Test
        A conditioned test with its nominal excitation.

    Returns
    -------
    dict
        ``peak_force_rebound_n``, ``peak_force_compression_n`` (None when that direction has no
        sample near mid-stroke), ``max_force_n``, ``min_force_n`` [N], ``energy_per_cycle_j``
        [J], ``c_eq_ns_per_m`` = E / (pi omega A^2) [N s/m], and when the first harmonic can be
        fitted ``k_storage_n_per_m``, ``k_loss_n_per_m`` [N/m] and ``loss_angle_deg``.  Empty
        for a test without a nominal excitation or with fewer than 10 samples.
    """
    s = test.steady()
    n = test.nominal
    if n is None or len(s.t) < 10:
        return {}
    x, f = s.x, s.force
    # (not .get(..., np.gradient(...)): that computes the default, a long record's 0.3 s)
    v = s.channels["velocity"] if "velocity" in s.channels else np.gradient(x, s.t)
    near = np.abs(x - n.mean) < 0.1 * n.amplitude
    reb = near & (v > 0)
    com = near & (v < 0)
    cycles = max(int(round((s.t[-1] - s.t[0]) * n.frequency)), 1)
    E = loop_work(x, f) / cycles
    w = 2 * np.pi * n.frequency
    out = {
        "peak_force_rebound_n": float(np.median(f[reb])) if reb.any() else None,
        "peak_force_compression_n": float(np.median(f[com])) if com.any() else None,
        "max_force_n": float(f.max()), "min_force_n": float(f.min()),
        "energy_per_cycle_j": float(E),
        "c_eq_ns_per_m": float(E / (np.pi * w * n.amplitude ** 2)),
    }
    try:
        h = first_harmonic(s.t, x - n.mean, f, n.frequency)
        out.update(k_storage_n_per_m=h.k_storage, k_loss_n_per_m=h.k_loss,
                   loss_angle_deg=float(np.degrees(h.loss_angle)))
    except ValueError:
        pass
    return out


def fv_table(camp: Campaign) -> list[dict]:
    """Peak force against peak velocity, rebound and compression, one row per test, sorted by
    velocity (the damper's force-velocity characteristic)."""
    rows = []
    for t in camp.tests:
        # ingest has computed them once already (a long record costs a second each)
        c = t.meta["characteristics"] if "characteristics" in t.meta else characteristics(t)
        if not c:
            continue
        rows.append({"test": t.name, "velocity_mms": t.nominal.velocity * 1e3,
                     "amplitude_mm": t.nominal.amplitude * 1e3,
                     "frequency_hz": t.nominal.frequency,
                     "force_rebound_n": c["peak_force_rebound_n"],
                     "force_compression_n": c["peak_force_compression_n"]})
    return sorted(rows, key=lambda r: r["velocity_mms"])
