"""Options objects given whole or as keywords (common/overrides.py): the keywords win, a
misspelt one is refused with the fields named, and every options class of the library follows
the rule."""
import numpy as np
import pytest

from dampfit import models
from dampfit.common.overrides import overridden
from dampfit.fitting.diagnosis import DiagnoseOptions
from dampfit.fitting.fitoptions import FitOptions
from dampfit.models.simulation import SimulationOptions
from dampfit.vehicle.nonlinear import Continuation


@pytest.mark.parametrize("cls", [DiagnoseOptions, FitOptions, SimulationOptions, Continuation])
def test_keywords_win_over_the_object_and_a_misspelt_one_is_refused(cls):
    first = next(iter(cls.__dataclass_fields__))
    base = cls()
    assert overridden(cls, None, None) == base
    with pytest.raises(TypeError, match="unexpected option 'no_such_option'.*" + first):
        cls.of(no_such_option=1)


def test_the_overrides_change_only_what_they_name():
    o = FitOptions.of(FitOptions(points_per_cycle=50, progress=False), offsets="shared")
    assert (o.points_per_cycle, o.progress, o.offsets) == (50, False, "shared")


def test_simulate_takes_its_options_whole_or_as_keywords():
    t = np.linspace(0.0, 1.0, 1001)
    x = 0.01 * np.sin(2 * np.pi * 2 * t)
    a = models.simulate("maxwell", None, t, x, accuracy=0.5)
    b = models.simulate("maxwell", None, t, x, SimulationOptions(accuracy=0.5))
    np.testing.assert_array_equal(a, b)
    with pytest.raises(TypeError, match="temprature"):
        models.simulate("maxwell", None, t, x, temprature=300.0)
