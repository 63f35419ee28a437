"""Parameters as functions of a control input (models.control) and the card's control
section: evaluation, round trip, and the errors a bad section gives."""
import json

import numpy as np
import pytest

from dampfit import models
from dampfit.models.card import Card, CardError, load_card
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


def test_card_round_trip_and_operating_points(tmp_path):
    card = Card.from_values("bingham", LAW.values_at(1.0), control=LAW)
    path = card.save(tmp_path / "mr.json")
    back = load_card(path)
    assert back.control == json.loads(json.dumps(LAW.to_dict()))
    m, v = back.build(control="1.5A")
    assert v["f_c"] == pytest.approx(LAW.laws["f_c"](1.5)) and v["c0"] == pytest.approx(5250.0)
    _, v2 = back.build(control=0.5)
    assert v2["c0"] == pytest.approx(2750.0)
    # the force at 20 mm/s of a long stroke follows the law: f_c(I) + c0(I) v
    t = np.arange(0, 3, 1e-3)
    x = 0.02 * np.sin(2 * np.pi * t / 3 * 1.0)
    F = models.simulate(m, v, t, x)
    k = np.argmin(np.abs(np.gradient(x, t) - 0.02) + (t > 1.5))
    assert F[k] == pytest.approx(v["f_c"] + v["c0"] * 0.02, rel=2e-3)
    with pytest.raises(CardError, match="the card's input is a current"):
        back.build(control="2V")
    plain = Card.from_values("bingham", {"f_c": 100.0, "c0": 2000.0}, characterise=False)
    with pytest.raises(CardError, match="no control section"):
        plain.build(control="1A")


@pytest.mark.parametrize("section,message", [
    ({"input": "flux", "params": {}}, "expected current or voltage"),
    ({"input": "current", "unit": "mA", "params": {"f_c": {"kind": "table", "points": [0],
                                                             "values": [1]}}}, "SI"),
    ({"input": "current", "params": {"f_c": {"kind": "spline"}}}, "control.params.f_c"),
    ({"input": "current", "params": {"f_c": {"kind": "polynomial",
                                             "coefficients": [1, 2, 3, 4]}}}, "order <= 2"),
    ({"input": "current", "params": {"k_s": {"kind": "polynomial", "coefficients": [1e6]}}},
     "control.params.k_s: not a parameter of bingham"),
])
def test_bad_control_sections_are_refused_with_their_key(tmp_path, section, message):
    card = Card.from_values("bingham", {"f_c": 100.0, "c0": 2000.0}, characterise=False)
    doc = card.to_dict()
    doc["control"] = section
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(CardError, match=message):
        load_card(p)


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
