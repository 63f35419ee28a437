"""What the command groups share: the user-error type, the parsing of NAME=VALUE and number
lists, JSON output (a file written atomically, or '-' for stdout), and the damper given as a
model name or a card.  The program itself is assembled by :mod:`dampfit.cli.main`."""
from __future__ import annotations

import json
import sys

from dampfit.common.errors import InputError
from dampfit.common.output import atomic_write
from dampfit.common.version import tool_version  # noqa: F401 (the commands take it from here)
from dampfit.models.resolve import Damper, is_card_ref, resolve_damper  # noqa: F401


class UserError(InputError):
    """Bad input from the user: a flag, its value, a combination of flags.

    Printed as one line, exit code 2.
    """


def parse_params(items: list[str] | None) -> dict[str, float]:
    """Parse ``--param NAME=VALUE`` flags.

    Parameters
    ----------
    items : list of str or None
        The flags' values, e.g. ``["k_s=8e6", "c=2e5"]`` (SI units).

    Returns
    -------
    dict of str to float
        Value by name; a name given twice keeps the last value.

    Raises
    ------
    UserError
        An item without ``=`` or whose value is not a number.
    """
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UserError(f"--param {item!r}: expected NAME=VALUE (SI units), e.g. k_s=8e6")
        name, val = item.split("=", 1)
        try:
            out[name.strip()] = float(val)
        except ValueError:
            raise UserError(f"--param {item!r}: {val!r} is not a number") from None
    return out


def parse_floats(text: str, what: str) -> list[float]:
    """Parse a comma-separated list of numbers (``"1,2.5,4"``); empty items are skipped.

    Parameters
    ----------
    text : str
        The flag's value.
    what : str
        The flag, for the message (``"--freq"``).

    Returns
    -------
    list of float
        The numbers, in the units the flag names.

    Raises
    ------
    UserError
        An item that is not a number, or no number at all.
    """
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise UserError(f"{what}: no numbers given")
    return vals


def parse_assign(items: list[str] | None, flag: str) -> dict[str, str]:
    """Parse ``CHANNEL=VALUE`` flags (``--column``, ``--unit``, ``--signal``, ``--shift``).

    Parameters
    ----------
    items : list of str or None
        The flags' values.
    flag : str
        The flag, for the message.

    Returns
    -------
    dict of str to str
        Value by channel, both stripped (and the value of its double quotes).

    Raises
    ------
    UserError
        An item without ``=``.
    """
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UserError(f"{flag} {item!r}: expected CHANNEL=VALUE")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip().strip('"')
    return out


def emit_json(obj, dest: str | None, force: bool) -> None:
    """Write a JSON document, indented (numpy scalars and arrays as plain numbers and lists).

    Parameters
    ----------
    obj : object
        The document.
    dest : str or None
        A file (written atomically), ``"-"`` for standard output, ``None`` for nowhere.
    force : bool
        Overwrite an existing file.

    Raises
    ------
    OutputExistsError
        The file exists and ``force`` is false.
    """
    if dest is None:
        return
    from dampfit.models.card import _json

    text = json.dumps(obj, indent=2, default=_json) + "\n"
    if dest == "-":
        sys.stdout.write(text)
    else:
        atomic_write(dest, text, force=force)


def say(args, text: str) -> None:
    """Print a line about what was written.

    On stderr when the JSON goes to stdout (``--json -``), else on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments (its ``json``).
    text : str
        The line.
    """
    print(text, file=sys.stderr if getattr(args, "json", None) == "-" else sys.stdout)


def model_or_card(args, params: dict) -> tuple:
    """The damper of ``--model NAME`` or ``--card CARD.json``, with the ``--param`` values.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments (``model``, ``card``).
    params : dict
        Parameter values [SI] from ``--param``; they override a card's.

    Returns
    -------
    tuple
        ``(model, values)``: the model name or the card's model, and the parameter values.

    Raises
    ------
    UserError
        Both or neither of ``--model`` and ``--card`` given.
    InputError
        The card cannot be read (:func:`dampfit.models.resolve.resolve_damper`).
    """
    if getattr(args, "card", None):
        if args.model:
            raise UserError("give --model or --card, not both")
        d = resolve_damper(args.card, params, card=True)
        return d.model, d.values
    if not args.model:
        raise UserError("which damper? give --model NAME or --card CARD.json")
    return args.model, params


def add_history_flags(p, what: str) -> None:
    """``--serial``, ``--lot`` and ``--store``: keep the command's result in a damper's history
    (:mod:`dampfit.acceptance.history`).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    what : str
        What is kept, in words (``"the fit"``).
    """
    p.add_argument("--serial", metavar="SERIAL", help=f"keep {what} in this damper's history "
                   "(see dampfit history)")
    p.add_argument("--lot", metavar="LOT", help="the lot the damper belongs to (with --serial)")
    p.add_argument("--store", metavar="FILE.sqlite|URL", help="the history store: an SQLite "
                   "file (default dampfit-history.sqlite here) or a PostgreSQL URL "
                   "(postgresql://user@host/db)")


def check_history_flags(args) -> bool:
    """Whether the command keeps its result in a history, checked before any work.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``serial``, ``lot``, ``store``).

    Returns
    -------
    bool

    Raises
    ------
    UserError
        ``--store`` or ``--lot`` without ``--serial``.
    """
    serial, lot, store = (getattr(args, k, None) for k in ("serial", "lot", "store"))
    if (store or lot) and not serial:
        raise UserError(f"{'--store' if store else '--lot'}: give the damper's --serial too")
    return bool(serial)


def keep_record(args, record, card_json: str | None, what: str) -> None:
    """Write ``record`` to the history store of ``args`` and say so.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``serial``, ``store``, ``quiet``).
    record : Record
        The record (:mod:`dampfit.acceptance.history`).
    card_json : str or None
        The card kept with it.
    what : str
        What was recorded, in words (``"fit"``).
    """
    from dampfit.acceptance.history import DEFAULT_STORE, Store

    where = args.store or DEFAULT_STORE
    with Store(where) as st:
        rid = st.add(record, card_json)
    say(args, f"recorded the {what} of {args.serial} in {where} (record {rid})")
