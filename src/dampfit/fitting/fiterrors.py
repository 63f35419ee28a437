"""The fitting layer's user errors (the CLI reports them in one line, exit code 2)."""
from __future__ import annotations

from dampfit.common.errors import InputError


class FitError(InputError):
    """A fit that cannot be set up or run (bad model for the data, no usable tests...)."""
