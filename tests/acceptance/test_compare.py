"""Before and after (acceptance/compare.py, ``dampfit compare``) on campaigns written by the
independent simulator (tests/fitting/independent.py, not dampfit's bench): the same damper
measured twice shows no change beyond the two fits' combined uncertainty, whatever the
load-cell zero and the noise; a damper that lost damping is found to the size of the loss;
two cards compare as two campaigns do."""
import json

import numpy as np
import pytest

from dampfit.acceptance.compare import compare, read_side
from dampfit.cli.main import main
from tests.fitting import independent as ind

LOSS = 0.12   # the rebound damping lost between the two dates


@pytest.fixture(scope="module")
def dates(tmp_path_factory):
    root = tmp_path_factory.mktemp("dates")
    same1 = ind.write_campaign(root / "2026-01", {}, seed=11)
    same2 = ind.write_campaign(root / "2026-06", {}, seed=12)   # another zero, other noise
    worn = ind.write_campaign(root / "2027-01", {
        "c1_rebound": (1 - LOSS) * ind.BASE["c1_rebound"],
        "c2_rebound": (1 - LOSS) * ind.BASE["c2_rebound"]}, seed=13)
    return root, read_side(same1), read_side(same2), read_side(worn)


def test_the_same_damper_twice_shows_no_change_beyond_its_uncertainty(dates):
    _, a, b, _ = dates
    cmp = compare(a, b)
    forces = [c for c in cmp.changes if c.velocity is not None]
    assert len(forces) >= 8
    for c in cmp.changes:
        if c.quantity == "energy per cycle" or c.quantity.startswith("measured"):
            continue   # measured loops, no fit's uncertainty: tested below with a tolerance
        assert c.uncertainty_pct is not None and c.uncertainty_pct > 0
        assert abs(c.change_pct) <= 3 * c.uncertainty_pct, c
    # and with a tolerance of 2 % nothing is exceeded, the measured forces included (their
    # load-cell zeros differ: the static part is reported apart and not judged)
    assert compare(a, b, tolerance_pct=2.0).exceeded == []
    static = [c for c in cmp.changes if c.quantity.startswith("measured static")]
    assert static and all(c.verdict.startswith("not judged") for c in static)


def test_a_loss_of_damping_is_found_to_its_size(dates):
    _, a, _, worn = dates
    cmp = compare(a, worn, tolerance_pct=5.0)
    reb = [c for c in cmp.changes if c.direction == "rebound"]
    com = [c for c in cmp.changes if c.direction == "compression"]
    for c in reb:
        assert c.change_pct == pytest.approx(-100 * LOSS, abs=max(1.0, 3 * c.uncertainty_pct))
        assert c.verdict == "exceeded"
    assert all(abs(c.change_pct) < 2.0 and c.verdict == "within" for c in com)
    # the measured loops: below the Maxwell corner frequency k_s / (2 pi c1) the damper
    # dissipates less with less damping; well above it, where the series spring takes the
    # stroke, more (the loss modulus there is k_s^2 / (omega c))
    corner = ind.BASE["k_s"] / (2 * np.pi * ind.BASE["c1_rebound"])
    energies = {c.where: c for c in cmp.changes if c.quantity == "energy per cycle"}
    freq = {w: float(w.rsplit(", ", 1)[1].split()[0]) for w in energies}
    slow = [c for w, c in energies.items() if freq[w] < 0.5 * corner]
    fast = [c for w, c in energies.items() if freq[w] > 2.0 * corner]
    assert len(slow) >= 5 and all(c.change_pct < -2.0 for c in slow)
    # the measured half range (rebound and compression together) falls with the rebound
    half = [c for c in cmp.changes if c.quantity.startswith("measured force")]
    assert half and all(c.change_pct < -1.0 for c in half if c.where.split(": ")[0] in
                        {w.split(": ")[0] for w, e in energies.items() if e in slow})
    assert fast and all(c.change_pct > 0.0 for c in fast)
    assert {c.label() for c in cmp.exceeded} >= {c.label() for c in reb}


def test_the_command_exits_1_naming_where_and_compares_cards_alike(dates, tmp_path, capsys):
    root, _, _, _ = dates
    code = main(["compare", str(root / "2026-01"), str(root / "2027-01"), "--tolerance", "5",
                 "--json", str(tmp_path / "c.json"), "--report", str(tmp_path / "rep")])
    out = capsys.readouterr().out
    assert code == 1 and "exceeded: force at" in out and "rebound" in out
    doc = json.loads((tmp_path / "c.json").read_text())
    assert {"velocity_m_per_s", "before_n", "after_n", "change_pct"} <= set(doc["rows"][0])
    assert (tmp_path / "rep" / "report.html").exists()
    # the same two dates as cards: the characteristic compares the same
    for d, name in (("2026-01", "a"), ("2027-01", "b")):
        main(["fit", str(root / d), "--card", str(tmp_path / f"{name}.json"), "--quiet"])
    capsys.readouterr()
    code = main(["compare", str(tmp_path / "a.json"), str(tmp_path / "b.json"), "--tolerance",
                 "5", "--json", str(tmp_path / "cards.json")])
    cards = json.loads((tmp_path / "cards.json").read_text())
    assert code == 1
    by = {(r["velocity_m_per_s"], r["direction"]): r["change_pct"] for r in doc["rows"]}
    for r in cards["rows"]:
        assert r["change_pct"] == pytest.approx(by[(r["velocity_m_per_s"], r["direction"])],
                                                abs=0.05)
    assert main(["compare", str(tmp_path / "a.json"), str(tmp_path / "nothing")]) == 2
    # the shared reading flags read both sides: the same damper twice passes a 2 % tolerance
    assert main(["compare", str(root / "2026-01"), str(root / "2026-06"), "--tolerance", "2",
                 "--cycle-tolerance", "5", "--quiet"]) == 0


@pytest.mark.slow
def test_a_play_that_grew_is_said_with_both_sizes(tmp_path, capsys):
    """Before: 0.2 mm of free play either side; after an endurance run: 0.5 mm.  With
    --diagnose each campaign is diagnosed, both are fitted with one model, and the play is
    said before and after, to its size, its change beyond its uncertainty."""
    keep = {"small-0.5hz", "small-2hz", "small-4hz", "large-0.3hz", "speed25-1.2hz",
            "fast-8hz", "stroke-20mm"}
    tests = [s for s in ind.programme() if s.name in keep]
    a = ind.write_campaign(tmp_path / "before", {"play": 0.2e-3}, seed=41, tests=tests)
    b = ind.write_campaign(tmp_path / "after", {"play": 0.5e-3}, seed=42, tests=tests)
    assert main(["compare", str(a), str(b), "--diagnose", "--json", "-", "--quiet"]) in (0, 1)
    doc = json.loads(capsys.readouterr().out)
    dg = doc["diagnosis"]
    assert "backlash" in dg["found_before"] + dg["found_after"], dg
    assert "backlash" in dg["model"] or "play" in dg["model"] or "+backlash" in dg["model"]
    (play,) = [e for e in dg["effects"] if e["effect"] == "backlash"]
    (c,) = [c for c in play["changes"] if c["quantity"].endswith("play")]
    assert c["before"] == pytest.approx(0.2e-3, rel=0.15)
    assert c["after"] == pytest.approx(0.5e-3, rel=0.15)
    assert c["verdict"] == "significant" and c["change_pct"] > 100.0
    assert "backlash" in play["said"] and "->" in play["said"]


@pytest.mark.slow
def test_two_oil_temperatures_are_referred_to_one(tmp_path, capsys):
    """The same damper (a fade of 0.6 %/K) measured with its oil starting at 20 and at 40 degC:
    as measured it reads 12 % weaker; referred to one temperature through the fade fitted
    from each campaign's own tests (and with a stated fade alike) the characteristic does not
    move, and the note says how."""
    keep = {"small-2hz", "large-0.3hz", "speed25-1.2hz", "speed25-2.5hz", "fast-8hz",
            "stroke-20mm", "hot-run"}
    tests = [s for s in ind.programme() if s.name in keep]
    a = ind.write_campaign(tmp_path / "cold", {"kappa": 0.006}, seed=61, tests=tests,
                           temp0=293.15)
    b = ind.write_campaign(tmp_path / "warm", {"kappa": 0.006}, seed=62, tests=tests,
                           temp0=313.15)

    def rows(*flags):
        assert main(["compare", str(a), str(b), "--json", "-", "--quiet", *flags]) in (0, 1)
        doc = json.loads(capsys.readouterr().out)
        return doc, [r["change_pct"] for r in doc["rows"]]

    doc, raw = rows("--no-temperature-correction")
    assert all(c == pytest.approx(-12.0, abs=1.0) for c in raw), raw
    assert "temperature_correction" not in doc
    doc, fitted = rows()
    assert all(abs(c) < 1.0 for c in fitted), fitted
    tc = doc["temperature_correction"]
    assert tc["reference_c"] == pytest.approx(30.0, abs=2.0)
    assert all(k == pytest.approx(0.006, rel=0.15) for k in tc["kappa_per_k"].values())
    assert "fade fitted from the" in tc["before"] and "corrected from" in tc["after"]
    # the measured loops referred through each side's model: even above the Maxwell corner
    # (fast-8hz), where a weaker law dissipates more, not less
    for q in ("energy per cycle", "measured force (half the rebound-compression range)"):
        got = [c["change_pct"] for c in doc["changes"] if c["quantity"] == q]
        assert len(got) >= 6 and all(abs(e) < 1.0 for e in got), (q, got)
    doc, stated = rows("--fade", "0.6", "--reference-temperature", "20")
    assert all(abs(c) < 1.0 for c in stated), stated
    assert "the stated fade 0.6 %/K" in doc["temperature_correction"]["after"]
