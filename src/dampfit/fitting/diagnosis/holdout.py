"""Held-out data for the diagnosis: which tests (or cycles) a fit does not see, and the
held-out NRMSE of a model fitted without them.

:class:`HoldOutSplitter` splits in the style of scikit-learn's splitters (``split`` yields
(train, held-out) index arrays, ``get_n_splits`` says how many): K folds over whole tests when
the campaign has at least K tests (round-robin in order of frequency, so that every fold spans
the range), otherwise K contiguous blocks of cycles within each test (the held-out block later
in the run than the training blocks, so that drifting effects must extrapolate).  It also
carries the rules of what a fold's fit may move: a knee beyond the fastest test of the whole
campaign, and a valve threshold beyond every training test, stay where the full fit left them
(:meth:`HoldOutSplitter.held_parameters`).

:class:`HoldOut` is the splitter applied to one campaign, its units (tests or cycle blocks)
prepared once, so that every held-out refit of the search reuses them.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from dampfit import models
from dampfit.bench.campaign import Campaign, Test
from dampfit.fitting.diagnosis.document import DiagnosisError
from dampfit.fitting.identify import SEARCH_FTOL, Fitter, identify
from dampfit.fitting.prepare import Prepared, prepare
from dampfit.fitting.starts import model_ratio_name

FOLDS = 3   # held-out folds by default
START_SPREAD = 1.5  # starts whose first cost is within this of the best start's are fitted


def folds_of(tests, k: int) -> list[list[int]]:
    """K folds over the tests, round-robin in order of frequency (each fold spans the range).

    Parameters
    ----------
    tests : list of Test
        Tests with a nominal (frequency [Hz], amplitude [m]).
    k : int
        Folds asked for (at least 2, at most one per test).

    Returns
    -------
    list of list of int
        The indices of the tests in each fold.
    """
    order = sorted(range(len(tests)), key=lambda i: (tests[i].nominal.frequency,
                                                       tests[i].nominal.amplitude))
    k = max(2, min(k, len(tests)))
    return [order[i::k] for i in range(k)]


def cycle_blocks(test: Test, k: int, min_per_block: int = 2) -> list[Test]:
    """A test cut into k contiguous blocks of whole evaluated cycles, each a copy of the test
    whose evaluated window is that block (the simulation still runs from the test's start, so
    the state entering each block is right).  Used for held-out data when a campaign has too
    few tests to leave tests out: the held-out block is later in the run than the training
    blocks, so effects that drift (heating) must extrapolate, not interpolate.

    Parameters
    ----------
    test : Test
        A conditioned test with a nominal.
    k : int
        Blocks.
    min_per_block : int
        Whole cycles each block must have.

    Returns
    -------
    list of Test
        The k blocks (empty when the test has too few cycles).
    """
    f = test.nominal.frequency
    a, b = test.evaluated if test.evaluated else (float(test.t[0]), float(test.t[-1]))
    ncyc = int(round((b - a) * f))  # the window runs from reversal to reversal
    if ncyc < min_per_block * k:
        return []
    edges = [a + round(i * ncyc / k) / f for i in range(k)] + [b]
    return [dataclasses.replace(test, name=f"{test.name}[cycles {round((edges[i] - a) * f) + 1}-"
                                f"{round((edges[i + 1] - a) * f)}]",
                                evaluated=(edges[i], edges[i + 1]))
            for i in range(k)]


def rank_starts(tests, model, starts, fixed, spread: float = START_SPREAD) -> list[dict]:
    """The starts whose residual, before any fitting, is within ``spread`` of the best
    start's, best first (one simulation each, against a full fit each: a start far worse than
    another from the outset ends in its own valley or in the other's).

    Parameters
    ----------
    tests : Prepared
        The prepared campaign.
    model : DamperModel
    starts : list of dict
        Starting values (SI units).
    fixed : dict or None
        Values held.
    spread : float
        Starts whose first cost is within this factor of the best start's are kept.

    Returns
    -------
    list of dict
    """
    if len(starts) < 2:
        return list(starts)
    f = Fitter(model, tests, fixed={k: v for k, v in (fixed or {}).items() if k in model.params})
    try:
        costs = []
        for st in starts:
            r = f.residual(f.make_params(st))
            costs.append(float(r @ r))
    finally:
        f.close()
    order = sorted(range(len(starts)), key=lambda i: costs[i])
    c0 = costs[order[0]]
    return [starts[i] for i in order if costs[i] <= spread * c0]


class HoldOutSplitter:
    """Held-out splits over the tests of a campaign, in scikit-learn's style.

    Parameters
    ----------
    n_splits : int
        Folds asked for (K).  Whole tests are held out when there are at least
        ``max(3, n_splits)`` tests; otherwise each test is cut into as many blocks of cycles as
        the shortest test allows (``n_splits``, or down to 2 blocks of one cycle).
    """

    def __init__(self, n_splits: int = FOLDS):
        self.n_splits = n_splits

    # -- which scheme -------------------------------------------------------------------------
    def by_tests(self, tests: list[Test]) -> bool:
        """Whether whole tests are held out (else blocks of cycles within each test).

        Parameters
        ----------
        tests : list of Test
            The campaign's tests.
        """
        return len(tests) >= max(3, self.n_splits)

    def _blocks(self, tests: list[Test]) -> tuple[int, list[list[Test]]]:
        k = self.n_splits
        ncyc = [int(round((t.evaluated[1] - t.evaluated[0]) * t.nominal.frequency))
                if t.evaluated else 0 for t in tests if t.nominal is not None]
        k = max(2, min(k, min(ncyc) // 2 if ncyc and min(ncyc) >= 2 * k else min(ncyc or [0])))
        blocks = [cycle_blocks(t, k, min_per_block=1) for t in tests if t.nominal is not None]
        if not blocks or any(not b for b in blocks):
            raise DiagnosisError(f"{len(tests)} test(s) with fewer than 2 evaluated cycles "
                                 "each: too little data to hold any out (give more tests or "
                                 "longer tests)")
        return k, blocks

    def units(self, tests: list[Test]) -> list[Test]:
        """What is held out: the tests themselves, or their blocks of cycles (test by test,
        block by block), which :meth:`split` indexes.

        Parameters
        ----------
        tests : list of Test
            The campaign's tests.

        Returns
        -------
        list of Test

        Raises
        ------
        DiagnosisError
            When too few tests have too few cycles to hold any out.
        """
        if self.by_tests(tests):
            return list(tests)
        return [b for bl in self._blocks(tests)[1] for b in bl]

    def get_n_splits(self, tests: list[Test] | None = None) -> int:
        """The number of (train, held-out) splits :meth:`split` yields for ``tests`` (without
        them: the folds asked for).

        Parameters
        ----------
        tests : list of Test, optional
            The campaign's tests.
        """
        if tests is None:
            return self.n_splits
        if self.by_tests(tests):
            return max(2, min(self.n_splits, len(tests)))
        return self._blocks(tests)[0]

    def split(self, tests: list[Test]):
        """Yield (train_idx, test_idx), index arrays into :meth:`units` of ``tests``: the
        training units in campaign order, the held-out ones in fold order.

        Parameters
        ----------
        tests : list of Test
            The campaign's tests.

        Yields
        ------
        train_idx, test_idx : numpy.ndarray of int
            Disjoint; over all splits the held-out indices cover every unit once.
        """
        if self.by_tests(tests):
            for fold in folds_of(tests, self.n_splits):
                held = set(fold)
                yield (np.array([i for i in range(len(tests)) if i not in held], dtype=int),
                       np.array(fold, dtype=int))
            return
        k, blocks = self._blocks(tests)
        for i in range(k):
            yield (np.array([t * k + j for t in range(len(blocks)) for j in range(k) if j != i],
                            dtype=int),
                   np.array([t * k + i for t in range(len(blocks))], dtype=int))

    def scheme(self, tests: list[Test]) -> str:
        """A sentence saying what is held out (the JSON's ``holdout``).

        Parameters
        ----------
        tests : list of Test
            The campaign's tests.
        """
        if self.by_tests(tests):
            return f"{self.n_splits}-fold over the {len(tests)} tests (whole tests held out)"
        k, _ = self._blocks(tests)
        return (f"{k} contiguous blocks of cycles within each of the {len(tests)} test(s) "
                "(too few tests to hold whole tests out)")

    # -- what a fold may move -------------------------------------------------------------
    @staticmethod
    def held_knees(model, tests: list[Test], start: dict | None,
                   fixed: dict | None) -> dict:
        """``fixed`` plus a knee beyond the fastest test of the whole campaign, with the slope
        above it: neither is measured, and a fold without the fastest test would bring the
        knee down into the speeds it then has to predict, with any slope; held where the full
        fit (``start``) left them.

        Parameters
        ----------
        model : str or DamperModel
        tests : list of Test
            The whole campaign's tests (peak velocities [m/s] from their nominals).
        start, fixed : dict or None
            The full fit's values and the values already held (SI units).

        Returns
        -------
        dict
        """
        fixed = dict(fixed or {})
        if not start:
            return fixed
        v_top = max((t.nominal.velocity for t in tests if t.nominal is not None), default=0.0)
        m = models.get_model(model)
        for side in ("rebound", "compression"):
            vk, c2 = f"v_knee_{side}", f"c2_{side}"
            if vk in start and c2 in start and vk in m.params and start[vk] > v_top:
                fixed.setdefault(vk, start[vk])
                fixed.setdefault(c2, start[c2])
        return fixed

    @staticmethod
    def unseen_valves(model, train: list[Test], start: dict | None,
                      fixed: dict | None) -> dict | None:
        """``fixed`` plus the valve parameters that the training tests of a fold cannot see,
        held where the full fit left them: a position by-pass whose x_h [m] lies beyond every
        training stroke, an FSD by-pass whose t_open [s] is longer than every training half
        cycle (the fold without the one test that opens the valve would move them anywhere:
        x_h ran to 1 m and the held-out 45 mm stroke was predicted at 16.5 %).

        Parameters
        ----------
        model : str or DamperModel
        train : list of Test
            The fold's training tests (or blocks).
        start, fixed : dict or None
            The full fit's values and the values already held.

        Returns
        -------
        dict or None
            None when nothing is held.
        """
        if not start:
            return fixed
        out = dict(fixed or {})
        m = models.get_model(model)
        tests = [t for t in train if t.nominal is not None]
        if not tests:
            return fixed
        if "x_h" in start and "x_h" in m.params and \
                max(t.nominal.amplitude for t in tests) < start["x_h"]:
            out.setdefault("x_h", start["x_h"])
            r = model_ratio_name(m, "position_bypass")
            if r in start:
                out.setdefault(r, start[r])
        if "t_open" in start and "t_open" in m.params and \
                max(0.5 / t.nominal.frequency for t in tests) < start["t_open"]:
            out.setdefault("t_open", start["t_open"])
            r = model_ratio_name(m, "fsd_bypass")
            if r in start:
                out.setdefault(r, start[r])
        return out or None

    def held_parameters(self, model, tests: list[Test], train: list[Test],
                        start: dict | None, fixed: dict | None) -> dict | None:
        """What a fold's fit holds: ``fixed``, the unmeasured knees
        (:meth:`held_knees`, over the whole campaign's ``tests``) and the valve parameters its
        ``train`` tests cannot see (:meth:`unseen_valves`); None when nothing.

        Parameters
        ----------
        model : DamperModel
            The model the fold fits.
        tests : list of Test
            The whole campaign's tests.
        train : list of Test
            The fold's training tests.
        start : dict or None
            The fit's starting values (SI).
        fixed : dict or None
            Parameters already held (SI).
        """
        fx = self.held_knees(model, tests, start, fixed) or None
        return self.unseen_valves(model, train, start, fx)


class HoldOut:
    """The held-out splits of one campaign, its units prepared once.

    Parameters
    ----------
    campaign : Campaign
        The campaign diagnosed.
    k : int
        Folds asked for (see :class:`HoldOutSplitter`).
    prepared : Prepared, optional
        ``campaign`` already prepared (reused when whole tests are held out).

    Raises
    ------
    DiagnosisError
        When too little data to hold any out.
    """

    def __init__(self, campaign: Campaign, k: int = FOLDS, prepared: Prepared | None = None):
        self.campaign = campaign
        self.splitter = HoldOutSplitter(k)
        tests = campaign.tests
        self.scheme = self.splitter.scheme(tests)
        self.units = self.splitter.units(tests)
        self.folds = list(self.splitter.split(tests))
        self._prepared = prepared if (prepared is not None and prepared.campaign is campaign
                                      and self.splitter.by_tests(tests)) else None

    @property
    def prepared(self) -> Prepared:
        """The units prepared for a fit (once, on first use)."""
        if self._prepared is None:
            self._prepared = prepare(self.campaign if self.splitter.by_tests(self.campaign.tests)
                                     else Campaign(self.units))
        return self._prepared

    def fold_fits(self, model, starts_of, fixed: dict | None = None,
                  spread: float = START_SPREAD,
                  unseen: dict | None = None,
                  keep: int = 1) -> tuple[float, dict[str, float], list]:
        """Like :meth:`nrmse`, each fold started from its own list of starts: the leak-free
        judge (every start made from that fold's training cycles only).  Several starts are
        ranked by their first cost on the fold's training cycles; the best ``keep`` of those
        within ``spread`` of the best are fitted and the cheapest fit kept.

        Parameters
        ----------
        model : str or DamperModel
        starts_of : callable
            ``starts_of(i, train_tests) -> list`` of start dicts (SI) or None (read off the
            training cycles by :func:`identify`) for fold i.
        fixed : dict, optional
            Values held in every fold's fit.
        spread : float
            Starts whose first cost is within this factor of the best start's are fitted.
        keep : int
            At most this many of them (the best first).
        unseen : dict, optional
            Where a valve that no training test of a fold can see is held
            (:meth:`HoldOutSplitter.unseen_valves`; the model's fit to all cycles): the one
            value a fold takes from beyond its training cycles, since nothing in them
            measures it.  None: from the fold's start.

        Returns
        -------
        nrmse : float
        per_test : dict
        fits : list of FitResult
            Each fold's fit (a child model's folds start from these).
        """
        per = {}
        fits = []
        tests = self.campaign.tests
        m = models.get_model(model)
        for i, (train_idx, test_idx) in enumerate(self.folds):
            train = self.prepared.subset(train_idx)
            starts = list(starts_of(i, train.campaign.tests)) or [None]
            dicts = [st for st in starts if st is not None]
            if len(dicts) > 1:
                try:
                    dicts = rank_starts(train, m, dicts, fixed, spread)[:keep]
                except models.ModelError:
                    dicts = dicts[:keep]
            starts = dicts + [None] * (None in starts)
            best = None
            for st in starts:
                held = self.splitter.held_knees(m, tests, st, fixed) or None
                held = self.splitter.unseen_valves(m, train.campaign.tests,
                                                   unseen if unseen is not None else st, held)
                try:
                    res = identify(train, m, start=st, fixed=held, progress=False,
                                   ftol=SEARCH_FTOL, knee_restart=True)
                except models.ModelError:
                    continue
                if best is None or res.metrics["cost"] < best.metrics["cost"]:
                    best = res
            if best is None:
                raise models.ModelError(f"{m.name}: no start of held-out fold {i + 1} could "
                                        "be fitted")
            fits.append(best)
            hts = self.prepared.subset(test_idx)
            with Fitter(best.model, hts, h_max=best.h_max) as f:
                _, parts, _ = f.residual_parts(best.values)
            for ft, p in zip(hts, parts):
                per[ft.name] = float(np.sqrt(np.mean(p ** 2)) / ft.rms)
        return float(np.sqrt(np.mean([v ** 2 for v in per.values()]))), per, fits

    def nrmse(self, model, start: dict | None,
              fixed: dict | None = None) -> tuple[float, dict[str, float]]:
        """Fit on all folds but one, predict the held-out tests (their own offset profiled).

        Parameters
        ----------
        model : str or DamperModel
        start : dict, callable or None
            Starting values (the full fit's), by parameter name; or a function of a fold's
            training tests that makes them (from those cycles only); None: read off each
            fold's training cycles by :func:`identify`.
        fixed : dict, optional
            Values held in every fold's fit.

        Returns
        -------
        nrmse : float
            The RMS over held-out tests of their NRMSE (dimensionless).
        per_test : dict
            The held-out NRMSE of every test (or block), by name.
        """
        per = {}
        tests = self.campaign.tests
        for train_idx, test_idx in self.folds:
            train = self.prepared.subset(train_idx)
            # a start made from the fold's own training cycles (nothing held out in it)
            st = start(train.campaign.tests) if callable(start) else start
            held = self.splitter.held_parameters(model, tests, train.campaign.tests, st,
                                                 fixed)
            res = identify(train, model, start=st, fixed=held, progress=False,
                           ftol=SEARCH_FTOL, knee_restart=True)
            hts = self.prepared.subset(test_idx)
            with Fitter(res.model, hts, h_max=res.h_max) as f:
                _, parts, _ = f.residual_parts(res.values)
            for ft, p in zip(hts, parts):
                per[ft.name] = float(np.sqrt(np.mean(p ** 2)) / ft.rms)
        return float(np.sqrt(np.mean([v ** 2 for v in per.values()]))), per


def holdout_splits(camp: Campaign, k: int = FOLDS) -> tuple[list[tuple[Campaign, Campaign]], str]:
    """(train, held-out) campaigns of :class:`HoldOutSplitter`, and a sentence saying which.

    Parameters
    ----------
    camp : Campaign
    k : int
        Folds asked for.

    Returns
    -------
    splits : list of (Campaign, Campaign)
    scheme : str
    """
    sp = HoldOutSplitter(k)
    units = sp.units(camp.tests)
    out = [(Campaign([units[i] for i in tr]), Campaign([units[i] for i in te]))
           for tr, te in sp.split(camp.tests)]
    return out, sp.scheme(camp.tests)


def holdout_nrmse(camp, model, start: dict | None, k: int = FOLDS,
                  fixed: dict | None = None) -> tuple[float, dict[str, float]]:
    """The held-out NRMSE of ``model`` on ``camp`` (see :meth:`HoldOut.nrmse`).

    Parameters
    ----------
    camp : Campaign or HoldOut
        The campaign (split and prepared here), or its splits prepared once.
    model : str or DamperModel
    start : dict or None
        Starting values (the full fit's).
    k : int
        Folds (when ``camp`` is a campaign).
    fixed : dict, optional
        Values held in every fold.

    Returns
    -------
    nrmse : float
    per_test : dict
    """
    ho = camp if isinstance(camp, HoldOut) else HoldOut(camp, k)
    return ho.nrmse(model, start, fixed)
