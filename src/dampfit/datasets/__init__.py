"""dampfit's shipped data, installed as the package ``dampfit.datasets`` (see pyproject.toml):
the bench DBC, seed 002's table, the demo plan, CAN log and truth.  Read it with
:func:`path`, never through a path beside the source."""
from __future__ import annotations

import atexit
import contextlib
from importlib import resources
from pathlib import Path

_STACK = contextlib.ExitStack()
atexit.register(_STACK.close)


def path(*parts: str) -> Path:
    """A file of the shipped data as a filesystem path (extracted to a temporary file when
    the package is not installed as plain files, e.g. zipped)."""
    ref = resources.files(__name__).joinpath(*parts)
    if isinstance(ref, Path):
        return ref
    return Path(_STACK.enter_context(resources.as_file(ref)))
