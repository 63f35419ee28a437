"""A card's measured complex-stiffness grid (``kstar_grid``): its rows grouped by amplitude,
and the rectangular table (amplitudes x frequencies) a simulator's 2-D table takes."""
from __future__ import annotations

import numpy as np


def amplitude_groups(grid: list[dict], tolerance: float = 0.05) -> list[tuple[float, list]]:
    """The rows of a card's ``kstar_grid`` grouped by amplitude (amplitudes within
    ``tolerance`` of a group's smallest are one: the measured strokes scatter about the
    planned one), each group's rows by frequency, and the group's mean amplitude [mm].

    Parameters
    ----------
    grid : list of dict
        The rows (``amplitude_mm``, ``frequency_hz``, ...).
    tolerance : float
        Relative spread of one amplitude.

    Returns
    -------
    list of (float, list of dict)

    Examples
    --------
    >>> from dampfit.models.kstargrid import amplitude_groups
    >>> rows = [{"amplitude_mm": 1.01, "frequency_hz": 4.0}, {"amplitude_mm": 0.99,
    ...         "frequency_hz": 2.0}, {"amplitude_mm": 2.0, "frequency_hz": 2.0}]
    >>> [(round(a, 2), [r["frequency_hz"] for r in g]) for a, g in amplitude_groups(rows)]
    [(1.0, [2.0, 4.0]), (2.0, [2.0])]
    """
    groups: list[list[dict]] = []
    for r in sorted(grid, key=lambda r: r["amplitude_mm"]):
        if groups and r["amplitude_mm"] <= groups[-1][0]["amplitude_mm"] * (1 + tolerance):
            groups[-1].append(r)
        else:
            groups.append([r])
    return [(float(np.mean([r["amplitude_mm"] for r in g])),
             sorted(g, key=lambda r: r["frequency_hz"])) for g in groups]


def rectangular(grid: list[dict]):
    """The grid as a full table when every amplitude has the same frequencies (to 1 %; a
    point measured twice is their mean):
    (amplitudes [m], frequencies [Hz], storage [N/m], loss [N/m]) with the tables indexed
    [amplitude, frequency]; None when it is not one (a value missing at some point).

    Parameters
    ----------
    grid : list of dict
        A card's ``kstar_grid``.
    """
    groups = []
    for a, rows in amplitude_groups(grid):
        merged = []   # a point measured twice (a file cut in two tests): their mean
        for r in rows:
            if merged and abs(r["frequency_hz"] / merged[-1][0]["frequency_hz"] - 1.0) <= 0.01:
                merged[-1].append(r)
            else:
                merged.append([r])
        groups.append((a, [{k: float(np.mean([r[k] for r in m])) for k in
                            ("frequency_hz", "storage_n_per_m", "loss_n_per_m")}
                           for m in merged]))
    if not groups:
        return None
    f0 = [r["frequency_hz"] for r in groups[0][1]]
    for _, rows in groups[1:]:
        f = [r["frequency_hz"] for r in rows]
        if len(f) != len(f0) or any(abs(a / b - 1.0) > 0.01 for a, b in zip(f, f0)):
            return None
    amps = np.array([a * 1e-3 for a, _ in groups])
    freqs = np.array([float(np.mean([rows[j]["frequency_hz"] for _, rows in groups]))
                      for j in range(len(f0))])
    storage = np.array([[r["storage_n_per_m"] for r in rows] for _, rows in groups])
    loss = np.array([[r["loss_n_per_m"] for r in rows] for _, rows in groups])
    return amps, freqs, storage, loss
