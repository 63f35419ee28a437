"""Campaign folders in realistic CSV dialects (the CAN logs: :mod:`dampfit.bench.writers.canwriter`).

Campaign folder: one file per test plus ``manifest.json`` with the nominal excitation of every
test, its evaluated window, the DAQ settings and the truth (model and parameters) when the data
come from the virtual bench.

CSV dialects (``DIALECTS``):

=============  ============================================================================
``plain``      ``,`` and ``.``; ``time_s,displacement_mm,force_n,temperature_c``; UTF-8
``de``         ``;`` and decimal comma, cp1252, metadata lines above the header,
               ``Zeit [s];Weg [mm];Kraft [kN];Temperatur [°C]``
``units-row``  ``,``; names row then units row (``s,mm,N,degC``); UTF-8 with BOM
``abs-time``   absolute date-time stamps and raw-volt columns beside the engineering ones,
               as the FSAE dyno exports (``Timestamp,Force (V),Force (N),...``)
``mts``        MTS 793-style tab-separated text: header lines, names row, units row
=============  ============================================================================
"""
from __future__ import annotations

import datetime as _dt
import io
import json
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Callable

import numpy as np

from dampfit.common.output import atomic_folder

from dampfit.bench.campaign import Campaign, Test

KELVIN = 273.15
START = _dt.datetime(2026, 3, 2, 9, 0, 0)


@dataclass(frozen=True)
class Column:
    """One column a CSV dialect writes.

    Parameters
    ----------
    header : str
        Its header cell, as the dialect's lab would write it (``"Kraft [kN]"``).
    get : callable
        ``get(test) -> ndarray``: the column's values from a test, in the column's unit.
    fmt : str
        Format of one value (``"{:.6f}"``); the decimal separator is replaced afterwards.
    """
    header: str
    get: Callable[[Test], np.ndarray]
    fmt: str = "{:.6f}"


def _T_c(test: Test) -> np.ndarray:
    return test.temperature - KELVIN


def _volts(v: np.ndarray, full_scale: float) -> np.ndarray:
    return 2.5 + 2.5 * v / full_scale  # a 0-5 V transducer output


@dataclass(frozen=True)
class Dialect:
    """A CSV dialect of the virtual bench, as a lab's software would write its exports.

    Parameters
    ----------
    name : str
        Dialect name for ``dampfit bench --dialect``.
    sep : str
        Field separator.
    decimal : str
        Decimal separator.
    encoding : str
        Text encoding (``"cp1252"``, ``"utf-8-sig"`` ...).
    suffix : str
        File suffix (``".csv"``, ``".dat"``).
    columns : tuple of Column
        The columns, in order.
    units_row : tuple of str, optional
        A units row written below the header.
    metadata : callable, optional
        ``metadata(test, campaign) -> list[str]``: lines written above the header.
    doc : str
        One-line description.
    """
    name: str
    sep: str
    decimal: str
    encoding: str
    suffix: str
    columns: tuple[Column, ...]
    units_row: tuple[str, ...] | None = None
    metadata: Callable[[Test, Campaign], list[str]] | None = None
    doc: str = ""

    def render(self, test: Test, camp: Campaign) -> bytes:
        """One test as the bytes of a file in this dialect.

        Parameters
        ----------
        test : Test
            The test to write.
        camp : Campaign
            Its campaign (for the metadata lines).

        Returns
        -------
        bytes
            The file's content in the dialect's encoding.
        """
        out = io.StringIO()
        if self.metadata:
            for line in self.metadata(test, camp):
                out.write(line + "\n")
        out.write(self.sep.join(c.header for c in self.columns) + "\n")
        if self.units_row:
            out.write(self.sep.join(self.units_row) + "\n")
        cols = [c.get(test) for c in self.columns]
        for i in range(len(test.t)):
            cells = []
            for c, v in zip(self.columns, cols):
                s = v[i] if isinstance(v[i], str) else c.fmt.format(v[i])
                if self.decimal != ".":
                    s = s.replace(".", self.decimal)
                cells.append(s)
            out.write(self.sep.join(cells) + "\n")
        return out.getvalue().encode(self.encoding)


def _abs_stamps(test: Test) -> np.ndarray:
    base = START + _dt.timedelta(seconds=test.start_s)
    return np.array([(base + _dt.timedelta(seconds=float(s))).strftime("%Y-%m-%d %H:%M:%S.%f")
                     for s in test.t], dtype=object)


def _meta_de(test: Test, camp: Campaign) -> list[str]:
    n = test.nominal
    lines = ["Prüfstand;virtueller Prüfstand (dampfit)",
             f"Datum;{(START + _dt.timedelta(seconds=test.start_s)).strftime('%d.%m.%Y %H:%M:%S')}",
             f"Versuch;{test.name}"]
    if n is not None:
        lines += [f"Amplitude;{n.amplitude * 1e3:.3f} mm".replace(".", ","),
                  f"Frequenz;{n.frequency:.4f} Hz".replace(".", ",")]
    return [*lines, ""]


def _meta_mts(test: Test, camp: Campaign) -> list[str]:
    return ["MTS793|MPT|ENU|1|0|.|/|:|1|0|0|A", f"Data Acquisition: {test.name}",
            "Station Name: virtual bench", ""]


DIALECTS: dict[str, Dialect] = {}


def register_dialect(d: Dialect) -> None:
    """Register a CSV dialect for the virtual bench (a name registered again is replaced).

    Parameters
    ----------
    d : Dialect
        The dialect.
    """
    DIALECTS[d.name] = d


register_dialect(Dialect(
    "plain", ",", ".", "utf-8", ".csv",
    (Column("time_s", lambda t: t.t), Column("displacement_mm", lambda t: t.x * 1e3),
     Column("force_n", lambda t: t.force, "{:.2f}"),
     Column("temperature_c", _T_c, "{:.3f}")),
    doc="comma separated, units in the header names"))
register_dialect(Dialect(
    "de", ";", ",", "cp1252", ".csv",
    (Column("Zeit [s]", lambda t: t.t), Column("Weg [mm]", lambda t: t.x * 1e3),
     Column("Kraft [kN]", lambda t: t.force / 1e3, "{:.5f}"),
     Column("Temperatur [°C]", _T_c, "{:.3f}")),
    metadata=_meta_de, doc="German locale: ';' and decimal comma, cp1252, metadata lines"))
register_dialect(Dialect(
    "units-row", ",", ".", "utf-8-sig", ".csv",
    (Column("Time", lambda t: t.t), Column("Displacement", lambda t: t.x * 1e3),
     Column("Force", lambda t: t.force, "{:.2f}"), Column("Temperature", _T_c, "{:.3f}")),
    units_row=("s", "mm", "N", "degC"), doc="names row, then a units row; UTF-8 with BOM"))
register_dialect(Dialect(
    "abs-time", ",", ".", "utf-8", ".csv",
    (Column("Timestamp", _abs_stamps, "{}"),
     Column("Force (V)", lambda t: _volts(t.force, 50e3), "{:.9f}"),
     Column("Force (N)", lambda t: t.force, "{:.6f}"),
     Column("Displacement (V)", lambda t: _volts(t.x, 0.1), "{:.9f}"),
     Column("Displacement (mm)", lambda t: t.x * 1e3, "{:.6f}"),
     Column("Temperature (V)", lambda t: _volts(_T_c(t), 200.0), "{:.9f}"),
     Column("Temperature (C)", _T_c, "{:.6f}")),
    doc="absolute date-time stamps, raw volts beside engineering columns"))
register_dialect(Dialect(
    "mts", "\t", ".", "utf-8", ".dat",
    (Column("Time", lambda t: t.t), Column("Displacement", lambda t: t.x * 1e3),
     Column("Force", lambda t: t.force / 1e3, "{:.5f}"),
     Column("Temperature", _T_c, "{:.3f}")),
    units_row=("Sec", "mm", "kN", "C"), metadata=_meta_mts,
    doc="MTS 793-style tab-separated export with names and units rows"))


def test_record(test: Test) -> dict:
    """A test's entry in a campaign's ``manifest.json``.

    Parameters
    ----------
    test : Test
        The test.

    Returns
    -------
    dict
        ``name``, ``start_s``, ``samples``, ``duration_s``, the nominal excitation
        (:meth:`Excitation.as_dict`), ``evaluated_s`` when marked, and the test's ``meta``.
    """
    n = test.nominal
    rec = {"name": test.name, "start_s": test.start_s, "samples": len(test.t),
           "duration_s": test.duration}
    if n is not None:
        rec.update(n.as_dict())
    if test.evaluated:
        rec["evaluated_s"] = list(test.evaluated)
    rec.update({k: v for k, v in test.meta.items()})
    return rec


test_record.__test__ = False


def write_campaign(camp: Campaign, folder, dialect: str = "plain", force: bool = False,
                   continuous: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
                   ) -> Path:
    """Write one file per test and ``manifest.json`` into ``folder``, all or nothing: the files
    are written into a temporary folder beside it, which then replaces ``folder``.
    ``continuous`` = (t, x, F, T) also writes the whole run as one log ``continuous.csv``."""
    if dialect not in DIALECTS:
        raise ValueError(f"unknown CSV dialect {dialect!r}; dialects: {', '.join(DIALECTS)}")
    d = DIALECTS[dialect]
    folder = Path(folder)
    with atomic_folder(folder, force) as tmp:
        files = []
        for i, test in enumerate(camp.tests):
            name = f"{i + 1:02d}_{test.name}{d.suffix}"
            (tmp / name).write_bytes(d.render(test, camp))
            files.append(name)
        if continuous is not None:
            t, x, F, T = continuous
            whole = Test("continuous", t, x, F, temperature=T, start_s=0.0)
            (tmp / f"continuous{d.suffix}").write_bytes(d.render(whole, camp))
        manifest = {"format": "dampfit campaign", "version": 1, "dialect": dialect,
                    "encoding": d.encoding, "meta": camp.meta,
                    "tests": [dict(test_record(t), file=f) for t, f in zip(camp.tests, files)]}
        if continuous is not None:
            manifest["continuous_file"] = f"continuous{d.suffix}"
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=2, default=float) + "\n")
    return folder


