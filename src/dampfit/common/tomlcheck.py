"""The one reader and number check of the TOML files a user writes: plan files, acceptance
specifications, vehicle files, column and signal maps.

Every message names the file, the table and the key, shows the value (short, whatever it is)
and says what was expected; the caller gives its own error class, which the command line
turns into one line and exit code 2.  A file is refused when it is not UTF-8, not TOML, or
nested so deeply that the parser would recurse out of the stack; a number when it is a
boolean, a string, a date, an array, or not finite (``nan``, ``inf``, ``1e999``)."""
from __future__ import annotations

import math
from dataclasses import dataclass
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

TOMLDecodeError = tomllib.TOMLDecodeError


def show(v) -> str:
    """A TOML value as it appears in a message: short, whatever it is.

    Parameters
    ----------
    v : object
        A value read from TOML (number, boolean, string, table, array, date).

    Returns
    -------
    str
        Numbers by ``repr``, strings cut to 40 characters, ``"a table"``, ``"an array of n"``,
        booleans and other types named (``"true (a boolean)"``).
    """
    if isinstance(v, bool):
        return f"{str(v).lower()} (a boolean)"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return repr(v) if len(v) <= 40 else repr(v[:37] + "...")
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return f"an array of {len(v)}"
    return f"{v} (a {type(v).__name__})"


def loads(text: str, where: str, error: type[Exception]) -> dict:
    """Parse a TOML text.

    Parameters
    ----------
    text : str
        The TOML document.
    where : str
        What the text is (usually the file name), put first in a message.
    error : type of Exception
        The caller's error class.

    Returns
    -------
    dict
        The document.

    Raises
    ------
    error
        The text is not valid TOML, or its arrays or tables are nested so deeply that the parser
        runs out of recursion.
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{where}: not valid TOML ({exc})") from None
    except RecursionError:  # the parser recurses into nested arrays and inline tables
        raise error(f"{where}: arrays or tables nested too deeply") from None


def read(path, error: type[Exception], what: str = "file") -> dict:
    """Read and parse the TOML file ``path``.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    error : type of Exception
        Raised (with the file named) when the file is missing, not UTF-8 text or not TOML.
    what : str
        What the file should be, for the message of a missing file (``"plan file"``).

    Returns
    -------
    dict
        The document.

    Raises
    ------
    error
        The file is missing, not UTF-8 or not valid TOML (see :func:`loads`).
    """
    p = Path(path)
    if not p.is_file():
        raise error(f"{p}: no such {what}")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise error(f"{p}: not a UTF-8 text file") from None
    return loads(text, str(p), error)


@dataclass(frozen=True)
class Bounds:
    """What a number read from a TOML file must be (:func:`number`).

    Attributes
    ----------
    integer : bool
        A whole number is required (``3`` or ``3.0``).
    positive, nonnegative : bool
        ``> 0`` or ``>= 0`` is required.
    above : float or None
        The value must be greater than this (e.g. -273.15 for a temperature in deg C).
    maximum : float or None
        The largest value accepted.
    beyond : str
        Why values above ``maximum`` are refused (``"beyond any damper test"``), added to the
        message.
    """

    integer: bool = False
    positive: bool = False
    nonnegative: bool = False
    above: float | None = None
    maximum: float | None = None
    beyond: str = ""


def number(value, where: str, key: str, error: type[Exception], bounds: Bounds | None = None,
           **overrides) -> float:
    """``value`` as a float (an int with ``integer``), or ``error`` saying why not.

    Parameters
    ----------
    value
        What the TOML file holds under ``key``.
    where : str
        The file and table, e.g. ``"spec.toml: [[point]] 2"``.
    key : str
        The key, with its unit in the name (``velocity_mms``).
    error : type of Exception
        The caller's error class.
    bounds : Bounds, optional
        What the number must be (whole, positive, non-negative, above a value, at most one).
    **overrides
        Fields of :class:`Bounds` to set (``positive=True``, ``maximum=5.0``).

    Returns
    -------
    float or int
        The value, an ``int`` when ``integer``.

    Raises
    ------
    error
        The value is a boolean or not a number (string, date, array, table), not finite, not
        whole when ``integer``, or outside the bounds asked for; the message is
        ``"<where>: <key> = <value>: <what was expected>"``.
    """
    from dampfit.common.overrides import overridden

    b = overridden(Bounds, bounds, overrides)
    integer, positive, nonnegative = b.integer, b.positive, b.nonnegative
    above, maximum, beyond = b.above, b.maximum, b.beyond
    head = f"{where}: {key} = {show(value)}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise error(f"{head}: expected a number")
    if not math.isfinite(value):
        raise error(f"{head}: expected a finite number")
    if integer and not float(value).is_integer():
        raise error(f"{head}: expected a whole number")
    if positive and value <= 0:
        raise error(f"{head}: must be positive")
    if nonnegative and value < 0:
        raise error(f"{head}: must not be negative")
    if above is not None and value <= above:
        raise error(f"{head}: must be above {above:g}")
    if maximum is not None and value > maximum:
        raise error(f"{head}: more than {maximum:g}" + (f", {beyond}" if beyond else ""))
    return int(value) if integer else float(value)


def check_keys(table: dict, allowed, where: str, error: type[Exception],
               hint: str = "") -> None:
    """Refuse a table that holds a key not allowed.

    Parameters
    ----------
    table : dict
        The TOML table.
    allowed : iterable of str
        The keys it may have.
    where : str
        The file and table, for the message.
    error : type of Exception
        The caller's error class.
    hint : str
        Added to the message in parentheses (e.g. where the units go).

    Raises
    ------
    error
        The first unknown key (in sorted order), with the allowed keys listed.
    """
    bad = sorted(set(table) - set(allowed))
    if bad:
        raise error(f"{where}: unknown key {bad[0]!r}" + (f" ({hint})" if hint else "")
                    + f"; keys: {', '.join(sorted(allowed))}")
