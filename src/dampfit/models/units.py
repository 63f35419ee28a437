"""Units and column names of bench exports (shared by every reader: bench files, drive files,
characteristic tables).

``parse_header`` splits a column header into a name and a unit (``force [kN]``, ``Force (N)``,
``Kraft/kN``, ``force_kn``, ``Weg in mm``); ``to_si`` converts a channel to SI; ``channel_of``
maps a header name to a channel by aliases in English and German.
"""
from __future__ import annotations

import re

import numpy as np

# unit -> (quantity, factor to SI, offset to SI)
UNITS: dict[str, tuple[str, float, float]] = {
    # length
    "m": ("length", 1.0, 0.0), "mm": ("length", 1e-3, 0.0), "cm": ("length", 1e-2, 0.0),
    "um": ("length", 1e-6, 0.0), "µm": ("length", 1e-6, 0.0), "in": ("length", 0.0254, 0.0),
    "inch": ("length", 0.0254, 0.0),
    # force
    "n": ("force", 1.0, 0.0), "kn": ("force", 1e3, 0.0), "dan": ("force", 10.0, 0.0),
    "lbf": ("force", 4.4482216152605, 0.0), "lb": ("force", 4.4482216152605, 0.0),
    "kip": ("force", 4448.2216152605, 0.0), "kgf": ("force", 9.80665, 0.0),
    "kp": ("force", 9.80665, 0.0),  # kilopond (older German rigs)
    # time
    "s": ("time", 1.0, 0.0), "sec": ("time", 1.0, 0.0), "ms": ("time", 1e-3, 0.0),
    "us": ("time", 1e-6, 0.0), "µs": ("time", 1e-6, 0.0),
    "min": ("time", 60.0, 0.0),
    # temperature
    "k": ("temperature", 1.0, 0.0), "c": ("temperature", 1.0, 273.15),
    "°c": ("temperature", 1.0, 273.15), "degc": ("temperature", 1.0, 273.15),
    "deg c": ("temperature", 1.0, 273.15), "grad c": ("temperature", 1.0, 273.15),
    "°f": ("temperature", 5 / 9, 255.3722222222222), "degf": ("temperature", 5 / 9,
                                                               255.3722222222222),
    # velocity
    "m/s": ("velocity", 1.0, 0.0), "mm/s": ("velocity", 1e-3, 0.0), "cm/s": ("velocity", 1e-2, 0.0),
    "in/s": ("velocity", 0.0254, 0.0), "ips": ("velocity", 0.0254, 0.0),
    # electrical (raw transducer outputs)
    "v": ("voltage", 1.0, 0.0), "mv": ("voltage", 1e-3, 0.0),
    # current (the coil current of an MR damper, a control input)
    "a": ("current", 1.0, 0.0), "ma": ("current", 1e-3, 0.0),
}

QUANTITY_OF_CHANNEL = {"time": "time", "displacement": "length", "force": "force",
                       "temperature": "temperature", "velocity": "velocity",
                       # the control input: a coil current, or a command voltage
                       "control": "current"}
CONTROL_QUANTITIES = ("current", "voltage")

ALIASES = {
    "time": ["time", "t", "zeit", "timestamp", "zeitstempel", "sec", "seconds", "elapsed",
             "runningtime", "abstime", "datetime", "date time"],
    "displacement": ["displacement", "disp", "stroke", "position", "pos", "weg", "x",
                     "travel", "hub", "lvdt", "verschiebung", "auslenkung", "displ"],
    "force": ["force", "load", "kraft", "f", "axialforce", "loadcell", "kraftmessdose"],
    "temperature": ["temperature", "temp", "temperatur", "tmp", "oiltemp", "oiltemperature"],
    "velocity": ["velocity", "vel", "speed", "v", "geschwindigkeit"],
    "control": ["current", "i", "strom", "coilcurrent", "spulenstrom", "voltage", "spannung",
                "command", "cmd", "coilvoltage"],
}
# control columns whose name says the quantity (a unitless "command" column may be anything)
_CONTROL_DEFAULT = {"current": "a", "i": "a", "strom": "a", "coilcurrent": "a",
                    "spulenstrom": "a", "voltage": "v", "spannung": "v", "coilvoltage": "v"}

_UNIT_PATTERNS = [
    re.compile(r"^(?P<name>.*?)\s*\[(?P<unit>[^\]]*)\]\s*$"),
    re.compile(r"^(?P<name>.*?)\s*\((?P<unit>[^)]*)\)\s*$"),
    re.compile(r"^(?P<name>.*?)\s*\{(?P<unit>[^}]*)\}\s*$"),
    re.compile(r"^(?P<name>[^/]+?)\s*/\s*(?P<unit>[^/]+(?:/[a-zA-Z]+)?)$"),
    re.compile(r"^(?P<name>.*?)\s+in\s+(?P<unit>\S+)$", re.I),
]


def norm_unit(u: str | None) -> str | None:
    """A unit string in the normal form the unit table uses (lower case, common spellings mapped).

    ``"Newton"`` -> ``"n"``, ``"millimetre"`` -> ``"mm"``, ``"ºC"`` -> ``"°c"`` (one degree
    sign), ``"celsius"`` -> ``"degc"``, ``"μm"`` -> ``"µm"``; an empty string is None.

    Parameters
    ----------
    u : str or None
        The unit as written in a header.

    Returns
    -------
    str or None
    """
    if u is None:
        return None
    u = u.strip().replace("°", "°").replace("º", "°").replace("μ", "µ")
    if not u:
        return None
    low = u.lower()
    low = {"sek": "s", "secs": "s", "second": "s", "seconds": "s", "newton": "n",
           "newtons": "n", "kilonewton": "kn", "millimeter": "mm", "millimetre": "mm",
           "meter": "m", "metre": "m", "inches": "in", "degrees c": "degc", "deg_c": "degc",
           "celsius": "degc", "kelvin": "k", "volt": "v", "volts": "v"}.get(low, low)
    return low


def parse_header(h: str) -> tuple[str, str | None]:
    """(name, unit) of a header cell; unit None when none is written."""
    h = str(h).strip().strip('"').strip()
    for pat in _UNIT_PATTERNS:
        m = pat.match(h)
        if m and norm_unit(m.group("unit")) in UNITS:
            return m.group("name").strip(), norm_unit(m.group("unit"))
    # suffix style: force_kn, displacement_mm, time_s, temperature_c, velocity_mms
    m = re.match(r"^(?P<name>[A-Za-z]+)_(?P<unit>[A-Za-z]+)$", h)
    if m:
        u = m.group("unit").lower()
        u = {"mms": "mm/s", "ms2": None, "degc": "degc"}.get(u, u)
        if u in UNITS:
            return m.group("name"), u
    return h, None


def name_key(name: str) -> str:
    """A header name reduced for alias lookup: lower case, only letters, digits and spaces.

    Parameters
    ----------
    name : str
        Header name (without its unit).

    Returns
    -------
    str
    """
    return re.sub(r"[^a-z0-9 ]", "", name.lower()).strip()


def channel_of(name: str) -> str | None:
    """The channel a header name stands for, by alias (None: unknown)."""
    key = name_key(name)
    compact = key.replace(" ", "")
    for ch, names in ALIASES.items():
        if compact in names or key in names:
            return ch
    for ch, names in ALIASES.items():  # "Actuator displacement", "Load cell force"
        words = key.split()
        if any(w in names and len(w) > 2 for w in words):
            return ch
    return None


def control_unit(name: str, unit: str | None) -> str | None:
    """The unit of a control-input column (a coil current in A, a command voltage in V), or
    None when the column is not one: its unit is neither a current nor a voltage, or it has
    no unit and its name does not say which (``current`` and ``Strom`` mean A, ``voltage``
    and ``Spannung`` V; a bare ``command`` needs its unit)."""
    if unit is not None:
        return unit if unit_quantity(unit) in CONTROL_QUANTITIES else None
    return _CONTROL_DEFAULT.get(name_key(name).replace(" ", ""))


def is_raw(name: str, unit: str | None) -> bool:
    """A raw transducer output (volts, counts) rather than an engineering value."""
    if unit is not None and UNITS.get(unit, ("",))[0] == "voltage":
        return True
    key = name_key(name)
    return any(w in key.split() for w in ("raw", "volt", "volts", "counts", "adc"))


def to_si(values: np.ndarray, unit: str) -> np.ndarray:
    """Values converted to SI: ``values * factor + offset`` of the unit (e.g. kN -> N, degC -> K).

    Parameters
    ----------
    values : ndarray
        Values in ``unit``.
    unit : str
        A normalised unit known to the unit table (:func:`norm_unit`).

    Returns
    -------
    ndarray
        The values in the SI unit of their quantity.
    """
    _q, factor, offset = UNITS[unit]
    return values * factor + offset


def unit_quantity(unit: str | None) -> str | None:
    """The quantity a unit measures (``"force"``, ``"length"``, ``"voltage"``, ...).

    Parameters
    ----------
    unit : str or None
        A normalised unit.

    Returns
    -------
    str or None
        None for no unit or an unknown one.
    """
    return None if unit is None else UNITS.get(unit, (None,))[0]
