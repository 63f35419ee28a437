"""The acceptance desk: a specification (:mod:`~dampfit.acceptance.spec`: schema, loading,
the tests it needs), the verdict of one damper against it with its table and report page
(:mod:`~dampfit.acceptance.verdict`), and lots of dampers in one batch on Dask
(:mod:`~dampfit.acceptance.fleet`: ingest, fit, card and verdict per damper, the fleet table
and report).  Sits above :mod:`dampfit.fitting`.

The names below are the desk's public API (the fleet is imported from its module: it loads
Dask)."""
from __future__ import annotations

from dampfit.acceptance.spec import (Point, Spec, SpecError, StiffnessPoint, load_spec,
                                     plan_for)
from dampfit.acceptance.verdict import (Acceptance, accept, report_text,
                                        simulated_characteristics, write_report)

__all__ = [
                                     "Acceptance",
                                     "Point",
                                     "Spec",
                                     "SpecError",
                                     "StiffnessPoint",
                                     "accept",
                                     "load_spec",
                                     "plan_for",
                                     "report_text",
                                     "simulated_characteristics",
                                     "write_report",
]
