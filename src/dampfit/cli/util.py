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
    """Bad input from the user: printed as one paragraph, exit code 2."""


def parse_params(items: list[str] | None) -> dict[str, float]:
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
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise UserError(f"{what}: no numbers given")
    return vals


def parse_assign(items: list[str] | None, flag: str) -> dict[str, str]:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UserError(f"{flag} {item!r}: expected CHANNEL=VALUE")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip().strip('"')
    return out


def emit_json(obj, dest: str | None, force: bool) -> None:
    """``obj`` as JSON to ``dest`` (written atomically, refused if it exists without
    ``force``), to stdout for '-', nowhere for None."""
    if dest is None:
        return
    from dampfit.models.card import _json

    text = json.dumps(obj, indent=2, default=_json) + "\n"
    if dest == "-":
        sys.stdout.write(text)
    else:
        atomic_write(dest, text, force=force)


def say(args, text: str) -> None:
    """A progress line: on stderr when the JSON goes to stdout."""
    print(text, file=sys.stderr if getattr(args, "json", None) == "-" else sys.stdout)


def model_or_card(args, params: dict) -> tuple:
    """(model, parameter values) from --model NAME or --card CARD.json (flags override)."""
    if getattr(args, "card", None):
        if args.model:
            raise UserError("give --model or --card, not both")
        d = resolve_damper(args.card, params, card=True)
        return d.model, d.values
    if not args.model:
        raise UserError("which damper? give --model NAME or --card CARD.json")
    return args.model, params
