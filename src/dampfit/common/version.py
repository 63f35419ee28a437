"""The installed version of dampfit (written into cards, reports and fleet tables)."""
from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version


def tool_version() -> str:
    """The version of the installed distribution, ``0+unknown`` when run from a tree that
    was never installed."""
    try:
        return version("dampfit")
    except PackageNotFoundError:  # running from a source tree without install
        return "0+unknown"
