"""CAN logs of a record (BLF or ASC via python-can, chosen by suffix): displacement, force and
temperature in separate messages of the shipped DBC (``datasets/bench.dbc``) at their own
rates, each with a 4-bit rolling counter; the force message carries a configurable latency."""
from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Callable

import numpy as np

from dampfit.datasets import path as _shipped  # package data (importlib.resources)
from dampfit.common.output import OutputExistsError

from dampfit.bench.writers.csvcampaign import KELVIN, START

BENCH_DBC = _shipped("bench.dbc")


@dataclass(frozen=True)
class CanSettings:
    """How the virtual bench's logger puts the channels on the bus.

    Parameters
    ----------
    displacement_rate : float
        Frame rate of the displacement message [Hz].
    force_rate : float
        Frame rate of the force message [Hz].
    temperature_rate : float
        Frame rate of the temperature message [Hz].
    force_latency : float
        Time between a force sample and its frame on the bus [s].
    channel : int
        The CAN channel number written in the log.
    """
    displacement_rate: float = 500.0   # Hz
    force_rate: float = 1000.0         # Hz
    temperature_rate: float = 10.0     # Hz
    force_latency: float = 0.002       # s between the force sample and its frame on the bus
    channel: int = 1


def write_can_log(record, path, settings: CanSettings = CanSettings(),
                  force_overwrite: bool = False, dbc_path: Path = BENCH_DBC,
                  drop: Callable[[str, int], bool] | None = None) -> dict:
    """Encode the recorded channels with the bench DBC and write a BLF or ASC log.

    Each signal is sampled from the record at its own rate (the nearest recorded sample); the
    force frame is stamped ``force_latency`` after its sample.  Frames carry absolute time
    (record time + 2026-03-02 09:00:00 UTC), as loggers do.

    Parameters
    ----------
    record : BenchRun or object
        The recorded channels: ``t`` [s], ``x`` [m], ``force`` [N], ``temperature`` [K]
        (a :class:`~dampfit.bench.virtual.BenchRun`, or anything with those arrays).
    path : str or pathlib.Path
        The log (``.blf`` or ``.asc``).
    settings : CanSettings
        The messages' rates and the force frame's latency.
    force_overwrite : bool
        Overwrite an existing file.
    dbc_path : pathlib.Path
        The DBC the signals are encoded with.
    drop : callable, optional
        ``drop(message, index)`` true suppresses a frame (lost-frame tests).

    Returns
    -------
    dict
        Frames written per message.
    """
    t, x, force, temperature = record.t, record.x, record.force, record.temperature
    import can
    import cantools

    path = Path(path)
    if path.suffix.lower() not in (".blf", ".asc"):
        raise ValueError(f"{path}: CAN logs are written as .blf or .asc")
    if path.exists() and not force_overwrite:
        raise OutputExistsError(f"{path}: exists already; use --force to overwrite it")
    db = cantools.database.load_file(str(dbc_path))
    epoch = START.replace(tzinfo=_dt.timezone.utc).timestamp()  # logs carry absolute time
    specs = [("BENCH_DISP", settings.displacement_rate, 0.0,
              lambda i: {"Displacement": x[i] * 1e3}),
             ("BENCH_FORCE", settings.force_rate, settings.force_latency,
              lambda i: {"Force": force[i]}),
             ("BENCH_TEMP", settings.temperature_rate, 0.0,
              lambda i: {"Temperature": temperature[i] - KELVIN})]
    frames = []
    counts = {}
    for name, rate, lat, sig in specs:
        msg = db.get_message_by_name(name)
        ts = np.arange(t[0], t[-1] + 1e-12, 1.0 / rate)
        idx = np.clip(np.searchsorted(t, ts - 1e-12), 0, len(t) - 1)
        n = 0
        for k, (tk, i) in enumerate(zip(ts, idx)):
            if drop is not None and drop(name, k):
                continue
            data = msg.encode({**sig(i), "Counter": k % 16}, scaling=True, strict=False)
            frames.append((epoch + float(tk + lat), msg.frame_id, msg.is_extended_frame, data))
            n += 1
        counts[name] = n
    frames.sort(key=lambda f: f[0])
    tmp = path.with_name(f".{path.name}.part{path.suffix}")
    try:
        with can.Logger(str(tmp)) as log:
            for ts, fid, ext, data in frames:
                log.on_message_received(can.Message(timestamp=ts, arbitration_id=fid,
                                                    is_extended_id=ext, data=data,
                                                    channel=settings.channel))
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return counts
