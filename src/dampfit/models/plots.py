"""Pictures of a card: the measured complex stiffness over its grid against the model's."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def kstar_grid_plot(grid: list[dict], path, title: str = "", force: bool = False) -> Path:
    """Storage and loss stiffness [MN/m] against frequency, one colour per amplitude: the
    measured loops as markers, the model at the same strokes as lines (PNG, atomically).

    Parameters
    ----------
    grid : list of dict
        A card's ``kstar_grid``.
    path : str or Path
        The PNG file.
    title : str
        The picture's title.
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path
    """
    from dampfit.common.figures import png, pyplot
    from dampfit.common.output import atomic_write

    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.0))
    from dampfit.models.kstargrid import amplitude_groups

    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, (a, rows) in enumerate(amplitude_groups(grid)):
        f = np.array([r["frequency_hz"] for r in rows])
        c = colours[j % len(colours)]
        for ax, meas, mod in ((axes[0], "storage_n_per_m", "model_storage_n_per_m"),
                              (axes[1], "loss_n_per_m", "model_loss_n_per_m")):
            ax.plot(f, [r[meas] / 1e6 for r in rows], "o", color=c, label=f"{a:.3g} mm measured")
            ym = [r.get(mod) for r in rows]
            if all(v is not None for v in ym):
                ax.plot(f, np.array(ym) / 1e6, "-", color=c, label=f"{a:.3g} mm model")
    for ax, what in zip(axes, ("storage K' [MN/m]", "loss K'' [MN/m]")):
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(what)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    fig.suptitle(title or "complex stiffness: measured loops against the model")
    fig.tight_layout()
    return atomic_write(path, png(fig), force=force)
