"""The card itself as JSON (schema dampfit-card/1)."""
from __future__ import annotations

from dampfit.models.exporters.registry import Exporter, register_exporter


def write(card, path, force=False):
    """Write the card itself (``dampfit-card/1`` JSON) atomically.

    Parameters
    ----------
    card : Card
        The damper card.
    path : Path
        Output file.
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path
        The path written.
    """
    return card.save(path, force=force)


register_exporter(Exporter("json", ".json", "the damper card (dampfit-card/1)", write))
