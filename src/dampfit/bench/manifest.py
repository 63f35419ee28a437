r"""A campaign's test matrix: what the lab logged per file, from a manifest or the file names.

Labs keep the conditions of each run beside the data: a spreadsheet of the runs (the coil
current, the oil temperature, the gas pressure, the band tension, the serial number, what
they already did to the signals), or the file names themselves in the lab's own way
(``MR_A5F1p5I0p75.txt``: amplitude 5 mm, 1.5 Hz, 0.75 A, no separators and a letter for the
decimal point).  Both give one :class:`FileFacts` per file, which ingestion attaches to the
file's tests.

**A manifest** (``--manifest FILE``, or ``tests.csv``, ``test_matrix.csv`` or a single
``*.manifest.csv`` found beside the
data) is a CSV file (any delimiter) with a header row and one row per file.  A ``file``
column names the file (absolute, or relative to the manifest); every other column is named
with the grammar of the CSV reader's headers, ``name [unit]`` (``current [A]``,
``voltage [V]``, ``temperature [°C]``, ``gas pressure [bar]``, ``band tension [lb]``; also
``name (unit)`` and ``name_unit``).  Recognised:

==================================  ==========================================================
column                              what it becomes
==================================  ==========================================================
``current [A|mA]``, ``voltage [V]``  the test's operating point (an MR coil's input)
``temperature [°C|K|°F]``            the test's temperature (a constant channel when the file
                                     has none)
``amplitude [mm]``, ``frequency``    checked against what the conditioning measures
``name`` / ``test``                  the test's name
``serial``                           the damper's serial number
``preprocessing``                    what the lab did to the signals
                                     (:class:`dampfit.common.labfilter.LabFilter`)
any other ``name [unit]``            a condition of the test, in SI, kept with its unit
anything else                        kept as written
==================================  ==========================================================

**A name pattern** (``--name-pattern``) states how a lab names its files: fields in braces,
literal text between them, e.g. ``MR_A{amplitude [mm]}F{frequency [Hz]:p}I{current [A]:p}``;
a field ``{label [unit]:MARK}`` reads a number whose decimal mark is MARK (``p``, ``,``,
``_``; default ``.``), ``{serial}`` or ``{name}`` text, ``{*}`` anything.  The pattern matches
the whole file name without its suffix (or with it, when the pattern has one).  Its fields
are read like a manifest's columns; where both give a value, the manifest's row wins.
"""
from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from dampfit.bench.record import IngestError
from dampfit.common.labfilter import LabFilter
from dampfit.models import units as U

# what a manifest's columns may be measured in besides the reader's units
EXTRA_UNITS: dict[str, tuple[str, float, float]] = {
    "bar": ("pressure", 1e5, 0.0), "mbar": ("pressure", 100.0, 0.0),
    "pa": ("pressure", 1.0, 0.0), "kpa": ("pressure", 1e3, 0.0),
    "mpa": ("pressure", 1e6, 0.0), "psi": ("pressure", 6894.757293168361, 0.0),
    "hz": ("frequency", 1.0, 0.0), "khz": ("frequency", 1e3, 0.0),
    "rpm": ("frequency", 1.0 / 60.0, 0.0), "%": ("fraction", 0.01, 0.0),
    "nm": ("torque", 1.0, 0.0), "kg": ("mass", 1.0, 0.0),
}
SI_UNIT = {"length": "m", "force": "N", "time": "s", "temperature": "K", "velocity": "m/s",
           "voltage": "V", "current": "A", "pressure": "Pa", "frequency": "Hz",
           "fraction": "-", "torque": "N m", "mass": "kg"}
AUTO_NAMES = ("tests.csv", "test_matrix.csv")
_UNIT_TEXT = {"a": "A", "ma": "mA", "v": "V", "mv": "mV"}
AUTO_SUFFIX = ".manifest.csv"

_FILE_KEYS = {"file", "filename", "file name", "path", "datei", "dateiname"}
_NAME_KEYS = {"name", "test", "test name", "testname"}
_SERIAL_KEYS = {"serial", "serial number", "serialnumber", "serial no", "serialno", "sn",
                "seriennummer"}
_PRE_KEYS = {"preprocessing", "pre processing", "prefilter", "filter", "lab filter"}
_HEADER_RES = [re.compile(r"^(?P<name>.*?)\s*\[(?P<unit>[^\]]*)\]\s*$"),
               re.compile(r"^(?P<name>.*?)\s*\((?P<unit>[^)]*)\)\s*$"),
               re.compile(r"^(?P<name>[A-Za-z][A-Za-z ]*?)_(?P<unit>[A-Za-z%]+)$")]


def split_header(header: str) -> tuple[str, str | None, tuple[str, float, float] | None]:
    """A manifest column's header as (name, normalised unit, (quantity, factor, offset)):
    the CSV reader's units and those of :data:`EXTRA_UNITS`; no unit: (header, None, None)."""
    h = str(header).strip().strip('"').strip()
    name, unit = U.parse_header(h)
    if unit is not None:
        return name, unit, U.UNITS[unit]
    for pat in _HEADER_RES:
        m = pat.match(h)
        if m:
            u = U.norm_unit(m.group("unit"))
            if u in U.UNITS:
                return m.group("name").strip(), u, U.UNITS[u]
            if u in EXTRA_UNITS:
                return m.group("name").strip(), u, EXTRA_UNITS[u]
    return h, None, None


@dataclass
class FileFacts:
    """What the lab logged of one file (a manifest's row or what its name states).

    Attributes
    ----------
    where : str
        Where the facts come from (``tests.csv line 4``, ``the file name (--name-pattern)``).
    name, serial : str or None
        The test's name and the damper's serial number.
    control : (float, str, str) or None
        The operating point: SI value, ``"current"`` or ``"voltage"``, as written.
    temperature_k : float or None
        The test's temperature [K].
    amplitude_m, frequency_hz : float or None
        The nominal excitation, when logged.
    preprocessing : LabFilter or None
        What the lab did to the signals.
    conditions : dict
        Further logged quantities: label -> ``{"value": SI, "unit": SI unit, "written": str}``.
    cells : dict
        The other cells as written.
    error : str or None
        Why the file cannot be read as logged (an unreadable value): it is skipped.
    """

    where: str
    name: str | None = None
    serial: str | None = None
    control: tuple[float, str, str] | None = None
    temperature_k: float | None = None
    amplitude_m: float | None = None
    frequency_hz: float | None = None
    preprocessing: LabFilter | None = None
    conditions: dict = field(default_factory=dict)
    cells: dict = field(default_factory=dict)
    error: str | None = None
    notes: list[str] = field(default_factory=list)

    def over(self, other: FileFacts | None) -> FileFacts:
        """These facts, completed by ``other``'s where these say nothing (a manifest's row
        over what the file name states)."""
        if other is None:
            return self
        out = FileFacts(f"{self.where}; {other.where}")
        for k in ("name", "serial", "control", "temperature_k", "amplitude_m", "frequency_hz",
                  "preprocessing", "error"):
            setattr(out, k, getattr(self, k) if getattr(self, k) is not None
                    else getattr(other, k))
        out.conditions = {**other.conditions, **self.conditions}
        out.cells = {**other.cells, **self.cells}
        out.notes = self.notes + other.notes
        return out

    def to_dict(self) -> dict:
        """The facts for the JSON outputs (SI values with their units)."""
        d: dict = {"from": self.where}
        if self.name is not None:
            d["name"] = self.name
        if self.serial is not None:
            d["serial"] = self.serial
        if self.control is not None:
            v, q, w = self.control
            d["control"] = {"value": v, "unit": "A" if q == "current" else "V",
                            "quantity": q, "written": w}
        if self.temperature_k is not None:
            d["temperature_k"] = self.temperature_k
        if self.amplitude_m is not None:
            d["amplitude_mm"] = self.amplitude_m * 1e3
        if self.frequency_hz is not None:
            d["frequency_hz"] = self.frequency_hz
        if self.preprocessing is not None:
            d["preprocessing"] = self.preprocessing.text()
        if self.conditions:
            d["conditions"] = self.conditions
        if self.cells:
            d["cells"] = self.cells
        return d


def _number(text: str, mark: str = ".") -> float:
    s = str(text).strip()
    if mark != ".":
        s = s.replace(mark, ".")
    elif "," in s and "." not in s:
        s = s.replace(",", ".")   # a decimal comma (German locale)
    v = float(s)
    if not math.isfinite(v):
        raise ValueError(text)
    return v


def interpret(cells: dict[str, str], where: str, marks: dict[str, str] | None = None
              ) -> FileFacts:
    """A manifest row's cells (header -> text; the ``file`` column left out) as facts.

    Parameters
    ----------
    cells : dict
        Header as written -> cell text.
    where : str
        Where the row is (for the messages).
    marks : dict, optional
        Header -> decimal mark of its numbers (a name pattern's ``:p``).

    Returns
    -------
    FileFacts
        With ``error`` set when a value cannot be read.
    """
    marks = marks or {}
    ff = FileFacts(where)
    controls = []
    for header, text in cells.items():
        text = "" if text is None else str(text).strip()
        name, unit, spec = split_header(header)
        key = U.name_key(name)
        if key in _FILE_KEYS:
            continue
        if not text:
            continue
        if key in _NAME_KEYS and unit is None:
            ff.name = text
            continue
        if key in _SERIAL_KEYS and unit is None:
            ff.serial = text
            continue
        if key in _PRE_KEYS and unit is None:
            try:
                ff.preprocessing = LabFilter.parse(text)
            except ValueError as exc:
                ff.error = f"{where}, column {header!r}: {exc}"
                return ff
            continue
        cu = U.control_unit(name, unit) if (unit is None or spec is None or
                                           spec[0] in U.CONTROL_QUANTITIES) else None
        if spec is None and cu is None:
            ff.cells[header] = text
            continue
        try:
            v = _number(text, marks.get(header, "."))
        except ValueError:
            ff.error = (f"{where}, column {header!r}: {text!r} is not a number"
                        + (f" with the decimal mark {marks[header]!r}" if header in marks
                           else ""))
            return ff
        if cu is not None:
            q, f, o = U.UNITS[cu]
            controls.append((header, v * f + o, q, f"{text} {_UNIT_TEXT.get(cu, cu)}"))
            continue
        q, f, o = spec
        si = v * f + o
        ch = U.channel_of(name)
        if q == "temperature" and ch == "temperature":
            ff.temperature_k = si
        elif q == "length" and key in ("amplitude", "amp", "stroke amplitude"):
            ff.amplitude_m = si
        elif q == "frequency" and key in ("frequency", "freq", "f", "frequenz"):
            ff.frequency_hz = si
        else:
            ff.conditions[name] = {"value": si, "unit": SI_UNIT.get(q, unit), "written":
                                   f"{text} {unit}"}
    if controls:
        # an MR coil's physical input is its current: a current column wins over a voltage
        controls.sort(key=lambda c: c[2] != "current")
        h, v, q, w = controls[0]
        ff.control = (v, q, w)
        for h2, v2, q2, w2 in controls[1:]:
            ff.conditions[split_header(h2)[0]] = {"value": v2, "unit": "A" if q2 == "current"
                                                  else "V", "written": w2}
            ff.notes.append(f"{where}: the operating point is the {q} ({h!r}); {h2!r} kept as "
                            "a condition")
    return ff


@dataclass
class Manifest:
    """A manifest file read: its path and the facts of every file it lists, in row order."""

    path: Path
    rows: list[tuple[Path, FileFacts]]

    def lookup(self, path: Path) -> FileFacts | None:
        """The facts of a data file: by its resolved path, else by its name when one row
        only has that name."""
        rp = Path(path).resolve()
        for p, ff in self.rows:
            if p.resolve() == rp:
                return ff
        same = [ff for p, ff in self.rows if p.name == Path(path).name]
        return same[0] if len(same) == 1 else None

    def lists(self, path: Path) -> bool:
        """Whether the manifest lists ``path`` (the manifest itself is not data)."""
        return self.lookup(path) is not None


def read_manifest(path: str | Path) -> Manifest:
    """A manifest CSV read (see the module docstring).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Manifest

    Raises
    ------
    IngestError
        When the file cannot be read, has no header row or no ``file`` column, or a row
        names no file (the message names the manifest and the row).
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise IngestError(f"{path}: cannot read the manifest ({exc.strerror or exc})") from None
    text = None
    for enc in ("utf-8-sig", "cp1252"):
        try:
            text = raw.decode(enc)
            break
        except UnicodeDecodeError:
            continue
    if text is None or not text.strip():
        raise IngestError(f"{path}: an empty manifest (expected a header row with a 'file' "
                          "column and a row per file)")
    # the lines as an editor numbers them (comment and blank lines skipped, not renumbered)
    lines = [(k, ln) for k, ln in enumerate(text.splitlines(), start=1)
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise IngestError(f"{path}: an empty manifest (expected a header row with a 'file' "
                          "column and a row per file)")
    try:
        dialect = csv.Sniffer().sniff(lines[0][1], delimiters=",;\t|")
        delim = dialect.delimiter
    except csv.Error:
        delim = ","
    numbered = [(k, next(csv.reader(io.StringIO(ln), delimiter=delim))) for k, ln in lines]
    hline, hrow = numbered[0]
    header = [h.strip() for h in hrow]
    fcol = next((i for i, h in enumerate(header) if U.name_key(split_header(h)[0])
                 in _FILE_KEYS), None)
    if fcol is None:
        raise IngestError(f"{path}, line {hline}: no 'file' column in the header "
                          f"({', '.join(header)}): a manifest names each data file in a "
                          "column 'file'")
    out = []
    for k, row in numbered[1:]:
        where = f"{path.name} line {k}"
        if len(row) > len(header):
            raise IngestError(f"{path}, line {k}: {len(row)} cells, the header has "
                              f"{len(header)}")
        row = row + [""] * (len(header) - len(row))
        fname = row[fcol].strip()
        if not fname:
            raise IngestError(f"{path}, line {k}: no file named in the column "
                              f"{header[fcol]!r}")
        f = Path(fname)
        if not f.is_absolute():
            f = path.parent / f
        cells = {h: c for i, (h, c) in enumerate(zip(header, row)) if i != fcol}
        out.append((f, interpret(cells, where)))
    if not out:
        raise IngestError(f"{path}: a header and no row (expected a row per file)")
    return Manifest(path, out)


def auto_manifest(folder: Path) -> Path | None:
    """The manifest a folder holds by name (``tests.csv``, ``test_matrix.csv``, a single
    ``*.manifest.csv``), or None."""
    for n in AUTO_NAMES:
        if (folder / n).is_file():
            return folder / n
    found = sorted(f for f in folder.glob("*" + AUTO_SUFFIX) if f.is_file())
    return found[0] if len(found) == 1 else None


def is_manifest_name(path: Path) -> bool:
    """Whether a file's name makes it a manifest (not data)."""
    return path.name.lower() in AUTO_NAMES or path.name.lower().endswith(AUTO_SUFFIX)


# ------------------------------------------------------------------------------ name patterns
_FIELD = re.compile(r"\{([^{}]*)\}")


@dataclass
class NamePattern:
    """A lab's file-name rule (see the module docstring).

    Attributes
    ----------
    text : str
        The pattern as given.
    regex : re.Pattern
        What it compiles to.
    fields : list of (str, str, str)
        Group name, header (``current [A]``) and decimal mark of each field.
    """

    text: str
    regex: re.Pattern
    fields: list[tuple[str, str, str]]

    @classmethod
    def parse(cls, text: str) -> NamePattern:
        """Compile a pattern.

        Raises
        ------
        ValueError
            A pattern without fields, an empty field, unbalanced braces, a field twice.
        """
        if text.count("{") != text.count("}"):
            raise ValueError(f"--name-pattern {text!r}: unbalanced braces")
        parts, fields, pos = [], [], 0
        seen = set()
        for k, m in enumerate(_FIELD.finditer(text)):
            parts.append(re.escape(text[pos:m.start()]))
            pos = m.end()
            body = m.group(1).strip()
            if body == "*":
                parts.append(".*?")
                continue
            if not body:
                raise ValueError(f"--name-pattern {text!r}: an empty field {{}} (write "
                                 "{label [unit]}, {serial}, {name} or {*})")
            mark = "."
            if ":" in body:
                body, mark = body.rsplit(":", 1)
                body = body.strip()
                if len(mark) != 1 or mark.isdigit() or mark in "+-":
                    raise ValueError(f"--name-pattern {text!r}: decimal mark {mark!r} of "
                                     f"field {body!r}: expected one character that is no "
                                     "digit (p, ',', '_', '.')")
            if body in seen:
                raise ValueError(f"--name-pattern {text!r}: field {body!r} twice")
            seen.add(body)
            g = f"f{k}"
            name, unit, spec = split_header(body)
            numeric = spec is not None or U.control_unit(name, unit) is not None
            if numeric:
                num = r"[+-]?\d+(?:" + re.escape(mark) + r"\d+)?"
                if mark == ".":
                    num = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)"
                parts.append(f"(?P<{g}>{num})")
            else:
                parts.append(f"(?P<{g}>.+?)")
            fields.append((g, body, mark))
        parts.append(re.escape(text[pos:]))
        if not fields:
            raise ValueError(f"--name-pattern {text!r}: no field in braces (e.g. "
                             "'A{amplitude [mm]}_I{current [A]:p}')")
        return cls(text, re.compile("^" + "".join(parts) + "$", re.IGNORECASE), fields)

    def facts(self, path: Path) -> FileFacts | None:
        """What a file's name states, or None when the pattern does not match it."""
        p = Path(path)
        m = self.regex.match(p.stem) or self.regex.match(p.name)
        if m is None:
            return None
        cells = {h: m.group(g) for g, h, _ in self.fields}
        return interpret(cells, f"the file name {p.name!r} (--name-pattern)",
                         {h: mark for _, h, mark in self.fields if mark != "."})
