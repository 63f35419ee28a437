"""What the command groups share: the user-error type, the parsing of NAME=VALUE and number
lists, JSON output (a file written atomically, or '-' for stdout), and the damper given as a
model name or a card.  The program itself is assembled by :mod:`dampfit.cli.main`."""
from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

from dampfit.common.output import atomic_write
from dampfit.common.version import tool_version  # noqa: F401 (the commands take it from here)


class UserError(Exception):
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


@dataclass
class Damper:
    """A damper as a command was given it: its model, the values (card values overridden by
    --param), the card it came from (None for a model name) and a label for tables."""
    model: object                    # models.compose.DamperModel
    values: dict
    card: object = None              # models.card.Card or None
    label: str = ""


def is_card_ref(ref: str) -> bool:
    """A damper reference names a card when it ends in .json or is an existing file."""
    return str(ref).lower().endswith(".json") or Path(ref).is_file()


def resolve_damper(ref: str, params: dict | None = None, with_measurement: bool = False,
                   card: bool | None = None, control: float | str | None = None) -> Damper:
    """The one resolver of "a model name or a card file" (simulate, kstar, vehicle, and
    --card of plan and bench): a card (``card=True``, or ``ref`` ending in .json or an existing
    file) is loaded and checked by :func:`models.card.load_card`; anything else is a model name
    (``maxwell+friction``).  ``params`` override the values (a card's too).  ``control``: the
    operating point at which a card with a control section is evaluated (cards only)."""
    from dampfit.models.compose import get_model

    params = dict(params or {})
    if card or (card is None and is_card_ref(ref)):
        from dampfit.models.card import load_card

        c = load_card(ref)
        model, values = c.build(with_measurement=with_measurement, control=control)
        return Damper(model, {**values, **params}, c, Path(ref).stem)
    if control is not None:
        raise UserError("--control needs a card with a control section (CARD.json)")
    model = get_model(ref)
    return Damper(model, params, None, str(ref))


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
