"""Columns to channels, shared by every reader of tables (delimited text, MATLAB, TDMS, MDF4).

A reader hands over its columns (header as written, name and unit parsed from it or from the
file's own unit property, values) and :func:`assemble` decides which column is which channel
(``--column`` by name or by 1-based position, else the English/German name aliases of
:mod:`dampfit.models.units`, engineering columns before raw volts), converts to SI and checks the time
base.  Column maps (``--column-map FILE``, or ``FILE.columns.json|toml|csv`` beside a data
file) name the columns of files that carry no names, the way ``--signal-map`` names CAN
signals::

    # f.txt.columns.toml                 # f.txt.columns.json
    time = 1                             {"time": 1,
    displacement = {column = 2, unit = "mm"}  "displacement": {"column": 2, "unit": "mm"},
    force = {column = 4, unit = "N"}      "force": {"column": 4, "unit": "N"}}

    # f.txt.columns.csv: channel,column[,unit]
    channel,column,unit
    time,1,s
    displacement,2,mm
"""
from __future__ import annotations

import csv
import io
import json
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from dampfit.models import units as U
from dampfit.bench.record import IngestError, RawRecord

CHANNELS = ("time", "displacement", "force", "temperature", "velocity", "control", "current",
            "voltage")
MAP_SUFFIXES = (".columns.json", ".columns.toml", ".columns.csv")


@dataclass
class Options:
    """Reader overrides (all optional)."""

    columns: dict[str, str] = field(default_factory=dict)  # channel -> column header or position
    units: dict[str, str] = field(default_factory=dict)    # channel -> unit
    flip: set[str] = field(default_factory=set)            # channels to negate
    rate: float | None = None                              # Hz, when there is no time column
    column_map: str | None = None                          # a column-map file (--column-map)


@dataclass
class Column:
    """One column of a table as a reader found it, before it is assigned to a channel.

    Parameters
    ----------
    header : str
        As written in the file (or a made-up label, ``"column 3"``).
    name : str
        The name the channel aliases are matched against (unit stripped).
    unit : str or None
        Normalised unit (:func:`dampfit.models.units.norm_unit`), None when none is written.
    values : ndarray or pandas.Series
        Float values, or date-time stamps when ``is_time``.
    is_time : bool
        Whether the column holds date-time stamps.
    position : int, optional
        1-based position for ``--column CH=N`` (None: not addressable by position).
    """
    header: str                # as written in the file (or a made-up label: "column 3")
    name: str                  # name for the aliases (unit stripped)
    unit: str | None           # normalised unit, or None
    values: object             # float array, or a pandas Series of Timestamps (is_time)
    is_time: bool = False      # date-time stamps
    position: int | None = None  # 1-based position for --column CH=N (None: not addressable)


# ------------------------------------------------------------------------------- column maps
def parse_map_text(text: str, toml: bool):
    """A saved map's document (column maps here, the CAN reader's signal maps): TOML or JSON.
    Raises the parser's own error; the callers name the file."""
    if not toml:
        return json.loads(text)
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    return tomllib.loads(text)


def load_column_map(path: str | Path) -> tuple[dict[str, str], dict[str, str]]:
    """(columns, units) of a column-map file: JSON, TOML or CSV (see the module doc)."""
    path = Path(path)
    if not path.is_file():
        raise IngestError(f"{path}: no such column-map file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise IngestError(f"{path}: cannot be read as a column map ({exc})") from None
    low = path.name.lower()
    try:
        if low.endswith(".csv"):
            rows = [r for r in csv.reader(io.StringIO(text)) if r and any(c.strip() for c in r)
                    and not r[0].lstrip().startswith("#")]
            if rows and rows[0][0].strip().lower() == "channel":
                rows = rows[1:]
            doc = {}
            for k, r in enumerate(rows):
                if len(r) < 2:
                    raise ValueError(f"row {k + 1}: expected channel,column[,unit]")
                doc[r[0].strip()] = ({"column": r[1].strip(), "unit": r[2].strip()}
                                     if len(r) > 2 and r[2].strip() else r[1].strip())
        else:
            doc = parse_map_text(text, toml=low.endswith(".toml"))
    except Exception as exc:
        raise IngestError(f"{path}: not a valid column map ({exc})") from None
    if isinstance(doc, dict):
        doc = doc.get("columns", doc)
    if not isinstance(doc, dict):
        raise IngestError(f"{path}: expected channel = column entries")
    columns, units = {}, {}
    for ch, v in doc.items():
        if ch not in CHANNELS:
            raise IngestError(f"{path}: unknown channel {ch!r}; channels: {', '.join(CHANNELS)}")
        if isinstance(v, dict):
            if "column" not in v:
                raise IngestError(f"{path}: {ch}: expected {{column = N or NAME, unit = ...}}")
            col, unit = v["column"], v.get("unit")
        else:
            col, unit = v, None
        if isinstance(col, bool) or not isinstance(col, (int, str)) or col == "":
            raise IngestError(f"{path}: {ch}: the column must be a 1-based position or a name, "
                              f"not {col!r}")
        columns[ch] = str(col)
        if unit:
            units[ch] = str(unit)
    return columns, units


def sidecar_map(path: Path) -> Path | None:
    """The column map beside a data file: FILE.columns.json|toml|csv (or STEM.columns.*)."""
    for base in (path.name, path.stem):
        for suf in MAP_SUFFIXES:
            side = path.with_name(base + suf)
            if side.is_file():
                return side
    return None


def is_column_map(path: Path) -> bool:
    """Whether a file is a column map by its name (``*.columns.json``, ``.toml`` or ``.csv``), so
    that a map in a campaign folder is not read as data.

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    bool
    """
    return path.name.lower().endswith(MAP_SUFFIXES)


def with_map(path: Path, opts: Options) -> tuple[Options, str | None]:
    """The options with the column map (``--column-map``, else the sidecar) filled in under
    the flags: a flag wins over the map."""
    src = opts.column_map or sidecar_map(path)
    if src is None:
        return opts, None
    cols, units = load_column_map(src)
    return replace(opts, columns={**cols, **opts.columns}, units={**units, **opts.units}), str(src)


# ---------------------------------------------------------------------------------- assemble
def _headerless_error(src: str, cols: list[Column], preview: list[str], where: str) -> IngestError:
    """Say what the file holds and the flags that would read it."""
    n = len(cols)
    # a guess at the time column: the first one that rises by a constant step
    guess = None
    for c in cols:
        v = np.asarray(c.values, dtype=float)[:1000]
        d = np.diff(v[np.isfinite(v)])
        if len(d) > 2 and (d > 0).all() and np.ptp(d) <= 1e-3 * np.median(d) + 1e-12:
            guess = c.position
            break
    rest = [c.position for c in cols if c.position != guess]
    flags = []
    if guess is not None:
        flags.append(f"--column time={guess}")
    if len(rest) >= 2:
        flags += [f"--column displacement={rest[0]}", f"--column force={rest[-1]}",
                  "--unit displacement=mm", "--unit force=N"]
    shown = " | ".join(preview[:3])
    return IngestError(
        f"{src}, {where} 1: {n} columns of numbers without a header row of names (first rows: "
        f"{shown}); say which column is which by 1-based position, e.g. {' '.join(flags)} "
        f"(time in s unless --unit time=...; without a time column --sample-rate HZ), or put a "
        f"column map beside the file ({Path(src).name}.columns.toml with lines like "
        f"'force = {{column = {rest[-1] if rest else 2}, unit = \"N\"}}')")


@dataclass
class ColumnTable:
    """What a reader found in a file: its columns and how its samples are labelled.

    Attributes
    ----------
    src : str
        The file (``path#group`` for one table of several).
    cols : list of Column
        Its columns.
    rows : numpy.ndarray
        The labels of the samples in messages (1-based line numbers for text, sample numbers
        for binary files).
    where : str
        The word for them (``line``, ``sample``).
    headerless : bool
        No header row: columns are chosen by position only.
    preview : list of str or None
        The first data lines, shown when a headerless file's columns are not named.
    start : datetime or None
        The record's start, where the format gives it.
    time_default : int or None
        The index in ``cols`` of a time the format gives (TDMS ``wf_increment``, an MDF master
        channel), used when no ``--column time=...`` is given.
    meta : dict
        The reader's metadata for the record.
    """

    src: str
    cols: list
    rows: np.ndarray
    where: str = "line"
    headerless: bool = False
    preview: list | None = None
    start: object = None
    time_default: int | None = None
    meta: dict = field(default_factory=dict)


def _explicit_columns(tab: ColumnTable, opts: Options):
    """The columns ``--column CH=NAME|POSITION`` names; ``(chosen, control unit hint)``."""
    src, cols = tab.src, tab.cols
    headers = [c.header for c in cols]
    listing = headers if not tab.headerless else [f"{len(cols)} unnamed columns 1-{len(cols)}"]
    chosen: dict[str, int] = {}
    control_hint = None  # --column current=... / voltage=...: the control input, its quantity
    for ch, col in opts.columns.items():
        idx = [i for i, c in enumerate(cols) if c.header == col or c.name == col]
        if not idx and str(col).strip().isdigit():
            pos = int(str(col).strip())
            idx = [i for i, c in enumerate(cols) if c.position == pos]
            if not idx:
                raise IngestError(f"{src}: --column {ch}={col}: there is no column {pos}; "
                                  f"the file has columns 1-{max(c.position or 0 for c in cols)}"
                                  + ("" if tab.headerless else f" ({headers})"))
        if not idx:
            raise IngestError(f"{src}: --column {ch}={col!r}: no such column; columns: "
                              f"{listing}")
        if ch in ("current", "voltage"):
            ch, control_hint = "control", {"current": "a", "voltage": "v"}[ch]
        chosen[ch] = idx[0]
    return chosen, control_hint


def _choose_columns(tab: ColumnTable, opts: Options, notes: list[str]):
    """Which column is which channel: those named, then by header (an engineering column
    before a raw one), or by position in a headerless file; ``(chosen, control unit hint)``."""
    src, cols = tab.src, tab.cols
    headers = [c.header for c in cols]
    listing = headers if not tab.headerless else [f"{len(cols)} unnamed columns 1-{len(cols)}"]
    chosen, control_hint = _explicit_columns(tab, opts)
    if tab.headerless and not chosen:
        raise _headerless_error(src, cols, tab.preview or [], tab.where)
    if tab.time_default is not None and "time" not in chosen:
        chosen["time"] = tab.time_default
    if not tab.headerless:
        candidates: dict[str, list[int]] = {}
        for i, c in enumerate(cols):
            if i in chosen.values():
                continue
            ch = "time" if c.is_time else U.channel_of(c.name)
            if ch == "control" and U.control_unit(c.name, c.unit) is None:
                continue  # a "command [mm]" column: not a control input
            if ch is not None and ch not in chosen:
                candidates.setdefault(ch, []).append(i)
        for ch, idx in candidates.items():
            eng = [i for i in idx if ch == "control" or not U.is_raw(cols[i].name, cols[i].unit)]
            pick = (eng or idx)[0]
            chosen[ch] = pick
            ignored = [headers[i] for i in idx if i != pick]
            if ignored:
                notes.append(f"{ch}: used column {headers[pick]!r}, ignored "
                             + ", ".join(repr(x) for x in ignored)
                             + (" (raw volts)" if eng and len(eng) < len(idx) else ""))
    else:
        unused = [str(c.position) for i, c in enumerate(cols) if i not in chosen.values()]
        notes.append("no header row: columns by position ("
                     + ", ".join(f"{ch}={cols[i].position}" for ch, i in chosen.items()) + ")"
                     + (f"; not used: column(s) {', '.join(unused)}" if unused else ""))
    for need in ("displacement", "force"):
        if need not in chosen:
            raise IngestError(f"{src}: no {need} column among {listing}; name it with "
                              f"--column {need}=NAME" + (" or =POSITION" if tab.headerless
                                                         else ""))
    if "time" not in chosen and opts.rate is None:
        raise IngestError(f"{src}: no time column among {listing}; name it with --column "
                          "time=NAME or give the sample rate with --sample-rate HZ")
    return chosen, control_hint


def _unit_of(src: str, ch: str, col: Column, opts: Options, control_hint, quality) -> str:
    """The unit of a channel's column: ``--unit``, the header's, the control's hint, or the
    channel's default (said in the quality notes); checked against the channel's quantity."""
    v = col.values
    unit = opts.units.get(ch) or col.unit
    if ch == "control":  # a current or a voltage: volts are not raw here
        unit = (opts.units.get("current") or opts.units.get("voltage") or unit
                or U.control_unit(col.name, None) or control_hint)
        if unit is None:
            raise IngestError(f"{src}: control column {col.header!r} has no unit: "
                              "give --unit control=A (or V, mA)")
    if unit is not None:
        unit = U.norm_unit(unit)
        if unit not in U.UNITS:
            raise IngestError(f"{src}: unknown unit {unit!r} for {ch}")
    if unit is None:
        unit = {"time": "s", "displacement": "mm", "force": "n", "temperature": "degc",
                "velocity": "mm/s"}.get(ch)
        msg = f"no unit for {ch} column {col.header!r}: assumed {unit}"
        if ch == "time":
            # say what seconds imply: a logger counting milliseconds reads as a 1 Hz
            # record of 17-minute cycles
            dt = np.diff(np.asarray(v, dtype=float)[:2000])
            dt = dt[np.isfinite(dt) & (dt > 0)]
            if len(dt) and float(np.median(dt)) >= 0.05:
                msg += (f" (a sample every {float(np.median(dt)):.3g} s: if the "
                        "column counts milliseconds, give --unit time=ms)")
        quality.append(msg)
    q = U.UNITS[unit][0]
    if ch == "control":
        if q not in U.CONTROL_QUANTITIES:
            raise IngestError(f"{src}: control column {col.header!r} has unit "
                              f"{unit!r} ({q}), expected a current (A) or a voltage (V)")
    elif q == "voltage":
        raise IngestError(f"{src}: the only {ch} column {col.header!r} is in volts; "
                          "give an engineering column or convert it first")
    elif q != U.QUANTITY_OF_CHANNEL.get(ch, q):
        raise IngestError(f"{src}: {ch} column {col.header!r} has unit {unit!r} "
                          f"({q}), expected a {U.QUANTITY_OF_CHANNEL[ch]}")
    return unit


def _drop_dropouts(tab: ColumnTable, channels: dict, colnames: dict, quality: list[str]):
    """Rows with a missing value taken out, the record cut there; ``(channels, lines, cuts)``."""
    src, where, lines = tab.src, tab.where, tab.rows
    n = len(lines)
    for ch in [c for c in channels if c not in ("time", "displacement", "force")]:
        if not np.isfinite(channels[ch]).any():  # an empty optional column
            quality.append(f"{ch} column {colnames[ch]!r} holds no values: not used")
            del channels[ch]
    bad = np.zeros(n, dtype=bool)
    for v in channels.values():
        bad |= ~np.isfinite(v)
    if bad.all() or (~bad).sum() < 2:
        raise IngestError(f"{src}: no row with every channel filled "
                          f"({', '.join(colnames[c] for c in channels)})")
    if not bad.any():
        return channels, lines, []
    runs = _nan_runs(bad)
    spans = [f"{where} {lines[a]}" if a == b else f"{where}s {lines[a]}-{lines[b]}"
             for a, b in runs]
    keep = ~bad
    # the record is cut at each dropout: the index (after removal) where a piece starts
    new_index = np.cumsum(keep) - 1
    cuts = sorted({int(new_index[b] + 1) for a, b in runs
                   if 0 < new_index[b] + 1 < keep.sum()})
    quality.append(f"{int(bad.sum())} row(s) with a missing value (a channel dropout) in "
                   f"{len(runs)} run(s): {', '.join(spans[:5])}"
                   + (f" and {len(spans) - 5} more" if len(spans) > 5 else "")
                   + "; the record is cut there, the cycles that touch a dropout are not "
                   "evaluated")
    return {k: v[keep] for k, v in channels.items()}, lines[keep], cuts


def _check_time(tab: ColumnTable, t: np.ndarray, lines) -> None:
    """Time must rise: a step back or a repeated stamp is an error naming its line."""
    src, where = tab.src, tab.where
    dt = np.diff(t)
    if np.any(dt < 0):
        k = int(np.argmax(dt < 0)) + 1
        raise IngestError(f"{src}, {where} {lines[k]}: time goes backwards "
                          f"({t[k - 1] + 0:.6g} s, then {t[k]:.6g} s)")
    if np.any(dt == 0):
        k = int(np.argmax(dt == 0)) + 1
        raise IngestError(f"{src}, {where} {lines[k]}: duplicated time stamp {t[k]:.6g} s "
                          f"(same as {where} {lines[k - 1]}); "
                          f"{int(np.sum(dt == 0))} duplicate(s) in all")


def assemble(tab: ColumnTable, opts: Options, notes: list[str],
             quality: list[str]) -> RawRecord:
    """One :class:`RawRecord` from a reader's columns.

    Parameters
    ----------
    tab : ColumnTable
        The columns the reader found and how its samples are labelled.
    opts : Options
        ``--column``, ``--unit``, ``--flip``, ``--sample-rate``.
    notes, quality : list of str
        The record's notes and quality lines so far (appended to).

    Returns
    -------
    RawRecord
        The channels in SI units, time from zero, rows with a missing value taken out.

    Raises
    ------
    IngestError
        A column named that is not there, no displacement or force or time, a unit of the
        wrong quantity, no full row, time that does not rise (the message names the file and
        the line).
    """
    src, cols = tab.src, tab.cols
    chosen, control_hint = _choose_columns(tab, opts, notes)
    start = tab.start
    channels, used_units, colnames = {}, {}, {}
    for ch, i in chosen.items():
        col = cols[i]
        v = col.values
        colnames[ch] = col.header
        if ch == "time" and col.is_time:
            ts = v
            start = ts.iloc[0].to_pydatetime()
            v = (ts - ts.iloc[0]).dt.total_seconds().to_numpy()
            used_units[ch] = "date-time"
            notes.append("absolute date-time stamps: time kept relative to the first sample, "
                         f"start {start.isoformat()}")
        else:
            unit = _unit_of(src, ch, col, opts, control_hint, quality)
            # U.to_si (values * factor + offset) with one temporary less: the same numbers
            _, factor, offset = U.UNITS[unit]
            v = np.multiply(np.asarray(v, dtype=float), factor)
            v += offset
            used_units[ch] = unit
        if ch in opts.flip:
            v = -v
            notes.append(f"{ch} sign flipped on request")
        channels[ch] = np.asarray(v, dtype=float)
    if "time" not in channels:
        channels["time"] = np.arange(len(tab.rows)) / opts.rate
        notes.append(f"no time column: time from the sample rate {opts.rate:g} Hz")
    channels, lines, cuts = _drop_dropouts(tab, channels, colnames, quality)
    t = channels.pop("time")
    t = t - t[0]
    _check_time(tab, t, lines)
    return RawRecord(source=src, t=t, channels=channels, columns=colnames, units=used_units,
                     start=start, notes=notes, quality=quality, cuts=cuts, meta=tab.meta)


def _nan_runs(bad: np.ndarray) -> list[tuple[int, int]]:
    if not bad.any():
        return []
    d = np.diff(np.concatenate([[0], bad.astype(int), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1))
