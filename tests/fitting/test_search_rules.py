"""The search's rules, each shown deciding: every pure rule of
:mod:`dampfit.fitting.diagnosis.rules` on both sides of its threshold, the beam's choice between
its two partial models, a branch's snapshot of the state, a branch started from a step's
runner-up, the structured-residual rule that makes a step exhaustive, and the thresholds' table
as the docs print it."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from dampfit.bench.ingest import ingest
from dampfit.fitting.diagnosis import rules as R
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


# -- every rule of dampfit.fitting.diagnosis.rules, shown deciding both ways -----------------
def test_an_effect_is_accepted_by_its_held_out_gain_and_only_if_it_fits_no_worse():
    g = R.MIN_HOLDOUT_GAIN
    assert R.accepted(0.10 * (1 - g) * 0.99, 0.10, 0.05, 0.06)
    assert not R.accepted(0.10 * (1 - g) * 1.01, 0.10, 0.05, 0.06)     # gains too little
    # predicts better but fits worse in-sample: the gain came from its starts
    assert not R.accepted(0.05, 0.10, 0.06 * R.IN_SAMPLE_KEEP * 1.01, 0.06)
    assert not R.accepted(0.05, 0.10, 0.06, 0.06)
    # a replacement that passes, or a corroborated cause, needs no further gain here
    assert R.accepted(0.10, 0.10, 0.07, 0.06, replacing=True)
    assert R.accepted(0.10, 0.10, 0.07, 0.06, corroborated_=True)


def test_the_search_stops_within_the_force_accuracy():
    assert R.within_accuracy(0.0049, 0.005) and not R.within_accuracy(0.0051, 0.005)


def test_structured_needs_an_autocorrelated_residual_an_effect_left_and_an_error_to_take():
    assert R.structured(R.STRUCTURED_RHO + 0.01, True, 0.03)
    assert not R.structured(R.STRUCTURED_RHO - 0.01, True, 0.03)
    assert not R.structured(0.9, False, 0.03)
    assert not R.structured(0.9, True, 0.004, accuracy=0.005)


def test_who_is_screened_before_a_full_refit():
    assert R.needs_screen(True, "gas_spring", ["k_gas"], False)
    assert not R.needs_screen(False, "gas_spring", ["k_gas"], False)
    assert R.needs_screen(False, "gas_spring", ["k_gas"], True)      # exhaustive: all ...
    assert not R.needs_screen(False, "friction", ["f_c"], True)      # ... but a friction
    assert not R.needs_screen(False, "fsd_bypass", ["t_open"], True)  # ... and a valve
    assert R.screen_passes(R.SCREEN_GAIN) and not R.screen_passes(R.SCREEN_GAIN * 0.99)


def _scores(*pairs):
    return [{"effect": e, "score": s} for e, s in pairs]


def test_the_refitted_effects_a_clear_leader_alone_and_every_one_when_exhaustive():
    yes = lambda name: True   # noqa: E731
    sc = _scores(("friction", 0.6), ("inertia", 0.3), ("gas_spring", 0.01))
    assert [s["effect"] for s in R.refitted(sc, yes, False, 3)] == ["friction", "inertia"]
    lead = _scores(("friction", 0.6), ("inertia", 0.6 / R.LEADER_RATIO * 0.99))
    assert [s["effect"] for s in R.refitted(lead, yes, False, 3)] == ["friction"]
    assert len(R.refitted(sc, yes, False, 1)) == 1                     # refit_top
    # a screen that fails leaves an effect out, and the runner-up takes its place
    assert [s["effect"] for s in R.refitted(sc, lambda n: n != "friction", False, 3)] == \
        ["inertia"]
    ex = _scores(("friction", 0.6), ("law_shape", 0.5), ("gas_spring", 0.0))
    assert [s["effect"] for s in R.refitted(ex, yes, True, 3)] == ["friction", "gas_spring"]
    assert [s["effect"] for s in R.refitted(ex, yes, True, 3, named={"law_shape"})] == \
        ["friction", "law_shape", "gas_spring"]


def test_who_is_judged_on_held_out_tests():
    g = R.IN_SAMPLE_GAIN
    assert R.judge_or_not(0, False, {}, g, False) == "judge"
    assert R.judge_or_not(0, False, {}, g * 0.99, False) == "short"
    assert R.judge_or_not(R.JUDGED, False, {}, 0.5, False) == "rank"
    assert R.judge_or_not(R.JUDGED, False, {}, 0.5, True) == "judge"     # exhaustive
    named = {"reason": "x"}
    assert R.judge_or_not(R.JUDGED, True, named, 0.5, False) == "judge"  # named: always
    assert R.judge_or_not(0, True, named, g * 0.99, False) == "named_short"
    # a replacement or a corroborated cause is judged whatever it gains in-sample
    assert R.judge_or_not(0, True, {"replaces": "the step"}, 0.0, False) == "judge"
    assert R.judge_or_not(0, True, {"corroborate": ("kappa", 1.0)}, -0.1, False) == "judge"


def test_a_corroborated_cause_needs_its_channel_s_value_and_a_real_gain():
    assert R.corroborated(0.099, 0.10, 1.5, 1.0)
    assert not R.corroborated(0.0995, 0.10, 1.5, 1.0)                  # under 1 %
    assert not R.corroborated(0.099, 0.10, R.CORROBORATE_FACTOR * 1.01, 1.0)
    assert not R.corroborated(0.099, 0.10, 1.0 / R.CORROBORATE_FACTOR / 1.01, 1.0)
    assert not R.corroborated(0.099, 0.10, None, 1.0)
    assert not R.corroborated(0.099, 0.10, 1.0, 0.0)


def test_a_replacement_must_match_the_step_and_gain_over_the_law_without_it():
    t, g = R.REPLACE_TOLERANCE, R.REPLACE_GAIN
    assert R.replacement_passes(0.10 * (1 + t) * 0.99, 0.10, 0.2)
    assert not R.replacement_passes(0.10 * (1 + t) * 1.01, 0.10, 0.2)  # predicts worse
    assert not R.replacement_passes(0.10, 0.10, 0.10 / (1 - g) * 0.99)  # gains too little
    assert R.replacement_passes(0.10, 0.10, 0.10 / (1 - g) * 1.01)
    assert not R.replacement_passes(0.10, 0.10, None)


def test_a_replacement_paired_with_the_winner():
    # the pair within tolerance of the winner, better than the replacement alone, and the
    # replacement alone gaining over the law without the step
    assert R.pair_passes(0.05, 0.05, 0.08, 0.10)
    assert not R.pair_passes(0.05 * (1 + R.REPLACE_TOLERANCE) * 1.01 / 1.0, 0.05, 0.08, 0.10)
    assert not R.pair_passes(0.05, 0.05, 0.049, 0.10)                  # alone is better
    assert not R.pair_passes(0.05, 0.05, 0.095, 0.10)                  # alone gains 5 %
    assert not R.pair_passes(0.05, 0.05, 0.08, None)


def test_the_companion_play_is_kept_by_half_the_gain():
    assert R.companion_kept(0.10 * (1 - R.COMPANION_GAIN), 0.10)
    assert not R.companion_kept(0.10 * (1 - R.COMPANION_GAIN) * 1.01, 0.10)


def test_alternatives_are_the_close_ones_held_out_and_in_sample():
    alts = R.alternatives("friction", 0.30, [("backlash", 0.30 * R.ALTERNATIVE_SHARE * 1.01),
                                             ("inertia", 0.30 * R.ALTERNATIVE_SHARE * 0.99),
                                             ("friction", 0.29)],
                          [("gas_spring", 0.02 * R.ALTERNATIVE_IN_SAMPLE * 0.99),
                           ("thermal_fade", 0.02 * R.ALTERNATIVE_IN_SAMPLE * 1.01)], 0.02)
    assert alts == ["backlash", "gas_spring"]


def test_confounded_parameters():
    assert R.confounded(-R.CONFOUND_RHO) and not R.confounded(R.CONFOUND_RHO * 0.99)


def test_a_beam_branch_starts_from_an_unnamed_runner_up_that_passes():
    assert R.branch_candidate(0.08, 0.10, 0.05, 0.06, named=False)
    assert not R.branch_candidate(0.08, 0.10, 0.05, 0.06, named=True)
    assert not R.branch_candidate(0.095, 0.10, 0.05, 0.06, named=False)


def test_a_stand_in_is_dropped_and_a_clearly_needed_effect_is_not_checked():
    d = R.DROP_GAIN
    assert R.stood_in(0.10, 0.10 * (1 - d) * 1.01)       # removal costs under DROP_GAIN
    assert not R.stood_in(0.10, 0.10 * (1 - d) * 0.99)
    assert R.clearly_needed(0.05 * (1 + R.DROP_IN_SAMPLE) * 1.01, 0.05)
    assert not R.clearly_needed(0.05 * (1 + R.DROP_IN_SAMPLE) * 0.99, 0.05)
    assert not R.clearly_needed(0.004, 0.001, accuracy=0.005)   # within the force accuracy


def test_a_fit_replaces_the_best_only_when_cheaper():
    assert R.cheaper(1.0, None) and R.cheaper(0.999, 1.0)
    assert not R.cheaper(1.0, 1.0) and not R.cheaper(1.0 - 1e-12, 1.0)


def test_what_a_final_error_says():
    m = R.UNEXPLAINED_MARGIN
    # every test met, the unseen ones missed: the test programme
    assert R.unexplained_kind(2 * m, 0.5 * m / R.PROGRAMME_RATIO * 2, 0.0) == "programme"
    assert R.unexplained_kind(2 * m, 0.9 * m, 0.0) == "structure"       # both large
    assert R.unexplained_kind(0.9 * m, 1.1 * m, 0.95) == "structure"    # a smooth residual
    assert R.unexplained_kind(0.9 * m, 1.1 * m, 0.5) is None
    assert R.unexplained_kind(0.02, 0.01, 0.99) is None


def test_another_family_is_chosen_by_more_than_its_gain():
    assert R.family_chosen(0.10 * (1 - R.FAMILY_GAIN) * 0.99, 0.10)
    assert not R.family_chosen(0.10 * (1 - R.FAMILY_GAIN), 0.10)
    assert not R.family_chosen(math.nan, 0.10)


def test_the_thresholds_table_is_the_one_in_the_docs():
    names = [t.name for t in R.THRESHOLDS]
    assert len(names) == len(set(names))
    for t in R.THRESHOLDS:      # every threshold is the module constant of its name
        assert getattr(R, t.name) == t.value, t.name
        assert t.rule and t.why and t.unit
    docs = (Path(__file__).resolve().parents[2] / "docs" / "diagnosis.md").read_text()
    assert R.table() in docs, "docs/diagnosis.md: run python -m dampfit.fitting.diagnosis.thresholds"
