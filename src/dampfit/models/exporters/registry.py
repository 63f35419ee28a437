"""The exporters' registry: :class:`Exporter`, :func:`register_exporter`, :func:`export`
(each format's module registers itself here; the package imports them all)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from collections.abc import Callable

from dampfit.models.params import ModelError


class ExportError(ModelError):
    """A card cannot be exported in the asked format (or a tool for it is missing)."""


@dataclass(frozen=True)
class Exporter:
    """A simulator format a card can be exported to.

    Parameters
    ----------
    name : str
        Format name for ``dampfit export --format`` (``"dpr"``).
    suffix : str
        Conventional file suffix (``".dpr"``; ``""`` for a folder).
    doc : str
        One-line description.
    write : callable
        ``write(card, path: Path, force: bool) -> Path``: writes the damper of the card
        atomically and returns the path written.
    """
    name: str
    suffix: str          # conventional suffix ("" for a folder)
    doc: str
    write: Callable      # write(card, path: Path, force: bool) -> Path


EXPORTERS: dict[str, Exporter] = {}
# formats that hold a passive damper only: a card with an actuator (models.actuator) is refused
NO_COMMAND_INPUT = ("dpr", "subvar", "modelica")


def register_exporter(e: Exporter) -> Exporter:
    """Register an export format.

    Parameters
    ----------
    e : Exporter
        The format; its name must be new.

    Returns
    -------
    Exporter
        ``e`` itself.

    Raises
    ------
    ValueError
        If the name is registered already.
    """
    if e.name in EXPORTERS:
        raise ValueError(f"exporter {e.name!r} registered twice")
    EXPORTERS[e.name] = e
    return e


def export(card, fmt: str, out, force: bool = False) -> Path:
    """Write ``card`` in format ``fmt`` to ``out``; returns the path written."""
    if fmt not in EXPORTERS:
        raise ExportError(f"unknown export format {fmt!r}; formats: {', '.join(EXPORTERS)}")
    if fmt in NO_COMMAND_INPUT and card.build()[0].has("actuator"):
        raise ExportError(f"{card.model}: the {fmt} format has no command input for the "
                          "actuator's force; export the card as fmu (input force_command) or "
                          "json")
    return EXPORTERS[fmt].write(card, Path(out), force)
