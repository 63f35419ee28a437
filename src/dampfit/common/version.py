"""The installed version of dampfit (written into cards, reports and fleet tables)."""
from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version


def tool_version() -> str:
    """Version of the installed dampfit distribution.

    Returns
    -------
    str
        The version from the package metadata, or ``"0+unknown"`` when run from a source tree
        that was never installed.
    """
    try:
        return version("dampfit")
    except PackageNotFoundError:  # running from a source tree without install
        return "0+unknown"
