"""What a reader produces: a raw record in SI units, before conditioning into tests."""
from __future__ import annotations

from dampfit.common.errors import InputError

import datetime as _dt
from dataclasses import dataclass, field

import numpy as np


class IngestError(InputError):
    """Bad input: the message names the file (and the line or column) and what is wrong."""


@dataclass
class RawRecord:
    """What a reader produces: one record in SI units, before it is cut into tests.

    Parameters
    ----------
    source : str
        The file (and block) it came from.
    t : ndarray
        Time [s] relative to the first sample.
    channels : dict of str to ndarray
        SI values per sample: ``displacement`` [m], ``force`` [N], ``temperature`` [K], ...
    columns : dict of str to str
        Channel -> the source column or CAN signal.
    units : dict of str to str
        Channel -> unit as written in the file.
    start : datetime, optional
        Absolute time of the first sample, when known.
    notes : list of str
        What the reader did.
    quality : list of str
        What the reader noticed.
    meta : dict
        Further facts (reader name, CAN summary ...).
    cuts : list of int
        Sample indices where the record must be cut (a dropout was removed just before them);
        nothing is joined across them.
    """
    source: str                         # file (and block) it came from
    t: np.ndarray                       # s, relative to the first sample
    channels: dict[str, np.ndarray]     # SI: displacement [m], force [N], temperature [K], ...
    columns: dict[str, str] = field(default_factory=dict)  # channel -> source column / signal
    units: dict[str, str] = field(default_factory=dict)    # channel -> unit as written
    start: _dt.datetime | None = None   # absolute time of the first sample, when known
    notes: list[str] = field(default_factory=list)         # what the reader did
    quality: list[str] = field(default_factory=list)       # what the reader noticed
    meta: dict = field(default_factory=dict)
    # sample indices where the record must be cut (a dropout was removed just before them):
    # conditioning treats them like gaps in the time base, nothing is joined across
    cuts: list[int] = field(default_factory=list)

    def has(self, ch: str) -> bool:
        """Whether the record has a channel.

        Parameters
        ----------
        ch : str
            Channel name (``"temperature"``).

        Returns
        -------
        bool
        """
        return ch in self.channels
