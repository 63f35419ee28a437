"""NI LabVIEW TDMS files, with npTDMS.

Each group is a table (one record per group that holds a displacement and a force: a LabVIEW
test sequence often writes one group per test); its channels of the common length are the
columns, named by the channel name (or ``Group/Channel`` for ``--column``; by position, the
1-based order of the channels in the group) and with the unit of the ``unit_string``
property.  Time: a channel named like a time (``Time``, ``Zeit``, a timestamp channel), else
the waveform properties of the force (or displacement) channel, t = wf_start_offset + k
wf_increment; the absolute start is ``wf_start_time`` when written.
"""
from __future__ import annotations

import datetime as _dt
import logging
from pathlib import Path

import numpy as np

from dampfit.models import units as U
from dampfit.bench.record import IngestError, RawRecord
from dampfit.bench.readers.columns import Column, Options, with_map
from dampfit.bench.readers.binarytables import Table, column, equal_length, records

TDMS_SUFFIXES = (".tdms",)


def _start(props) -> _dt.datetime | None:
    v = props.get("wf_start_time")
    if v is None:
        return None
    try:
        import pandas as pd

        return pd.Timestamp(v).to_pydatetime()
    except (TypeError, ValueError):
        return None


def read_tdms(path: str | Path, options: Options | None = None) -> list[RawRecord]:
    """Read a TDMS file; one record per group with a displacement and a force."""
    path = Path(path)
    opts, mapfile = with_map(path, options or Options())
    if not path.is_file():
        raise IngestError(f"{path}: no such file")
    from nptdms import TdmsFile

    # npTDMS logs a truncated last segment as a warning and reads what it can: collected and
    # said (in the record's quality, or in the error), not printed
    said: list[str] = []

    class _Collect(logging.Handler):
        def emit(self, record):
            said.append(record.getMessage())

    log = logging.getLogger("nptdms")
    handler, propagate = _Collect(logging.WARNING), log.propagate
    log.addHandler(handler)
    log.propagate = False
    try:
        f = TdmsFile.read(str(path))
        groups = [(g, [(ch, ch[:]) for ch in g.channels()]) for g in f.groups()]
    except Exception as exc:
        raise IngestError(f"{path}: not a readable TDMS file ({type(exc).__name__}: {exc}); "
                          "expected a LabVIEW TDMS file") from None
    finally:
        log.removeHandler(handler)
        log.propagate = propagate
    cut = [m for m in said if "less data than expected" in m or "incomplete" in m]
    cut_note = f" (the file looks truncated: npTDMS says {cut[0]!r})" if cut else ""
    tables = []
    for g, chans in groups:
        cols, props_of = [], {}
        for j, (ch, data) in enumerate(chans):
            if len(data) < 2:
                continue
            props = dict(ch.properties)
            header = f"{g.name}/{ch.name}"
            if np.asarray(data).dtype.kind == "M":  # a timestamp channel
                import pandas as pd

                c = Column(header, ch.name, None, pd.Series(pd.to_datetime(data)), True, j + 1)
            elif np.asarray(data).dtype.kind in "fiub":
                c = column(header, ch.name, props.get("unit_string"),
                           np.asarray(data, dtype=float), j + 1, str(path))
            else:
                continue
            props_of[header] = props
            cols.append(c)
        cols = equal_length(cols)
        if not cols:
            continue
        t = Table(g.name, cols)
        # time from the waveform properties, unless a channel is a time
        if not any(c.is_time or U.channel_of(c.name) == "time" for c in cols):
            wf = [c for c in cols if "wf_increment" in props_of[c.header]]
            pref = [c for c in wf if U.channel_of(c.name) == "force"] + \
                [c for c in wf if U.channel_of(c.name) == "displacement"] + wf
            if pref:
                src = pref[0]
                props = props_of[src.header]
                dt = float(props["wf_increment"])
                if not dt > 0:
                    raise IngestError(f"{path}: channel {src.header!r}: wf_increment {dt!r} is "
                                      "not a positive time step")
                t0 = float(props.get("wf_start_offset", 0.0) or 0.0)
                n = len(src.values)
                t.columns.append(Column(f"{src.header} (wf_increment {dt:g} s)", "time", "s",
                                        t0 + dt * np.arange(n), False, None))
                t.time_default = len(t.columns) - 1
                t.notes.append(f"time from {src.header!r}: wf_increment {dt:g} s")
                t.start = _start(props)
        tables.append(t)
    notes = ["read as a TDMS file (npTDMS)"]
    if mapfile:
        notes.append(f"columns named by the column map {mapfile}")
    if not tables:
        raise IngestError(f"{path}: no channel with data{cut_note or ' (an empty TDMS file)'}; "
                          "expected groups of channels such as displacement and force")
    try:
        out = records(str(path), tables, opts, "group", notes, {"format": "TDMS"})
    except IngestError as exc:
        raise IngestError(f"{exc}{cut_note}") from None
    for rec in out:
        if cut:
            rec.quality.append(f"the file looks truncated: npTDMS says {cut[0]!r}; the "
                               "channels are read as far as they go")
    return out
