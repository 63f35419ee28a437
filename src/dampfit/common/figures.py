"""Matplotlib for the reports, loaded only when a picture is drawn (headless backend)."""
from __future__ import annotations

import io


def pyplot():
    """Import matplotlib.pyplot with the non-interactive Agg backend.

    Returns
    -------
    module
        ``matplotlib.pyplot``, its backend set to ``"Agg"`` (no display needed).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def png(fig) -> bytes:
    """Render a figure as PNG bytes at 100 dpi and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; it is closed afterwards.

    Returns
    -------
    bytes
        The PNG image.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    pyplot().close(fig)
    return buf.getvalue()
