"""Compatibility module: the diagnosis now lives in the package
:mod:`dampfit.fitting.diagnosis` (result, laws, residual, scoring, holdout, device, search).
Every public name of the former module is re-exported here; new code imports from the
package."""
from __future__ import annotations

from dampfit.fitting.diagnosis import *  # noqa: F401,F403
from dampfit.fitting.diagnosis import __all__ as _all
from dampfit.fitting.diagnosis.device import FRICTION_DEVICE_SHARE  # noqa: F401
from dampfit.fitting.diagnosis.laws import (DEGENERATE_KNEE, DEGENERATE_RATIO,  # noqa: F401
                                            FLAT_GROWTH, FLAT_KNEE, SHAPE_FOLLOWS_PCT)
from dampfit.fitting.diagnosis.residual import (HYSTERESIS_EFFECTS,  # noqa: F401
                                                HYSTERESIS_SHARE, PRESSURE_UNITS, SCALE_SPREAD)
from dampfit.fitting.diagnosis.scoring import MIN_SCORE  # noqa: F401
from dampfit.fitting.diagnosis.search import (COMPANION_GAIN, CONFOUND_RHO,  # noqa: F401
                                              DROP_GAIN, PARAM_EFFECT, REPLACE_TOLERANCE,
                                              START_SPREAD, UNEXPLAINED_MARGIN)

__all__ = list(_all)
