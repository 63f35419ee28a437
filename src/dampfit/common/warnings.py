"""The project's own warning category.

A warning dampfit itself issues (``warnings.warn(..., DampfitWarning)``) is something the user
should act on; the test suite turns it into an error (pyproject.toml,
``[tool.pytest.ini_options] filterwarnings``), so a test that means to provoke one says so with
``pytest.warns(DampfitWarning)`` and no other test can emit one unnoticed.  What a command
has to tell the user about its data goes into the run's ``warnings`` list (shown and written to
its JSON), not through this module: a warning category is for the Python API's callers.
"""
from __future__ import annotations


class DampfitWarning(UserWarning):
    """A warning issued by dampfit's own code."""
