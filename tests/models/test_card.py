"""Damper cards (models/card.py): what is saved loads back and simulates the same (a Bouc-Wen
card and its quasi-static F-v table, a card with a control section at its operating points, the
JSON export), and a bad control section is refused naming its key."""
import json

import numpy as np
import pytest

from dampfit import models
from dampfit.models.card import Card, CardError, load_card
from dampfit.models.exporters import export

from tests.models.test_bouc_wen import MR, drive
from tests.models.test_control_law import LAW
from tests.models.test_exporters import card_of


def test_card_round_trip_and_quasi_static_law(tmp_path):
    card = Card.from_values("bouc_wen", MR)
    p = card.save(tmp_path / "mr.json")
    back = load_card(p)
    model, values = back.build()
    t, x = drive(1000.0, seconds=1.5)
    np.testing.assert_allclose(models.simulate(model, values, t, x),
                               models.simulate("bouc_wen", MR, t, x), rtol=1e-12)
    # the F-v table carries the yield force (1 - alpha) k / (beta + gamma) on the dashpot
    fy = (1 - 0.03) * 2e5 / 4e3  # (1 - alpha) k / (beta + gamma), gamma = beta / 3
    v = np.asarray(back.fv_table["velocity_m_per_s"])
    np.testing.assert_allclose(back.fv_table["force_rebound_n"], fy + 1500 * v, rtol=1e-9)
    np.testing.assert_allclose(back.fv_table["force_compression_n"], -fy - 1500 * v, rtol=1e-9)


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


def test_json_round_trip_reproduces_forces(tmp_path):
    card = card_of("ifsd")
    p = export(card, "json", tmp_path / "c.json")
    back = load_card(p)
    assert back.params == json.loads(json.dumps(card.params))
    assert "offset" in back.measurement and "offset" not in back.params  # kept apart
    t = np.arange(0, 6, 1e-3)
    x = 0.02 * np.sin(2 * np.pi * 0.5 * t)
    m0, v0 = card.build()
    m1, v1 = back.build()
    np.testing.assert_array_equal(models.simulate(m0, v0, t, x), models.simulate(m1, v1, t, x))
    with pytest.raises(FileExistsError):
        export(card, "json", p)
