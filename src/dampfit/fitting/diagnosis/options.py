"""How a diagnosis searches: the options of :func:`~dampfit.fitting.diagnosis.entry.diagnose`
and :class:`~dampfit.fitting.diagnosis.search.EffectSearch`, one object (given whole, or as
keywords naming its fields)."""
from __future__ import annotations

from dataclasses import dataclass

from dampfit.common.overrides import Overridable
from dampfit.fitting.diagnosis.holdout import FOLDS
from dampfit.fitting.diagnosis.rules import ACCURACY


@dataclass(frozen=True)
class DiagnoseOptions(Overridable):
    """The options of a diagnosis.

    Attributes
    ----------
    base : str
        The base model (default ``maxwell``).
    max_effects : int
        Effects accepted at most.
    folds : int
        Held-out folds (:class:`~dampfit.fitting.diagnosis.holdout.HoldOutSplitter`).
    accuracy : float
        Force accuracy of the bench (NRMSE, dimensionless): once the held-out NRMSE is below
        it no further effect is added.
    refit_top : int
        Best-scoring effects refitted per step.
    progress : bool
        Report progress on the terminal.
    time_budget : float or None
        Seconds: stop cleanly once they are spent, saying which candidates were not tried
        (the findings so far stand; the final model is the last accepted one).
    beam : bool
        Carry a second partial model from the first step whose runner-up also passes, and
        keep the better of the two held out.  Off by default: in every case measured both
        branches ended in the same model, and the second doubled the search's time (the
        ``law_shape`` case 23 -> 70 s, a triple 10 -> 17 s).
    leak_free : bool
        Start every held-out fold's fit from that fold's fit of the parent model plus the
        effect's own starts (nothing from the held-out cycles); False: from the candidate's
        fit to all cycles (the judge before issue 37, point 5).
    by_control : bool
        A campaign at two or more levels of a control input goes to
        :func:`~dampfit.fitting.diagnosis.entry.diagnose_by_control`.
    """

    base: str = "maxwell"
    max_effects: int = 3
    folds: int = FOLDS
    accuracy: float = ACCURACY
    refit_top: int = 3
    progress: bool = True
    time_budget: float | None = None
    beam: bool = False
    leak_free: bool = True
    by_control: bool = True
