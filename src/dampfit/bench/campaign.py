"""The one data currency: a :class:`Campaign` is a list of :class:`Test`.

A ``Test`` is one excitation condition with its time series in SI units (time [s],
displacement [m], force [N], optional temperature [K] and other channels), its nominal
excitation, where it came from, and what was done to it.  A device with a control input (the
coil current of an MR damper, a command voltage) carries its operating point
(:class:`OperatingPoint`: the channel's mean over the evaluated window with its spread, or the
value the file name or the --control flag states) and, when measured, the ``control``
channel.  Every reader produces it; every
fitter consumes it.
"""
from __future__ import annotations

import re
from dataclasses import KW_ONLY, dataclass, field

import numpy as np

from dampfit.common.notes import Note


@dataclass(frozen=True)
class Excitation:
    """Nominal sinusoidal excitation: amplitude [m], frequency [Hz], peak velocity [m/s],
    mean position [m]."""

    amplitude: float
    frequency: float
    velocity: float
    mean: float = 0.0

    def as_dict(self) -> dict:
        """The excitation in the units of the tables and JSON.

        Returns
        -------
        dict
            ``amplitude_mm``, ``frequency_hz``, ``velocity_mms``, ``mean_position_mm``.
        """
        return {"amplitude_mm": self.amplitude * 1e3, "frequency_hz": self.frequency,
                "velocity_mms": self.velocity * 1e3, "mean_position_mm": self.mean * 1e3}


# ---- the control input (coil current, command voltage) -----------------------------------------
CONTROL_UNITS = {"a": ("current", "A", 1.0), "ma": ("current", "A", 1e-3),
                 "v": ("voltage", "V", 1.0), "mv": ("voltage", "V", 1e-3)}
# in a file name: a number with A/mA/V/mV as a token of its own (mr_0.87V_..., ..._0.5A_...,
# the virtual bench's test@0.5A)
_NAME_RE = re.compile(r"(?:^|(?<=[_\-\s@]))(\d+(?:[.,p]\d+)?)(mA|mV|A|V)(?=$|[_\-\s.])")


def parse_control(text: str) -> tuple[float, str]:
    """'0.87V' -> (0.87, 'voltage'); '500mA' -> (0.5, 'current'): SI value and quantity
    (:func:`dampfit.models.control.parse_input`; a ValueError when it is not one)."""
    from dampfit.models.control import parse_input

    return parse_input(text)


def control_from_name(source: str) -> tuple[float, str, str] | None:
    """The control input a file name states (``mr_0.87V_ensaio1.1_...``, ``run_0.5A_3``):
    (SI value, quantity, the token), or None when it states none or two different ones."""
    from pathlib import Path

    stem = re.sub(r"\.[A-Za-z][A-Za-z0-9]{0,4}$", "", Path(str(source).split("#")[0]).name)
    found = {}
    for m in _NAME_RE.finditer(stem):
        q, _, f = CONTROL_UNITS[m.group(2).lower()]
        found[(round(float(m.group(1).replace(",", ".").replace("p", ".")) * f, 12), q)] = \
            m.group(0)
    if len(found) != 1:
        return None
    (v, q), tok = next(iter(found.items()))
    return v, q, tok


@dataclass(frozen=True)
class OperatingPoint:
    """The control input of a test (a test at constant current is one operating point):
    value in SI (A for a coil current, V for a command voltage), its standard deviation over
    the evaluated window (0 when it was stated rather than measured), and where it came from
    (a channel, the file name, the --control flag)."""

    value: float
    quantity: str        # "current" | "voltage"
    spread: float = 0.0
    source: str = ""

    @property
    def unit(self) -> str:
        """SI unit of the input: ``"A"`` for a current, ``"V"`` for a voltage.

        Returns
        -------
        str
        """
        return "A" if self.quantity == "current" else "V"

    def label(self) -> str:
        """The operating point as printed, e.g. ``"0.87 V"`` (4 significant digits).

        Returns
        -------
        str
        """
        return f"{self.value:.4g} {self.unit}"

    def as_dict(self) -> dict:
        """The operating point for the JSON outputs.

        Returns
        -------
        dict
            ``value`` (SI), ``unit``, ``quantity``, ``spread`` (standard deviation, SI) and
            ``source``.
        """
        return {"value": self.value, "unit": self.unit, "quantity": self.quantity,
                "spread": self.spread, "source": self.source}


@dataclass
class Test:
    """One bench test: a record of time, displacement and force, conditioned or not.

    Parameters
    ----------
    name : str
        Test name (from the plan, or the file).
    t : ndarray
        Sample times [s].
    x : ndarray
        Displacement [m], + = extension.
    force : ndarray
        Force [N], + = tension.
    temperature : ndarray, optional
        Oil or surface temperature [K], per sample.
    channels : dict of str to ndarray
        Further channels per sample (a control input, raw volts ...).
    nominal : Excitation, optional
        The test's nominal excitation (planned, or measured by the conditioning).
    source : str
        The file (and record) it came from.
    start_s : float
        Its start in the source record's time base [s].
    evaluated : tuple of float, optional
        The steady-state window [s] in ``t`` on which residuals and characteristics are taken.
    conditioning : list of str
        What the conditioning did, in words.
    quality : list of str
        Quality findings (noise, clipping, dropouts ...).
    meta : dict
        Further facts about the test.
    control : OperatingPoint, optional
        The control input (MR damper current or voltage), if any.

    Raises
    ------
    ValueError
        If time, displacement, force (or temperature) differ in length.
    """
    name: str
    t: np.ndarray                       # s
    x: np.ndarray                       # m, + = extension
    force: np.ndarray                   # N, + = tension
    _: KW_ONLY                          # the rest by keyword only
    temperature: np.ndarray | None = None  # K
    channels: dict[str, np.ndarray] = field(default_factory=dict)
    nominal: Excitation | None = None
    source: str = ""
    start_s: float = 0.0                # start in the source record's time base
    evaluated: tuple[float, float] | None = None  # steady-state window [s] in t
    conditioning: list[str] = field(default_factory=list)
    quality: list[str] = field(default_factory=list)
    meta: dict = field(default_factory=dict)
    control: OperatingPoint | None = None  # the control input (MR damper current, voltage)

    __test__ = False  # not a pytest class

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float)
        self.x = np.asarray(self.x, dtype=float)
        self.force = np.asarray(self.force, dtype=float)
        n = len(self.t)
        if self.x.shape != (n,) or self.force.shape != (n,):
            raise ValueError(f"test {self.name!r}: time, displacement and force differ in length")
        if self.temperature is not None:
            self.temperature = np.asarray(self.temperature, dtype=float)
            if self.temperature.shape != (n,):
                raise ValueError(f"test {self.name!r}: temperature differs in length")

    @property
    def duration(self) -> float:
        """Length of the record [s] (0 for an empty one).

        Returns
        -------
        float
        """
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def sample_rate(self) -> float:
        """Mean sample rate [Hz] (0 for fewer than two samples).

        Returns
        -------
        float
        """
        return float((len(self.t) - 1) / self.duration) if len(self.t) > 1 else 0.0

    def window(self, a: float, b: float) -> Test:
        """The samples with a <= t <= b, as a new test (channels sliced alike)."""
        sel = (self.t >= a - 1e-12) & (self.t <= b + 1e-12)
        return self.resampled(sel, lambda y: y[sel])

    def resampled(self, index, channel, note: str | None = None) -> Test:
        """A new test at the samples ``index`` of this one (a slice, a mask or indices), every
        signal passed through ``channel`` (``lambda y: y[index]``, or a filter then the
        index); ``note`` is added to its conditioning.  Name, excitation, source, window,
        notes and control input are kept (lists and dicts copied)."""
        return Test(self.name, self.t[index], channel(self.x), channel(self.force),
                    temperature=None if self.temperature is None else channel(self.temperature),
                    channels={k: channel(v) for k, v in self.channels.items()},
                    nominal=self.nominal, source=self.source, start_s=self.start_s,
                    evaluated=self.evaluated,
                    conditioning=list(self.conditioning) + ([note] if note else []),
                    quality=list(self.quality), meta=dict(self.meta), control=self.control)

    def steady(self) -> Test:
        """The evaluated (steady-state) cycles, or the whole test if none are marked."""
        return self.window(*self.evaluated) if self.evaluated else self


def number_duplicates(tests: list[Test]) -> set[str]:
    """Number the tests that share a name by their place (name#N), in place; the names that
    were shared.  A test is known by its name (its offset, its held-out fold, its row in every
    table): two tests of one name would share them silently."""
    names = [t.name for t in tests]
    dup = {n for n in names if names.count(n) > 1}
    for i, t in enumerate(tests):
        if t.name in dup:
            t.name = f"{t.name}#{i + 1}"
    return dup


@dataclass
class Campaign:
    """The tests of one campaign, in order; tests sharing a name are numbered ``name#N``.

    Parameters
    ----------
    tests : list of Test
        The tests.
    meta : dict
        Facts about the campaign (source, reader, options).
    warnings : list of str
        What the reading and conditioning said, in words (a line about numbered names added).

    Notes
    -----
    Iterates over its tests; ``campaign["name"]`` finds a test by name, ``campaign[i]`` by
    position.
    """
    tests: list[Test]
    meta: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        dup = number_duplicates(self.tests)
        if dup:
            self.warnings.append(Note("ingest.names", f"test names {sorted(dup)} occur more than "
                                      "once: numbered by their place in the campaign (name#N)"))

    def __iter__(self):
        return iter(self.tests)

    def __len__(self) -> int:
        return len(self.tests)

    def __getitem__(self, key):
        if isinstance(key, str):
            for t in self.tests:
                if t.name == key:
                    return t
            raise KeyError(key)
        return self.tests[key]

    def names(self) -> list[str]:
        """The test names, in order.

        Returns
        -------
        list of str
        """
        return [t.name for t in self.tests]
