"""The held-out splitter of the diagnosis (fitting.diagnosis.holdout) and pieces of the
effect search that cost no fit: folds are disjoint and cover every test once, each fold spans
the frequencies, a campaign of few tests is cut into blocks of cycles, the knee and valve
parameters a fold cannot measure are held, and the prepared campaign's subsets are what
preparing those tests alone gives."""
import numpy as np
import pytest

from dampfit.bench.campaign import Campaign, Excitation, Test
from dampfit.fitting.diagnosis import DiagnosisError, HoldOut, HoldOutSplitter, holdout_splits
from dampfit.fitting.diagnosis.toolkit import fixed_for, rejection
from dampfit.fitting.diagnosis.search import EffectSearch
from dampfit.fitting.effects import EFFECTS
from dampfit.fitting.identify import FitError, identify, prepare
from dampfit import models
import itertools


def sine_test(name, amplitude, frequency, cycles=4, rate=2000.0):
    """A sine test [m, Hz] with a force of a linear dashpot (c = 1e4 N s/m), every cycle
    evaluated."""
    n = int(round(cycles * rate / frequency))
    t = np.arange(n + 1) / rate
    w = 2 * np.pi * frequency
    x = amplitude * np.sin(w * t)
    return Test(name, t, x, 1e4 * amplitude * w * np.cos(w * t),
                nominal=Excitation(amplitude, frequency, amplitude * w),
                evaluated=(0.0, float(t[-1])))


def campaign(n):
    # frequencies deliberately out of order, amplitudes from 5 to 50 mm
    freqs = [2.0, 0.5, 1.0, 4.0, 0.25, 3.0, 1.5, 6.0, 0.75][:n]
    return Campaign([sine_test(f"T{i}", 5e-3 * (1 + i), f) for i, f in enumerate(freqs)])


@pytest.mark.parametrize("n,k", [(3, 3), (7, 3), (9, 4), (5, 2)])
def test_folds_over_tests_are_disjoint_and_cover_every_test(n, k):
    tests = campaign(n).tests
    sp = HoldOutSplitter(k)
    splits = list(sp.split(tests))
    assert len(splits) == sp.get_n_splits(tests) == min(k, n)
    held = []
    for train, test in splits:
        assert set(train).isdisjoint(test)
        assert sorted(set(train) | set(test)) == list(range(n))
        assert list(train) == sorted(train)     # training tests in campaign order
        held += list(test)
    assert sorted(held) == list(range(n))       # every test held out exactly once
    # round-robin in order of frequency: every fold holds one of the k slowest tests
    slowest = sorted(range(n), key=lambda i: tests[i].nominal.frequency)[:len(splits)]
    for _, test in splits:
        assert len(set(test) & set(slowest)) == 1
    assert sp.units(tests) == tests
    assert "whole tests held out" in sp.scheme(tests)


def test_few_tests_are_cut_into_blocks_of_cycles():
    tests = campaign(2).tests        # 4 cycles each: 2 blocks of 2 cycles... k = 3 asked
    sp = HoldOutSplitter(3)
    units = sp.units(tests)
    k = sp.get_n_splits(tests)
    assert len(units) == k * len(tests)
    splits = list(sp.split(tests))
    assert len(splits) == k
    held = []
    for i, (train, test) in enumerate(splits):
        assert set(train).isdisjoint(test)
        assert sorted(set(train) | set(test)) == list(range(len(units)))
        # the held-out units are block i of every test, later blocks for later folds
        assert [j // k for j in test] == list(range(len(tests)))
        assert all(j % k == i for j in test)
        for t, j in zip(tests, test):
            assert units[j].name.startswith(f"{t.name}[cycles ")
            a, b = units[j].evaluated
            assert t.evaluated[0] <= a < b <= t.evaluated[1]
        held += list(test)
    assert sorted(held) == list(range(len(units)))
    # the blocks of a test tile its evaluated window
    for ti, t in enumerate(tests):
        bl = units[ti * k:(ti + 1) * k]
        assert bl[0].evaluated[0] == t.evaluated[0] and bl[-1].evaluated[1] == t.evaluated[1]
        assert all(p.evaluated[1] == q.evaluated[0] for p, q in itertools.pairwise(bl))
    assert "blocks of cycles" in sp.scheme(tests)
    # the campaigns of holdout_splits are the same units
    camps, scheme = holdout_splits(Campaign(tests), 3)
    assert scheme == sp.scheme(tests)
    assert [[u.name for u in h.tests] for _, h in camps] == \
        [[units[j].name for j in te] for _, te in splits]


def test_too_little_data_to_hold_out_is_a_user_error():
    with pytest.raises(DiagnosisError, match="fewer than 2 evaluated cycles"):
        list(HoldOutSplitter(3).split([sine_test("short", 5e-3, 1.0, cycles=1)]))


def test_a_knee_beyond_the_fastest_test_is_held():
    tests = campaign(5).tests
    v_top = max(t.nominal.velocity for t in tests)
    m = models.get_model("maxwell")
    start = {"v_knee_rebound": 2 * v_top, "c2_rebound": 1e3,
             "v_knee_compression": 0.5 * v_top, "c2_compression": 2e3}
    held = HoldOutSplitter.held_knees(m, tests, start, {"k_s": 1e7})
    # the rebound knee is beyond every test: it and its slope are held; the compression
    # knee is within the speeds: free
    assert held == {"k_s": 1e7, "v_knee_rebound": 2 * v_top, "c2_rebound": 1e3}
    assert HoldOutSplitter.held_knees(m, tests, None, None) == {}


def test_valve_parameters_a_fold_cannot_see_are_held():
    tests = campaign(5).tests
    a_max = max(t.nominal.amplitude for t in tests)
    half_max = max(0.5 / t.nominal.frequency for t in tests)
    pos = models.get_model("maxwell+position_bypass")
    start = {"x_h": 1.5 * a_max, "force_ratio": 0.4}
    assert HoldOutSplitter.unseen_valves(pos, tests, start, None) == start
    # a stroke beyond x_h among the training tests: x_h is seen, nothing held
    assert HoldOutSplitter.unseen_valves(pos, tests, {"x_h": 0.5 * a_max,
                                                      "force_ratio": 0.4}, None) is None
    fsd = models.get_model("maxwell+fsd_bypass")
    start = {"t_open": 2 * half_max, "force_ratio": 0.3}
    assert HoldOutSplitter.unseen_valves(fsd, tests, start, {"k_s": 1.0}) == {**start, "k_s": 1.0}
    assert HoldOutSplitter.unseen_valves(fsd, tests, {"t_open": 0.5 * half_max,
                                                      "force_ratio": 0.3}, {"k_s": 1.0}) == \
        {"k_s": 1.0}
    # per fold: the training tests only (the fold without the longest stroke holds x_h)
    sp = HoldOutSplitter(3)
    i_big = max(range(len(tests)), key=lambda i: tests[i].nominal.amplitude)
    start = {"x_h": 0.99 * a_max, "force_ratio": 0.4}
    for train, test in sp.split(tests):
        held = sp.held_parameters(pos, tests, [tests[i] for i in train], start, None)
        assert (held is not None and held["x_h"] == start["x_h"]) == (i_big in test)


def test_prepared_subsets_are_what_preparing_those_tests_gives():
    camp = campaign(6)
    ho = HoldOut(camp, 3)
    assert ho.scheme == HoldOutSplitter(3).scheme(camp.tests)
    for train, test in ho.folds:
        for idx in (train, test):
            sub = ho.prepared.subset(idx)
            alone = prepare(Campaign([camp.tests[i] for i in idx]))
            assert [ft.name for ft in sub] == [ft.name for ft in alone]
            for a, b in zip(sub, alone):
                assert np.array_equal(a.t, b.t) and np.array_equal(a.force, b.force)
                assert np.array_equal(a.mask, b.mask) and a.weight == b.weight
            assert [t.name for t in sub.campaign.tests] == [camp.tests[i].name for i in idx]
    with pytest.raises(FitError):
        ho.prepared.subset([])
    # the diagnosis's own prepared campaign is reused when whole tests are held out
    tests = prepare(camp)
    assert HoldOut(camp, 3, prepared=tests).prepared is tests


def test_effect_search_pieces_without_a_fit():
    s = EffectSearch(campaign(3), time_budget=0.0)
    assert s.over_budget()
    assert not EffectSearch(campaign(3)).over_budget()
    m = models.get_model("maxwell+friction")
    assert fixed_for(m, {"f_c": 1.0, "nope": 2.0}, {"f_c": 3.0}) == {"f_c": 3.0}
    r = rejection(EFFECTS["friction"], "a step", 2, None, 0.2, 0.15, "measured")
    assert r["holdout_gain"] == pytest.approx(0.25) and r["params"] == {}
    assert r["text"] == "friction was tried because a step: measured"
    assert rejection(EFFECTS["friction"], "x", 1, None, 0.2, None, "y",
                     in_sample_gain=0.01)["holdout_gain"] is None


def test_identify_on_prepared_tests_is_identify_on_the_campaign():
    """The diagnosis prepares once and fits the prepared tests: the same fit as from the
    campaign (a linear dashpot, c = 1e4 N s/m, recovered)."""
    camp = campaign(3)
    a = identify(camp, "dashpot+linear", progress=False)
    b = identify(prepare(camp), "dashpot+linear", progress=False)
    assert a.values == b.values and a.metrics == b.metrics
    assert b.values["c"] == pytest.approx(1e4, rel=5e-3)  # (decimated after a low-pass)
    # prepared at other points per cycle: prepared again from its campaign
    c = identify(prepare(camp, 50), "dashpot+linear", progress=False)
    assert [ft.n for ft in c.tests] == [ft.n for ft in a.tests]
