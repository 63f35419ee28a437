"""CSV tables of the card: ``fv.csv`` (the quasi-static F-v characteristic, rebound and
compression) and ``kstar.csv`` (storage and loss stiffness K', K'' over 0.5-20 Hz at the card's
amplitude), written together into one folder (all or nothing) with ``tables.json`` saying what
they are."""
from __future__ import annotations

import json

from dampfit.common.output import atomic_folder
from dampfit.models.exporters.registry import Exporter, register_exporter
from dampfit.models.exporters.helpers import one_line


def write(card, path, force=False):
    """Write the folder ``fv.csv``, ``kstar.csv`` and ``tables.json``, all or nothing.

    ``fv.csv``: velocity [m/s], rebound force [N], compression force [N]; ``kstar.csv``:
    frequency [Hz], K' and K'' [N/m] at the card's amplitude.  The card is characterised first
    when it lacks these tables.

    Parameters
    ----------
    card : Card
        The damper card.
    path : Path
        Output folder.
    force : bool
        Replace an existing folder.

    Returns
    -------
    Path
        The folder written.
    """
    if card.fv_table is None or card.kstar is None:
        card.characterise()
    fv = card.fv_table
    ks = card.kstar
    with atomic_folder(path, force=force) as tmp:
        # the tables read with pandas.read_csv(path) and no options; what they are: tables.json
        meta = {"card_model": card.model,
                "fv.csv": "quasi-static F-v law, rebound (extension) positive",
                "kstar.csv": one_line(f"equivalent stiffness at amplitude "
                                      f"{ks['amplitude_m'] * 1e3:g} mm (first harmonic)")}
        if getattr(card, "validity", None):
            # the tests it was fitted to: outside them the tables are the model's extrapolation
            meta["validity"] = card.validity
        (tmp / "tables.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
        rows = ["velocity_m_per_s,force_rebound_n,force_compression_n"]
        rows += [f"{v:.9g},{a:.9g},{b:.9g}" for v, a, b in
                 zip(fv["velocity_m_per_s"], fv["force_rebound_n"], fv["force_compression_n"])]
        (tmp / "fv.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
        rows = ["frequency_hz,k_storage_n_per_m,k_loss_n_per_m"]
        rows += [f"{f:.9g},{a:.9g},{b:.9g}" for f, a, b in
                 zip(ks["frequency_hz"], ks["k_storage_n_per_m"], ks["k_loss_n_per_m"])]
        (tmp / "kstar.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
        grid = getattr(card, "kstar_grid", None)
        if grid:
            # the measured loops' complex stiffness per test, the model's beside it
            keys = ("amplitude_mm", "frequency_hz", "storage_n_per_m", "loss_n_per_m",
                    "model_storage_n_per_m", "model_loss_n_per_m")
            rows = ["test," + ",".join(keys)]
            rows += [csv_cell(r.get("test", "")) + "," + ",".join(
                "" if r.get(k) is None else f"{r[k]:.9g}" for k in keys) for r in grid]
            (tmp / "kstar_grid.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
            meta["kstar_grid.csv"] = ("complex stiffness of the measured loops per fitted test "
                                      "(first harmonic), the model's at the same stroke beside")
            (tmp / "tables.json").write_text(json.dumps(meta, indent=2) + "\n",
                                             encoding="utf-8")
    return path


def csv_cell(text) -> str:
    """A CSV cell: quoted when it holds a comma, a quote or a line break.

    Parameters
    ----------
    text : str
        The cell's text.
    """
    s = str(text)
    return '"' + s.replace('"', '""') + '"' if any(c in s for c in ',"\n\r') else s


register_exporter(Exporter("csv", "", "folder with fv.csv and kstar.csv", write))
