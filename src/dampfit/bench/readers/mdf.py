"""Analog channels of ASAM MDF files (``.mf4``, ``.mdf``: CANape, Dewesoft, catman exports),
with asammdf.

Channel names and units come from the file, and the physical values through the file's own
conversions (asammdf applies them: a linear, rational or table conversion of raw counts).  Each
channel group has its master channel (time, in s); the record's time base is the master of
the group that holds the displacement and the force (or, when they sit in groups of different
rates, of the force's group: the other channels are linearly interpolated onto it within their
own span, and said).

An MDF4 file that holds CAN bus frames (the ASAM bus-logging channels ``CAN_DataFrame``, as
python-can, CANape and Vector loggers write them) and no analog displacement or force channel
is a CAN log: :func:`holds_bus_frames` tells, and the ingest registry sends it to the CAN
reader (decoded with a DBC), as before.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from dampfit.models import units as U
from dampfit.bench.record import IngestError, RawRecord
from dampfit.bench.readers.columns import Options, with_map
from dampfit.bench.readers.binarytables import Table, column, records

MDF_SUFFIXES = (".mf4", ".mdf", ".mf3")
BUS_PREFIXES = ("CAN_DataFrame", "CAN_RemoteFrame", "CAN_ErrorFrame", "CANFD_DataFrame")


def _open(path: Path):
    try:
        from asammdf import MDF
    except ImportError:  # pragma: no cover - a dependency of dampfit
        raise IngestError(f"{path}: reading MDF needs asammdf (pip install asammdf)") from None
    try:
        return MDF(str(path))
    except Exception as exc:
        msg = (f"{path}: not a readable MDF file ({type(exc).__name__}: {exc}); "
               "expected an ASAM MDF 3/4 measurement file")
        _release_quietly(exc)
        raise IngestError(msg) from None


def _release_quietly(exc: BaseException) -> None:
    """Free what a failed ``MDF(...)`` left in the frames of ``exc`` now, not at some later
    garbage collection: asammdf's ``MDF4.__del__`` on a half-made object raises
    AttributeError ('no attribute _file'), which Python would print as "Exception ignored
    in ..." with a traceback in the middle of a campaign's output.  That one error is
    swallowed here; any other goes to the usual hook."""
    import gc
    import sys
    import traceback

    hook = sys.unraisablehook

    def ignore(unraisable):
        if not (isinstance(unraisable.exc_value, AttributeError)
                and "MDF" in type(unraisable.object).__qualname__
                + getattr(unraisable.object, "__qualname__", "")):
            hook(unraisable)

    sys.unraisablehook = ignore
    try:
        seen = set()
        while exc is not None and id(exc) not in seen:   # the chain asammdf raised through
            seen.add(id(exc))
            traceback.clear_frames(exc.__traceback__)
            exc = exc.__context__ or exc.__cause__
        gc.collect()   # the half-made object sits in a reference cycle of its own
    finally:
        sys.unraisablehook = hook


def holds_bus_frames(path: Path) -> bool:
    """True for an MDF4 bus log (CAN_DataFrame channels) without an analog displacement and
    force channel: a log for the CAN reader.  A file asammdf cannot open is not a bus log here
    (the MDF reader then says what is wrong with it)."""
    try:
        mdf = _open(path)
    except IngestError:
        return False
    try:
        names = list(mdf.channels_db)
        bus = any(n.startswith(BUS_PREFIXES) for n in names)
        if not bus:
            return False
        analog = {U.channel_of(U.parse_header(n)[0]) for n in names
                  if not n.startswith(BUS_PREFIXES)}
        return not {"displacement", "force"} <= analog
    finally:
        mdf.close()


def read_mdf(path: str | Path, options: Options | None = None) -> list[RawRecord]:
    """Read the analog channels of an MDF file into one record."""
    path = Path(path)
    opts, mapfile = with_map(path, options or Options())
    p = str(path)
    mdf = _open(path)
    try:
        signals = []  # (group, name, unit, samples, timestamps)
        for g, grp in enumerate(mdf.groups):
            master = mdf.masters_db.get(g)
            for i, ch in enumerate(grp.channels):
                if i == master or ch.name.startswith(BUS_PREFIXES) or not ch.name:
                    continue
                try:
                    s = mdf.get(group=g, index=i)
                except Exception:  # a channel asammdf cannot decode: not an analog channel
                    continue
                v = np.asarray(s.samples)
                if v.dtype.kind not in "fiub" or v.ndim != 1 or len(v) < 2:
                    continue
                signals.append((g, ch.name, s.unit or None, v.astype(float),
                                np.asarray(s.timestamps, dtype=float)))
    except Exception as exc:
        raise IngestError(f"{p}: the MDF file cannot be read to its end ({type(exc).__name__}: "
                          f"{exc}); truncated?") from None
    finally:
        mdf.close()
    if not signals:
        raise IngestError(f"{p}: no analog channel with samples in this MDF file (truncated, "
                          "or bus frames only without a DBC); expected channels such as "
                          "displacement and force")

    def channel(sig) -> str | None:
        name = sig[1]
        for ch, want in opts.columns.items():
            if want == name or want == U.parse_header(name)[0]:
                return ch
        return U.channel_of(U.parse_header(name)[0])

    # the time base: the group holding the force (and displacement) channel
    groups = sorted({s[0] for s in signals})
    found = {g: {channel(s) for s in signals if s[0] == g} for g in groups}

    def score(g):
        return ("force" in found[g], "displacement" in found[g],
                len(next(s for s in signals if s[0] == g)[4]))

    base = max(groups, key=score)
    tb = next(s for s in signals if s[0] == base)[4]
    have = {channel(s) for s in signals if s[0] == base} - {None}
    foreign = []
    for s in signals:  # channels of other groups that this group lacks
        ch = channel(s)
        if s[0] != base and ch is not None and ch not in have:
            foreign.append(s)
            have.add(ch)
    notes = [f"read as an MDF file (asammdf): time base the master channel of group {base}"
             f" ({len(tb)} samples)"]
    keep = np.ones(len(tb), dtype=bool)
    for s in foreign:
        keep &= (tb >= s[4][0]) & (tb <= s[4][-1])
    if foreign:
        notes.append("interpolated onto it (linear, within their own span): "
                     + ", ".join(f"{s[1]!r} (group {s[0]}, {len(s[4])} samples)"
                                 for s in foreign))
        if keep.sum() < len(tb):
            notes.append(f"{int((~keep).sum())} base samples outside the span of the "
                         "interpolated channels dropped")
    tbk = tb[keep]
    cols = [column("time", "time", "s", tbk, None, p)]
    pos = 1
    for s in signals:
        if s[0] == base:
            cols.append(column(s[1], s[1], s[2], s[3][keep], pos, p))
            pos += 1
    for s in foreign:
        cols.append(column(s[1], s[1], s[2], np.interp(tbk, s[4], s[3]), None, p))
    if mapfile:
        notes.append(f"columns named by the column map {mapfile}")
    table = Table(f"group{base}", cols, time_default=0)
    return records(p, [table], opts, "channel group", notes, {"format": "MDF"})
