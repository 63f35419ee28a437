"""The one base of every error that means bad input (a file, a flag, a card, a
specification): the command line prints its message as one line and exits with code 2, no
traceback (``--debug`` shows it).  Each layer subclasses it (``ModelError``, ``PlanError``,
``IngestError``, ``FitError``, ``SpecError``, ...), so a new error class is caught by the
command line without anyone listing it there."""
from __future__ import annotations


class InputError(ValueError):
    """Bad input: a file, a flag, a card or a specification that cannot be used.

    The message is one line that names the file, line, column, key or flag and says what was
    expected; the command line prints it and exits with code 2.  Raised as
    ``InputError(message)``, like any ``ValueError``.
    """
