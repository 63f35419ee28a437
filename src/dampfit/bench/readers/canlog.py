"""CAN logs: every format python-can reads (``.asc .blf .trc .log .csv .db .mf4``), decoded
with a DBC through cantools.

The log is streamed frame by frame (memory grows with the chosen signals only, never with the
file).  Error and remote frames are dropped and counted; frames whose id is in the DBC with
the other id length (11 vs 29 bit) are not confused with it; truncated frames are counted,
not decoded.  Each chosen signal is kept as its own stream with its own time stamps; a
rolling counter in a message reveals lost frames.  The streams are then aligned on the time
base of one of them (the force, by default): another stream is interpolated only between two
of its samples that are no further apart than 2.5 of its median periods; base samples that
fall in a gap of another stream are dropped and counted, never filled in.
Time is kept relative to the first frame; the absolute start is recorded when the format
carries it.
"""
from __future__ import annotations

import datetime as _dt
from array import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from dampfit.models import units as U
from dampfit.bench.record import IngestError, RawRecord

CAN_SUFFIXES = (".asc", ".blf", ".trc", ".log", ".db", ".mf4", ".mf4z")
COUNTER_NAMES = ("counter", "cnt", "rollingcounter", "alivecounter", "msgcounter", "seq",
                 "sequence", "alive")


@dataclass
class CanOptions:
    """How a CAN log is decoded.

    Parameters
    ----------
    dbc : str, optional
        The DBC file (``--dbc``).
    signals : dict of str to str
        Channel -> ``"Message.Signal"`` (``--signal``, ``--signal-map``); channels not named
        are found by signal name and unit.
    shifts : dict of str to float
        Channel -> latency [s] subtracted from its time stamps (``--shift``, given in ms).
    time_base : str
        The channel whose time stamps the others are aligned on.
    gap_factor : float
        An interval longer than this times a stream's median period is a gap: no interpolation
        across it.
    """
    dbc: str | None = None
    signals: dict[str, str] = field(default_factory=dict)   # channel -> "Message.Signal"
    shifts: dict[str, float] = field(default_factory=dict)  # channel -> seconds to subtract
    time_base: str = "force"
    gap_factor: float = 2.5


@dataclass
class StreamStats:
    """What one decoded signal stream looked like.

    Parameters
    ----------
    message, signal : str
        The DBC message and signal.
    frames : int
        Frames decoded.
    lost_frames : int
        Frames missing by the message's rolling counter.
    duplicates : int
        Frames whose counter did not advance.
    gaps : int
        Intervals longer than ``gap_factor`` times the median period.
    longest_gap_s : float
        The longest interval [s].
    period_s : float
        The median period [s].
    """
    message: str
    signal: str
    frames: int = 0
    lost_frames: int = 0      # from the rolling counter
    duplicates: int = 0       # counter did not advance
    gaps: int = 0             # intervals longer than gap_factor x median period
    longest_gap_s: float = 0.0
    period_s: float = 0.0


@dataclass
class CanSummary:
    """What a CAN log held: frame counts, ids, streams and what alignment dropped.

    Parameters
    ----------
    path : str
        The log.
    frames, error_frames, remote_frames, fd_frames : int
        Frame counts (error and remote frames are not decoded).
    ids : dict
        ``"0x123"`` -> ``{count, extended, fd, message}``.
    undecodable : int
        Frames of a DBC id that could not be decoded (truncated), with an example.
    undecodable_example : str
        One such frame, for the message.
    start : str, optional
        The absolute start time, when the format records it.
    duration_s : float
        Time from the first to the last frame [s].
    streams : dict of str to StreamStats
        Per channel.
    dropped_alignment : dict of str to int
        Per channel, base samples dropped because they fell in a gap of that stream.
    """
    path: str
    frames: int = 0
    error_frames: int = 0
    remote_frames: int = 0
    fd_frames: int = 0
    ids: dict = field(default_factory=dict)  # "0x123" -> {count, extended, fd, message}
    undecodable: int = 0
    undecodable_example: str = ""
    start: str | None = None
    duration_s: float = 0.0
    streams: dict[str, StreamStats] = field(default_factory=dict)
    dropped_alignment: dict[str, int] = field(default_factory=dict)

    def table(self) -> str:
        """The summary as text: a head line and one line per id, most frequent first (at most 40).

        Returns
        -------
        str
        """
        rows = [f"  {k:>11} {v['count']:>8} {'29-bit' if v['extended'] else '11-bit'}"
                f"{' FD' if v['fd'] else '   '}  {v.get('message') or '(not in DBC)'}"
                for k, v in sorted(self.ids.items(), key=lambda kv: -kv[1]["count"])]
        head = (f"{self.path}: {self.frames} frames ({self.error_frames} error, "
                f"{self.remote_frames} remote, {self.fd_frames} CAN FD) over "
                f"{self.duration_s:.3f} s, {len(self.ids)} ids:")
        return "\n".join([head] + rows[:40] + ([f"  ... {len(rows) - 40} more ids"]
                                                if len(rows) > 40 else []))

    def as_dict(self) -> dict:
        """The summary for the JSON outputs (streams as dicts).

        Returns
        -------
        dict
        """
        d = {k: v for k, v in self.__dict__.items() if k != "streams"}
        d["streams"] = {k: v.__dict__ for k, v in self.streams.items()}
        return d


def load_signal_map(path: str | Path) -> dict[str, str]:
    """A saved mapping: JSON or TOML {"displacement": "Msg.Signal", ...}."""
    path = Path(path)
    if not path.is_file():
        raise IngestError(f"{path}: no such signal-mapping file")
    text = path.read_text(encoding="utf-8")
    from dampfit.bench.readers.columns import parse_map_text

    try:
        doc = parse_map_text(text, toml=path.suffix.lower() == ".toml")
    except Exception as exc:
        raise IngestError(f"{path}: not a valid mapping file ({exc})") from None
    doc = doc.get("signals", doc)
    if not isinstance(doc, dict) or not all(isinstance(v, str) for v in doc.values()):
        raise IngestError(f"{path}: expected channel = \"Message.Signal\" entries")
    return dict(doc)


def _load_dbc(path: str):
    import cantools

    p = Path(path)
    if not p.is_file():
        raise IngestError(f"{path}: no such DBC file")
    try:
        return cantools.database.load_file(str(p), strict=False)
    except Exception as exc:
        raise IngestError(f"{path}: not a readable DBC ({type(exc).__name__}: {exc})") from None


def _resolve(db, signals: dict[str, str], dbc_path: str):
    """channel -> (message, signal); auto-chosen by alias when not given."""
    chosen = {}
    for ch, ref in signals.items():
        if ch not in U.QUANTITY_OF_CHANNEL or ch == "time":
            raise IngestError(f"--signal {ch}=...: unknown channel {ch!r}; channels: "
                              "displacement, force, temperature, velocity, control")
        if "." not in ref:
            raise IngestError(f"--signal {ch}={ref!r}: expected Message.Signal")
        mname, sname = ref.split(".", 1)
        try:
            msg = db.get_message_by_name(mname)
        except KeyError:
            raise IngestError(f"--signal {ch}={ref}: message {mname!r} is not in {dbc_path}; "
                              f"messages: {', '.join(m.name for m in db.messages)}") from None
        names = [s.name for s in msg.signals]
        if sname not in names:
            raise IngestError(f"--signal {ch}={ref}: message {mname} has no signal {sname!r}; "
                              f"its signals: {', '.join(names)}")
        chosen[ch] = (msg, sname)
    for msg in db.messages:
        for sig in msg.signals:
            ch = U.channel_of(sig.name)
            if ch in ("displacement", "force", "temperature", "velocity") and ch not in chosen:
                chosen[ch] = (msg, sig.name)
    return chosen


def _counter_signal(msg, exclude: set[str]):
    for s in msg.signals:
        if s.name not in exclude and U.name_key(s.name).replace(" ", "") in COUNTER_NAMES:
            return s.name, 2 ** s.length
    return None, 0


class _Damage(list):
    """Damaged stretches met while reading a log: (byte offset, what, time before, after)."""


def _resilient_blf(path: Path, damage: _Damage):
    """A BLF reader that keeps every intact part of a damaged file.

    A BLF is a file header and a row of LOG_CONTAINER objects ("LOBJ"), each holding zlib data
    of CAN frame objects.  python-can's reader stops at the first bad byte (and refuses a file
    whose header block is overwritten).  Here a container that cannot be read (a bad
    signature, an impossible size, data that does not inflate or parse) is skipped and the
    next container found again by its signature; the frames inside the good containers are
    parsed by python-can itself.  A damaged header leaves the absolute start time unknown
    (time stays relative).  Every skip is recorded in ``damage``."""
    import struct
    import zlib

    from can.io import blf

    raw = path.read_bytes()

    class Reader(blf.BLFReader):
        def __init__(self):  # no file: the bytes are parsed here
            self._tail = b""
            self._pos = 0
            self.start_timestamp = 0.0
            head = raw[:blf.FILE_HEADER_STRUCT.size]
            self.pos = 0
            ok = False
            if len(head) == blf.FILE_HEADER_STRUCT.size:
                h = blf.FILE_HEADER_STRUCT.unpack(head)
                if h[0] == b"LOGG" and blf.FILE_HEADER_STRUCT.size <= h[1] < len(raw):
                    try:
                        self.start_timestamp = blf.systemtime_to_timestamp(h[14:22])
                    except (ValueError, OverflowError, OSError):
                        self.start_timestamp = 0.0
                    self.pos = h[1]
                    ok = True
            if not ok:
                damage.append((0, "the file header is damaged: start time unknown, time kept "
                               "relative", None, None))
                self.pos = raw.find(b"LOBJ")
                if self.pos < 0:
                    raise IngestError(f"{path}: no BLF object in the file (the header is "
                                      "damaged and no container signature follows)")

        def stop(self):
            pass

        def __iter__(self):
            hdr = blf.OBJ_HEADER_BASE_STRUCT
            pos = self.pos
            resync = False
            last_t = None
            while pos + hdr.size <= len(raw):
                sig, _, _, size, typ = hdr.unpack_from(raw, pos)
                good = sig == b"LOBJ" and hdr.size + blf.LOG_CONTAINER_STRUCT.size <= size \
                    <= len(raw) - pos
                msgs = []
                if good and typ == blf.LOG_CONTAINER:
                    body = raw[pos + hdr.size:pos + size]
                    try:
                        method, _ = blf.LOG_CONTAINER_STRUCT.unpack_from(body)
                        data = body[blf.LOG_CONTAINER_STRUCT.size:]
                        if method == blf.ZLIB_DEFLATE:
                            data = zlib.decompressobj().decompress(data)
                        elif method != blf.NO_COMPRESSION:
                            raise blf.BLFParseError(f"unknown compression {method}")
                        if resync:  # the object stream restarts at the first signature
                            self._tail = b""
                            k = data.find(b"LOBJ")
                            data = data[k:] if k >= 0 else b""
                        msgs = list(self._parse_container(data))
                    except (zlib.error, struct.error, blf.BLFParseError, ValueError,
                            IndexError) as exc:
                        good = False
                        err = f"{type(exc).__name__}: {exc}"
                elif good:  # another object type at the top level: skipped as python-can does
                    pos += size + size % 4
                    continue
                else:
                    err = "no container signature"
                if good:
                    if resync and damage and damage[-1][3] is None and msgs:
                        off, what, before, _ = damage[-1]
                        damage[-1] = (off, what, before, msgs[0].timestamp)
                    resync = False
                    for m in msgs:
                        last_t = m.timestamp
                        yield m
                    pos += size + size % 4
                    continue
                # damaged: record it once per stretch, then find the next container
                if not resync:
                    damage.append((pos, f"damaged container ({err})", last_t, None))
                resync = True
                self._tail = b""
                nxt = raw.find(b"LOBJ", pos + 4)
                if nxt < 0:
                    break
                pos = nxt

    return Reader()


def _open_log(path: Path, damage: _Damage):
    """python-can's reader of a log (the BLF reader that survives damaged containers)."""
    import can

    p = str(path)
    try:
        return _resilient_blf(path, damage) if path.suffix.lower() == ".blf" else \
            can.LogReader(p)
    except IngestError:
        raise
    except ValueError as exc:
        raise IngestError(f"{p}: not a CAN log format python-can reads ({exc}); suffixes: "
                          f"{', '.join(CAN_SUFFIXES)}") from None
    except Exception as exc:  # a damaged header: python-can raises struct.error, OSError...
        raise IngestError(f"{p}: the log's header is damaged or truncated "
                          f"({type(exc).__name__}: {exc})") from None


class _Decoding:
    """What the frame loop decodes: the DBC signals chosen per frame id, their rolling
    counters, the message names the DBC knows, and the buffers and statistics it fills."""

    def __init__(self, db, opts: CanOptions):
        self.chosen = _resolve(db, opts.signals, opts.dbc) if db is not None else {}
        self.by_key: dict = {}
        for ch, (msg, sname) in self.chosen.items():
            self.by_key.setdefault((msg.frame_id, msg.is_extended_frame), []).append(
                (ch, msg, sname))
        self.counters = {key: _counter_signal(lst[0][1], {s for _, _, s in lst})
                         for key, lst in self.by_key.items()}
        self.ts = {ch: array("d") for ch in self.chosen}
        self.val = {ch: array("d") for ch in self.chosen}
        self.stats = {ch: StreamStats(msg.name, s) for ch, (msg, s) in self.chosen.items()}
        self.known = ({(m.frame_id, m.is_extended_frame): m.name for m in db.messages}
                      if db is not None else {})
        self.t_first = self.t_last = None


def _decode_frames(reader, dec: _Decoding, summary: CanSummary) -> None:
    """Read every frame: the id summary, the chosen signals into their buffers, lost and
    repeated frames by the rolling counters (one loop; its locals are the hot path)."""
    import cantools

    by_key, counters, ts_buf, val_buf, stats = (dec.by_key, dec.counters, dec.ts, dec.val,
                                                dec.stats)
    last_count: dict = {}
    t_first = t_last = None
    for m in reader:
        summary.frames += 1
        if t_first is None:
            t_first = m.timestamp
        t_last = m.timestamp
        if m.is_error_frame:
            summary.error_frames += 1
            continue
        if m.is_remote_frame:
            summary.remote_frames += 1
            continue
        if m.is_fd:
            summary.fd_frames += 1
        key = (m.arbitration_id, bool(m.is_extended_id))
        idk = f"0x{m.arbitration_id:X}" + ("x" if m.is_extended_id else "")
        rec = summary.ids.get(idk)
        if rec is None:
            rec = summary.ids[idk] = {"count": 0, "extended": bool(m.is_extended_id),
                                      "fd": bool(m.is_fd), "message": dec.known.get(key)}
        rec["count"] += 1
        wanted = by_key.get(key)
        if not wanted:
            continue
        msg = wanted[0][1]
        try:
            sig = msg.decode(bytes(m.data), decode_choices=False, scaling=True)
        except (cantools.database.DecodeError, ValueError, KeyError) as exc:
            summary.undecodable += 1
            if not summary.undecodable_example:
                summary.undecodable_example = (f"{msg.name} at {m.timestamp - t_first:.6f} s: "
                                               f"{exc} (DLC {m.dlc})")
            continue
        for ch, _, sname in wanted:
            ts_buf[ch].append(m.timestamp)
            val_buf[ch].append(float(sig[sname]))
            stats[ch].frames += 1
        cname, modulo = counters[key]
        if cname:
            c = int(sig[cname])
            prev = last_count.get(key)
            if prev is not None:
                step = (c - prev) % modulo
                for ch, _, _ in wanted:
                    if step == 0:
                        stats[ch].duplicates += 1
                    elif step > 1:
                        stats[ch].lost_frames += step - 1
            last_count[key] = c
    dec.t_first, dec.t_last = t_first, t_last


def _read_frames(path: Path, dec: _Decoding, summary: CanSummary, damage: _Damage) -> None:
    """The frame loop with a damaged log's errors turned into one line naming the file."""
    import can

    p = str(path)
    reader = _open_log(path, damage)
    try:
        _decode_frames(reader, dec, summary)
    except (can.CanError, OSError, EOFError, ValueError, KeyError, IndexError, TypeError,
            UnicodeDecodeError, AttributeError) as exc:
        where = f" after {summary.frames} frames" if summary.frames else ""
        raise IngestError(f"{p}: the log is damaged or truncated{where} "
                          f"({type(exc).__name__}: {exc})") from None
    except Exception as exc:  # python-can's readers raise assorted errors on broken files
        import struct
        import zlib

        if isinstance(exc, (struct.error, zlib.error)):
            raise IngestError(f"{p}: the log is damaged or truncated after {summary.frames} "
                              f"frames ({type(exc).__name__}: {exc})") from None
        raise
    if summary.frames == 0:
        raise IngestError(f"{p}: no CAN frames in the log"
                          + (f" ({damage[0][1]})" if damage else ""))


def _log_start(path: Path, t_first: float, summary: CanSummary) -> _dt.datetime | None:
    """The wall-clock start of the log (epoch time stamps, or an ASC header), noted in the
    summary."""
    start = None
    if t_first is not None and t_first > 1e8:  # epoch time stamps (BLF, some TRC)
        start = _dt.datetime.fromtimestamp(t_first, _dt.timezone.utc)
    elif path.suffix.lower() == ".asc":  # "Begin Triggerblock Mon Mar 2 09:00:00.000 am 2026"
        start = _asc_start(path, t_first)
    if start is not None:
        summary.start = start.isoformat()
    return start


def _streams(dec: _Decoding, opts: CanOptions) -> tuple[dict, dict]:
    """Each decoded signal as a stream: time relative to the first frame (shifted), sorted,
    repeated stamps dropped, SI units, its period and gaps; ``(streams, units)``."""
    streams, units = {}, {}
    for ch, (msg, sname) in dec.chosen.items():
        if not dec.val[ch]:
            continue
        # numpy views of the growing buffers, converted in place: no copy of the streams
        tt = np.frombuffer(dec.ts[ch], dtype=float)
        vv = np.frombuffer(dec.val[ch], dtype=float)
        dec.ts[ch] = dec.val[ch] = None  # the views now own the memory
        tt -= dec.t_first + opts.shifts.get(ch, 0.0)
        if not _is_sorted(tt):
            order = np.argsort(tt, kind="stable")
            tt, vv = tt[order], vv[order]
        n_unique = _dedupe(tt, vv)  # in place: repeated time stamps keep their first value
        st = dec.stats[ch]
        st.duplicates += len(tt) - n_unique
        tt, vv = tt[:n_unique], vv[:n_unique]
        unit = U.norm_unit(msg.get_signal_by_name(sname).unit or "")
        if unit is None or unit not in U.UNITS:
            unit = {"displacement": "mm", "force": "n", "temperature": "degc",
                    "velocity": "mm/s", "control": "a"}[ch]
        units[ch] = unit
        _q, factor, offset = U.UNITS[unit]
        if factor != 1.0:
            vv *= factor
        if offset:
            vv += offset
        if len(tt) > 1:
            med = float(np.median(np.diff(tt[: min(len(tt), 200_001)])))
            st.period_s = med
            ngap, longest = _gaps(tt, opts.gap_factor * med)
            st.gaps = ngap
            st.longest_gap_s = longest if ngap else 0.0
        streams[ch] = (tt, vv)
    return streams, units


def _align_streams(streams: dict, base_ch: str, opts: CanOptions, stats: dict,
                   summary: CanSummary):
    """Every stream on the base stream's time stamps, kept where all of them have data;
    ``(t, channels, trimmed)`` (trimmed: base samples at the ends dropped)."""
    tb = streams[base_ch][0]
    # the span every stream covers; outside it samples are trimmed, inside a drop is a gap
    lo = max(s[0][0] for s in streams.values())
    hi = min(s[0][-1] for s in streams.values())
    inside = (tb >= lo) & (tb <= hi)
    trimmed = int((~inside).sum())
    keep = inside.copy()
    channels = {base_ch: streams[base_ch][1]}
    for ch in list(streams):
        if ch == base_ch:
            continue
        tt, vv = streams.pop(ch)  # each stream is freed once it is aligned
        vi, ok = align(tt, vv, tb, opts.gap_factor * max(stats[ch].period_s, 1e-12))
        del tt, vv
        summary.dropped_alignment[ch] = int((~ok & keep).sum())
        keep &= ok
        channels[ch] = vi
    idx = np.flatnonzero(keep)
    if len(idx) == len(keep):
        t = tb
    elif len(idx) and idx[-1] - idx[0] + 1 == len(idx):  # only the ends trimmed: views, no copy
        sl = slice(int(idx[0]), int(idx[-1]) + 1)
        t = tb[sl]
        channels = {k: v[sl] for k, v in channels.items()}
    else:
        t = tb[keep]
        channels = {k: v[keep] for k, v in channels.items()}
    return t, channels, trimmed


def _quality(damage: _Damage, summary: CanSummary, stats: dict, base_ch: str,
             t_first: float) -> list[str]:
    """The record's quality notes: damaged bytes and the frames lost there, dropped error and
    remote frames, undecodable, lost and repeated frames, gaps, samples dropped at gaps."""
    quality = []
    for off, what, before, after in damage:
        if before is None and after is None:
            quality.append(f"byte {off}: {what}")
            continue
        span = (f"{before - t_first:.3f} s to {after - t_first:.3f} s" if before is not None
                and after is not None else
                f"after {before - t_first:.3f} s to the end" if before is not None else
                f"the start to {after - t_first:.3f} s")
        quality.append(f"byte {off}: {what}: the frames from {span} are lost (the rest is kept; "
                       "nothing is interpolated across)")
    if summary.error_frames or summary.remote_frames:
        quality.append(f"dropped {summary.error_frames} error and {summary.remote_frames} remote "
                       "frames")
    if summary.undecodable:
        quality.append(f"{summary.undecodable} frames could not be decoded "
                       f"(e.g. {summary.undecodable_example})")
    for ch, s in stats.items():
        if s.lost_frames:
            quality.append(f"{s.message}: {s.lost_frames} lost frames (rolling counter)")
        if s.duplicates:
            quality.append(f"{s.message}: {s.duplicates} repeated frames dropped")
        if s.gaps:
            quality.append(f"{ch}: {s.gaps} gaps in the stream (longest {s.longest_gap_s:.4f} s)")
    for ch, n in summary.dropped_alignment.items():
        if n:
            quality.append(f"{n} {base_ch} samples dropped where the {ch} stream had a gap "
                           "(not interpolated across it)")
    return quality


def read_can(path: str | Path, options: CanOptions | None = None) -> tuple[RawRecord, CanSummary]:
    """Decode a CAN log into a raw record.

    Parameters
    ----------
    path : str or Path
        The log (any format python-can reads: ASC, BLF, TRC, CSV, ...).
    options : CanOptions, optional
        The DBC, the signals, shifts, the time base and the gap factor.

    Returns
    -------
    tuple
        ``(RawRecord, CanSummary)``: the streams aligned on the time base, in SI units, with
        notes and quality lines; the id summary.

    Raises
    ------
    IngestError
        A missing, empty or damaged file, no DBC, or no DBC signal matched for displacement
        and force (the message carries the id summary).
    """
    opts = options or CanOptions()
    path = Path(path)
    p = str(path)
    if not path.is_file():
        raise IngestError(f"{p}: no such file")
    if path.stat().st_size == 0:
        raise IngestError(f"{p}: the file is empty")
    summary = CanSummary(p)
    db = _load_dbc(opts.dbc) if opts.dbc else None
    dec = _Decoding(db, opts)
    damage = _Damage()
    _read_frames(path, dec, summary, damage)
    t_first, chosen, stats = dec.t_first, dec.chosen, dec.stats
    summary.duration_s = float(dec.t_last - t_first)
    start = _log_start(path, t_first, summary)
    if db is None:
        raise IngestError(summary.table() + "\nno DBC given (--dbc FILE): no signal can be "
                          "decoded, so no DBC signal matched")
    missing = [ch for ch in ("displacement", "force") if ch not in chosen or not dec.val[ch]]
    if missing:
        want = ", ".join(f"{ch} ({chosen[ch][0].name}.{chosen[ch][1]})" if ch in chosen else ch
                         for ch in missing)
        raise IngestError(summary.table() + f"\nno DBC signal matched for {want} in {opts.dbc}"
                          + ("" if chosen else "; name the signals with --signal "
                             "displacement=Message.Signal --signal force=Message.Signal"))
    streams, units = _streams(dec, opts)
    summary.streams = stats
    names = list(streams)
    base_ch = opts.time_base if opts.time_base in streams else "force"
    t, channels, trimmed = _align_streams(streams, base_ch, opts, stats, summary)
    del streams
    t0 = t[0]
    notes = [f"CAN log decoded with {Path(opts.dbc).name}: "
             + ", ".join(f"{ch} = {stats[ch].message}.{stats[ch].signal} "
                         f"({stats[ch].frames} frames)" for ch in names),
             f"aligned on the {base_ch} stream; time relative to the first frame"]
    for ch, s in opts.shifts.items():
        notes.append(f"{ch} stream shifted by {-s * 1e3:+.3f} ms")
    quality = _quality(damage, summary, stats, base_ch, t_first)
    if trimmed:
        notes.append(f"{trimmed} {base_ch} samples at the ends of the log dropped, where not "
                     "every stream had data yet")
    t -= t0
    rec = RawRecord(source=p, t=t, channels=channels,
                    columns={ch: f"{stats[ch].message}.{stats[ch].signal}" for ch in names},
                    units=units, start=start, notes=notes, quality=quality,
                    meta={"can": summary.as_dict(), "t_offset_s": float(t0)})
    return rec, summary


def _asc_start(path: Path, t_first: float) -> _dt.datetime | None:
    """The start of an ASC log: the ``Begin Triggerblock`` date (the measurement start; the
    ``date`` line, its fallback, is when the file was written) plus the first frame's relative
    time stamp.  ASC dates carry no time zone: the result is naive (the logger's local time)."""
    import re

    from can.io.asc import ASCReader

    found = {}
    with open(path, encoding="utf-8", errors="replace") as fh:
        for _, line in zip(range(60), fh):
            m = re.match(r"\s*(begin\s+triggerblock|date)\s+\w+\s+(.+)", line, re.I)
            if m:
                found.setdefault(m.group(1).split()[0].lower(), m.group(2).strip())
    text = found.get("begin") or found.get("date")
    if not text:
        return None
    try:
        epoch_local = ASCReader._datetime_to_timestamp(text)
    except (ValueError, OverflowError):
        return None
    # _datetime_to_timestamp interprets the naive date in this machine's zone; undo that
    naive = _dt.datetime.fromtimestamp(epoch_local)
    return naive + _dt.timedelta(seconds=float(t_first or 0.0))


@njit(cache=True)
def _is_sorted(a):
    for i in range(1, a.shape[0]):
        if a[i] < a[i - 1]:
            return False
    return True


@njit(cache=True)
def _dedupe(t, v):
    """Drop samples whose time stamp repeats the previous one, in place; the new length."""
    k = 0
    for i in range(t.shape[0]):
        if k == 0 or t[i] > t[k - 1]:
            t[k] = t[i]
            v[k] = v[i]
            k += 1
    return k


@njit(cache=True)
def _gaps(t, limit):
    n = 0
    longest = 0.0
    for i in range(1, t.shape[0]):
        d = t[i] - t[i - 1]
        if d > limit:
            n += 1
        if d > longest:
            longest = d
    return n, longest


def align(tt: np.ndarray, vv: np.ndarray, tb: np.ndarray, max_gap: float,
          chunk: int = 1_000_000):
    """Values of stream (tt, vv) at base times tb by linear interpolation between two samples
    at most ``max_gap`` apart; returns (values, ok mask).  Nothing is filled across gaps or
    beyond the ends of the stream.  Works in chunks of the base, so temporaries stay small."""
    out = np.empty(len(tb))
    ok = np.empty(len(tb), dtype=bool)
    for a in range(0, len(tb), chunk):
        b = min(a + chunk, len(tb))
        out[a:b], ok[a:b] = _align_block(tt, vv, tb[a:b], max_gap)
    return out, ok


def _align_block(tt, vv, tb, max_gap):
    j = np.searchsorted(tt, tb, side="right")
    ok = (j > 0) & (j < len(tt))
    jj = np.clip(j, 1, len(tt) - 1)
    t0, t1 = tt[jj - 1], tt[jj]
    exact = (j > 0) & (tt[np.clip(j - 1, 0, len(tt) - 1)] == tb)
    ok &= (t1 - t0) <= max_gap
    w = np.where(t1 > t0, (tb - t0) / np.where(t1 > t0, t1 - t0, 1.0), 0.0)
    out = vv[jj - 1] + w * (vv[jj] - vv[jj - 1])
    ok |= exact
    out = np.where(exact, vv[np.clip(j - 1, 0, len(tt) - 1)], out)
    return out, ok
