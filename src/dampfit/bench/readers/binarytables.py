"""What the readers of binary table formats (MATLAB, TDMS, MDF4) share: a table of named
columns, the choice of the tables that hold a displacement and a force, and their records."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dampfit.models import units as U
from dampfit.bench.record import IngestError, RawRecord
from dampfit.bench.readers.columns import Column, ColumnTable, Options, assemble


@dataclass
class Table:
    """A table of equal-length columns found in a structured file (MATLAB, TDMS, MDF4).

    Parameters
    ----------
    label : str
        Where in the file it is: a variable, a struct, a group.
    columns : list of Column
        Its columns.
    headerless : bool
        A plain matrix: columns known by position only.
    rate : float, optional
        Sample rate [Hz] from the file (a sample-rate variable), if any.
    time_default : int, optional
        Index of the time column the format gives (``wf_increment``, the master channel).
    notes : list of str
        What the reader did (transposed, interpolated ...).
    start : datetime, optional
        Absolute time of the first sample, when the file gives it.
    """
    label: str                  # where in the file: a variable, a struct, a group
    columns: list[Column]
    headerless: bool = False    # a plain matrix: columns known by position only
    rate: float | None = None   # Hz, from the file (a sample-rate variable), if any
    time_default: int | None = None  # index of a time the format gives (wf_increment, master)
    notes: list[str] = field(default_factory=list)
    start: object = None        # absolute time of the first sample, when the file gives it


def column(header: str, leaf: str, file_unit: str | None, values, pos: int | None,
           src: str) -> Column:
    """A column named ``header`` (as shown) whose name ``leaf`` carries the aliases and maybe a
    unit (``force_kN``, ``Kraft [kN]``); a unit property of the file wins over none, and a
    conflict between the two is an error."""
    name, unit = U.parse_header(leaf)
    fu = U.norm_unit(file_unit) if file_unit else None
    if fu is not None and fu not in U.UNITS:
        fu = None
    if unit is not None and fu is not None and unit != fu:
        raise IngestError(f"{src}: {header!r} has unit {unit!r} in its name but {file_unit!r} "
                          "in the file (mixed units)")
    return Column(header, name, unit or fu, values, False, pos)


def _finds(table: Table, opts: Options, ch: str) -> bool:
    want = opts.columns.get(ch)
    for c in table.columns:
        if want is not None and (c.header == want or c.name == want):
            return True
        if want is None and not table.headerless and U.channel_of(c.name) == ch:
            return True
    return False


def records(src: str, tables: list[Table], opts: Options, kind: str, notes: list[str],
            meta: dict | None = None) -> list[RawRecord]:
    """Records of the tables that hold a displacement and a force (by name, alias or
    ``--column``); when none does, the only table (or the only headerless one) read by
    position, else an error listing what the file holds."""
    usable = [t for t in tables if len(t.columns) >= 1]
    named = [t for t in usable if _finds(t, opts, "displacement") and _finds(t, opts, "force")]
    if not named:
        plain = [t for t in usable if t.headerless] or usable
        if len(plain) == 1 and (plain[0].headerless or opts.columns):
            named = plain
        else:
            what = "; ".join(f"{t.label}: " + ", ".join(c.header for c in t.columns[:12])
                             + (" ..." if len(t.columns) > 12 else "") for t in usable[:8])
            raise IngestError(f"{src}: no {kind} with a displacement and a force channel "
                              f"(names like displacement/Weg/stroke and force/Kraft/load, or "
                              f"--column CH=NAME); the file holds: {what or 'no numeric data'}")
    out = []
    for t in named:
        name = src if len(named) == 1 else f"{src}#{t.label}"
        o = opts if opts.rate is not None or t.rate is None else \
            Options(**{**opts.__dict__, "rate": t.rate})
        n = len(np.asarray(t.columns[0].values))
        preview = ([" ".join(f"{float(np.asarray(c.values)[k]):.7g}" for c in t.columns)
                    for k in range(min(3, n))] if t.headerless else None)
        tab = ColumnTable(name, t.columns, np.arange(1, n + 1), "sample", t.headerless,
                          preview, t.start, t.time_default, dict(meta or {}))
        rec = assemble(tab, o, list(notes) + t.notes, [])
        out.append(rec)
    return out


def equal_length(cols: list[Column]) -> list[Column]:
    """The columns of the most common length (at least 2 samples): the ones that form a
    table (scalars, short settings vectors and other records are left out)."""
    lens = [len(np.asarray(c.values)) for c in cols]
    counts: dict[int, int] = {}
    for n in lens:
        if n >= 2:
            counts[n] = counts.get(n, 0) + 1
    if not counts:
        return []
    best = max(counts, key=lambda n: (counts[n], n))
    return [c for c, n in zip(cols, lens) if n == best]
