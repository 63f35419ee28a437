"""How a fit runs: the options of :func:`~dampfit.fitting.identify.identify` and
:func:`~dampfit.fitting.bycontrol.fit_by_control`, one object (given whole, or as keywords
naming its fields)."""
from __future__ import annotations

from dataclasses import dataclass

from dampfit.common.overrides import Overridable

FTOL = 1e-8          # a local fit ends when an iteration gains less than this share of the cost
SEARCH_FTOL = 1e-6   # ... in the diagnosis's search, where many models are fitted


@dataclass(frozen=True)
class FitOptions(Overridable):
    """The options of a fit.

    Attributes
    ----------
    points_per_cycle : int
        Samples per cycle the tests are decimated to.
    offsets : {"per_test", "shared", "none"}
        Load-cell offsets [N]: profiled per test, one shared, or none.
    start : dict or None
        Starting values by parameter name (SI units).
    fixed : dict or None
        Values held fixed by parameter name (SI units).
    progress : bool
        Report progress on the terminal.
    threads : int or None
        Worker threads simulating the tests (default
        :func:`~dampfit.fitting.identify.default_threads`).
    ftol : float
        A local fit ends when an iteration lowers the cost by less than this share of it
        (:data:`FTOL`, scipy's default; the diagnosis's search fits :data:`SEARCH_FTOL`).
    knee_restart : bool
        Without ``start``, and for a model with a knee and no valve: fit again from the
        data's starting values with every knee three times lower, and keep that fit when its
        cost is lower by ``KNEE_RESTART_GAIN`` (the diagnosis's base fits and cold folds; a
        second local fit, often a longer one).
    """

    points_per_cycle: int = 100
    offsets: str = "per_test"
    start: dict | None = None
    fixed: dict | None = None
    progress: bool = True
    threads: int | None = None
    ftol: float = FTOL
    knee_restart: bool = False
