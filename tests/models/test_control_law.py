"""Parameters as functions of a control input (models.control) and the card's control
section: evaluation, round trip, and the errors a bad section gives."""

import pytest

from dampfit.models.card import Card
from dampfit.models.control import ControlLaw, ParamLaw, parse_input
from dampfit.models.params import ModelError

LAW = ControlLaw("current", {"f_c": ParamLaw("polynomial", [80.0, 900.0, -150.0],
                                             [1.0, 5.0, 2.0]),
                             "c0": ParamLaw("table", points=[0.0, 1.0, 2.0],
                                            values=[1500.0, 4000.0, 6500.0])},
                 range=(0.0, 2.0))


def test_laws_evaluate_as_written():
    assert LAW.laws["f_c"](1.5) == pytest.approx(80 + 900 * 1.5 - 150 * 2.25)
    assert LAW.laws["c0"](0.5) == pytest.approx(2750.0)       # linear between the points
    assert LAW.laws["c0"](3.0) == pytest.approx(6500.0)       # held at the end, not extrapolated
    assert LAW.values_at(1.0, {"c0": 1.0, "other": 2.0}) == {"c0": 4000.0, "f_c": 830.0,
                                                             "other": 2.0}
    assert LAW.outside(2.5) and not LAW.outside(2.0)
    assert parse_input("500mA") == (0.5, "current") and parse_input("0.87 V") == (0.87, "voltage")


def test_bad_law_objects():
    with pytest.raises(ModelError, match="strictly ascending"):
        ParamLaw("table", points=[1.0, 0.0], values=[1.0, 2.0])


def test_exports_say_they_hold_one_operating_point(tmp_path):
    from dampfit.models.exporters import export

    card = Card.from_values("bingham", LAW.values_at(1.0), control=LAW,
                            provenance={"control_reference": {"value": 1.0, "unit": "A"}})
    text = export(card, "dpr", tmp_path / "mr.dpr").read_text()
    assert "CONTROL INPUT: the card's parameters follow the current (f_c, c0)" in text
    assert "one operating point at 1 A" in text
