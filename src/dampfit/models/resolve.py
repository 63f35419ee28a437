"""The one way from what a user names to a damper model: a model name (``maxwell+friction``)
or a damper card file, with parameter overrides.  Used by every command that takes a damper
(simulate, kstar, vehicle, ``--card`` of plan and bench) and by the layers above."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from dampfit.models.params import ModelError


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
    file) is loaded and checked by :func:`dampfit.models.card.load_card`; anything else is a model name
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
        raise ModelError("--control needs a card with a control section (CARD.json)")
    model = get_model(ref)
    return Damper(model, params, None, str(ref))
