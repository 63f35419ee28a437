"""The search's rules that decide alone, each shown deciding: the beam's choice between its two
partial models, a branch's snapshot of the state, a branch started from a step's runner-up, the
structured-residual rule that makes a step exhaustive."""
from __future__ import annotations

import math

import pytest

from dampfit.bench.ingest import ingest
from dampfit.fitting.diagnosis.search import (BEAM_GAIN, STRUCTURED_RHO, EffectSearch,
                                              second_branch_wins)

from tests.fitting import independent as ind
from tests.fitting.test_diagnose_pairs import PAIRS


def test_the_second_branch_wins_only_by_the_beam_gain_and_with_a_finding():
    assert second_branch_wins(0.02, 0.02 * (1.0 - BEAM_GAIN) * 0.99, True)
    assert not second_branch_wins(0.02, 0.02 * (1.0 - BEAM_GAIN) * 1.01, True)  # a near tie
    assert not second_branch_wins(0.02, 0.001, False)       # nothing found: the greedy stands
    assert not second_branch_wins(0.02, math.nan, True)
    # the first already within the bench's force accuracy: a gain below it is noise
    assert not second_branch_wins(0.0046, 0.0039, True, accuracy=0.005)
    assert second_branch_wins(0.0046, 0.0039, True, accuracy=0.004)


@pytest.fixture(scope="module")
def pair_campaign(tmp_path_factory):
    # a series-stiffness asymmetry and a gas spring: both pass at step 1 (held-out 11.7 ->
    # 6.6 and 9.5 %), so the beam carries both partial models
    truth, _ = PAIRS["stiffasym+gas"]
    folder = ind.write_campaign(tmp_path_factory.mktemp("pair"), truth,
                                seed=100 + list(PAIRS).index("stiffasym+gas"))
    return ingest([folder]), truth


@pytest.mark.slow
def test_the_beam_carries_the_runner_up_and_both_branches_end_in_the_same_model(pair_campaign):
    camp, truth = pair_campaign
    greedy = EffectSearch(camp, progress=False, beam=True)
    d1 = greedy.run()
    beam = [h for h in greedy.history if "beam" in h]
    assert len(beam) == 1, greedy.history
    rows = beam[0]["beam"]
    assert [r["first"] for r in rows] == ["stiffness_asymmetry", "gas_spring"]
    assert "from step 1 " in beam[0]["why"]
    # the search does not hang on its order: both branches end with the same two effects
    # and the same held-out error, and the greedy one is kept
    assert set(rows[0]["findings"]) == set(rows[1]["findings"]) == {f.effect for f in d1.findings}
    assert rows[1]["holdout_nrmse"] == pytest.approx(rows[0]["holdout_nrmse"], rel=0.01)
    assert beam[0]["kept"] == 0
    for f in d1.findings:
        for p, v in f.params.items():
            if p in truth:
                assert v["value"] == pytest.approx(truth[p], rel=0.10), (p, v["value"])
    # a snapshot is a state of its own: what the search does after it does not reach it
    snap = greedy.snapshot()
    n = len(snap.findings)
    greedy.findings.clear()
    greedy.held["x"] = 1.0
    assert len(snap.findings) == n and "x" not in snap.held


def test_a_structured_residual_makes_the_step_exhaustive():
    class Fit:
        def __init__(self, rho):
            self.metrics = {"residual_lag1_autocorrelation": rho}

    s = EffectSearch.__new__(EffectSearch)
    s.time_budget, s.accuracy, s.current_ho = None, 0.005, 0.03
    s.fit = Fit(STRUCTURED_RHO + 0.1)
    assert s.structured([{"effect": "friction", "score": 0.0}])
    assert not s.structured([])                   # nothing left to try
    s.fit = Fit(-0.4)                             # noise and quantisation only
    assert not s.structured([{"effect": "friction", "score": 0.0}])
    s.fit, s.current_ho = Fit(0.9), 0.004         # within the bench's force accuracy
    assert not s.structured([{"effect": "friction", "score": 0.0}])
