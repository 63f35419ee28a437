"""Acceptance of one damper against a specification (acceptance/spec.py): spec errors, measured
and simulated points, the card's fitted range, the plan a spec asks for, the exit codes of
`dampfit accept`."""
import json

import pytest

from dampfit import acceptance as A
from dampfit.bench.ingest import ingest
from dampfit.models.card import Card

from tests.acceptance.lot import STIFF
from tests.helpers import run_cli


def test_spec_errors_name_the_file_and_key(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("[[point]]\nvelocity_mms = 30\nrebound = 4\n")
    with pytest.raises(A.SpecError, match=r"\[\[point\]\] 1: unknown key 'rebound'"):
        A.load_spec(p)
    p.write_text("[[point]]\nvelocity_mms = -3\nrebound_kn = 4\n")
    with pytest.raises(A.SpecError, match="velocity_mms = -3"):
        A.load_spec(p)


def test_accept_one_damper_and_a_point_outside_the_tests(lot, tmp_path):
    root, truth, spec = lot
    camp = ingest([root / "lot" / "D0001"])
    card = Card.from_values("maxwell", truth["D0001"], characterise=False)
    s = A.load_spec(spec)
    wide = A.Spec(s.name, (*s.points, A.Point(0.45, None, 14000.0, 14000.0, 15.0, 300.0)),
                  s.stiffness, s.card_limits, s.temperature, s.temperature_band)
    doc = A.accept(camp, wide, card)
    assert doc.verdict == "pass", A.report_text(doc)
    src = {(p["velocity_mms"], p["direction"]): p["source"] for p in doc.points}
    assert src[(450.0, "rebound")] == "simulated" and src[(60.0, "rebound")] == "measured"
    assert any("simulated" in n for n in doc.notes)
    assert not any(p.get("extrapolated") for p in doc.points)  # the card has no plan
    # a card that says what it was identified from: 450 mm/s is beyond it, and said so
    plan = [{"test": f"t{v}", "velocity_mms": v} for v in (10.0, 60.0, 200.0)]
    card2 = Card.from_values("maxwell", truth["D0001"], characterise=False,
                             provenance={"plan": plan})
    assert card2.fitted_speed_range() == (0.01, 0.2)
    doc2 = A.accept(camp, wide, card2)
    ext = {(p["velocity_mms"], p["direction"]) for p in doc2.points if p.get("extrapolated")}
    assert ext == {(450.0, "rebound"), (450.0, "compression")}
    assert any("450 mm/s: outside the tests the card was identified from (10 to 200 mm/s)" in n
               for n in doc2.notes)
    assert "simulated, extrapolated" in A.report_text(doc2)
    # without a card that point is untested, and fails: never silently
    doc = A.accept(camp, wide, None)
    assert doc.verdict == "fail"
    assert {p["source"] for p in doc.points if p["velocity_mms"] == 450.0} == {"untested"}


def test_accept_command_exit_codes(lot, tmp_path):
    root, _truth, spec = lot
    run = ["accept", "--spec", str(spec), "--json", "-"]
    ok = run_cli([*run, str(root / "lot" / "D0001")])
    assert ok.returncode == 0, ok.stderr
    bad = run_cli([*run, str(root / "lot" / STIFF), "--report", str(tmp_path / "r")])
    assert bad.returncode == 1
    doc = json.loads(bad.stdout)
    failed = {(p["velocity_mms"], p["direction"]) for p in doc["points"] if not p["pass"]}
    # 30 % too stiff in rebound: every rebound point fails, no compression point does
    assert failed == {(10.0, "rebound"), (60.0, "rebound"), (200.0, "rebound")}
    assert (tmp_path / "r" / "fv_band.png").exists()


def test_plan_for_a_spec(lot):
    _, _, spec = lot
    plan = A.plan_for(A.load_spec(spec))
    got = sorted((round(t.cycle.amplitude * 1e3, 3), round(t.cycle.velocity * 1e3, 3))
                 for t in plan.tests)
    assert got == [(1.0, 37.699), (25.0, 10.0), (25.0, 60.0), (25.0, 200.0)]
