r"""The tests of a campaign prepared for a fit: decimated, their evaluated cycles masked and
weighted.

A test enters the objective of :func:`dampfit.fitting.identify.identify` through its
evaluated (steady) samples only, each test scaled by :math:`1 / (\mathrm{RMS}_i \sqrt{n_i})`
so that every test weighs the same.  Preparing a campaign (an anti-alias low-pass and a
decimation of every channel) is done once: :class:`Prepared` keeps which campaign test each
prepared test came from, so that held-out folds take subsets of it instead of preparing
their tests again.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dampfit.bench.campaign import Campaign, Test
from dampfit.bench.condition import resample_for_fit
from dampfit.fitting.fiterrors import FitError

# points per cycle of a prepared test (a long run or a stroke with corners: see prepare)
POINTS_PER_CYCLE = 100
# a run of more than this many cycles carries its information many times over: half the
# points per cycle (never fewer than LONG_RUN_MIN_POINTS)
LONG_RUN_CYCLES = 20
LONG_RUN_MIN_POINTS = 50
# a stroke with corners (constant-velocity triangles reverse in a few ms) is prepared with
# this many times the points, or the decimation's low-pass rounds the reversals off
NON_SINE_FACTOR = 4
# a test needs at least this many evaluated samples to be fitted
MIN_SAMPLES = 10


@dataclass
class FitTest:
    """One prepared test.

    Attributes
    ----------
    name, source : str
        The test's name and the file it came from.
    t, x, force : numpy.ndarray
        Time [s], displacement [m] and force [N] of the whole decimated record.
    temperature : numpy.ndarray or None
        Temperature [K] of the record, when measured.
    mask : numpy.ndarray of bool
        The evaluated samples.
    rms : float
        Force RMS on the evaluated samples [N].
    weight : float
        :math:`1 / (\\mathrm{RMS} \\sqrt{n})` [1/N].
    frequency, amplitude, velocity : float
        Nominal frequency [Hz], amplitude [m] and peak velocity [m/s].
    test : dampfit.bench.campaign.Test
        The conditioned (decimated) test.
    lab_filter : scipy.sparse matrix or None
        The lab's preprocessing on this grid (:meth:`dampfit.common.labfilter.LabFilter.matrix`):
        the simulated force goes through it before it is compared, as the measured force
        went through the lab's filter.  None: the file was exported unfiltered.
    """

    name: str
    source: str
    t: np.ndarray
    x: np.ndarray
    force: np.ndarray
    temperature: np.ndarray | None
    mask: np.ndarray          # evaluated samples
    rms: float                # force RMS on the evaluated samples
    weight: float             # 1 / (rms sqrt(n))
    frequency: float
    amplitude: float
    velocity: float
    test: Test                # the conditioned (decimated) test
    lab_filter: object = None  # the lab's preprocessing on this grid (sparse), or None

    @property
    def n(self) -> int:
        """Number of evaluated samples."""
        return int(self.mask.sum())

    def dxdt(self) -> np.ndarray:
        """dx/dt over the whole record [m/s]: the conditioned velocity channel where the test
        has one, else the gradient of the displacement."""
        v = self.test.channels.get("velocity")
        return np.gradient(self.x, self.t) if v is None else v


class Prepared(list):
    """The prepared tests of a campaign (a list of :class:`FitTest`), with where each came
    from, so that a subset of the campaign's tests is taken without preparing them again.

    Parameters
    ----------
    tests : list of FitTest
        The prepared tests, in campaign order.
    campaign : dampfit.bench.campaign.Campaign
        The campaign they were prepared from.
    index : list of int
        For every prepared test, the index of its test in ``campaign.tests`` (a test without
        a nominal or with too few evaluated samples is not prepared).
    points_per_cycle : int
        The points per cycle they were prepared at.
    """

    def __init__(self, tests: list[FitTest], campaign: Campaign, index: list[int],
                 points_per_cycle: int = POINTS_PER_CYCLE):
        super().__init__(tests)
        self.campaign = campaign
        self.index = list(index)
        self.points_per_cycle = points_per_cycle

    def subset(self, idx) -> Prepared:
        """The prepared tests of the campaign's tests ``idx`` (indices into
        ``campaign.tests``), in the order of ``idx``; exactly what preparing a campaign of
        those tests gives.

        Parameters
        ----------
        idx : sequence of int
            Indices into ``self.campaign.tests``.

        Returns
        -------
        Prepared
            Over ``Campaign([campaign.tests[i] for i in idx])``.

        Raises
        ------
        FitError
            When none of them has evaluated cycles to fit.
        """
        idx = list(idx)
        where = {c: j for j, c in enumerate(self.index)}
        sub = Campaign([self.campaign.tests[i] for i in idx])
        tests, index = [], []
        for k, i in enumerate(idx):
            if i in where:
                tests.append(self[where[i]])
                index.append(k)
        if not tests:
            raise FitError("no test with evaluated cycles to fit")
        return Prepared(tests, sub, index, self.points_per_cycle)


def prepare_test(test: Test, points_per_cycle: int = POINTS_PER_CYCLE) -> FitTest | None:
    """One test decimated for the fit and its evaluated samples masked.

    Parameters
    ----------
    test : dampfit.bench.campaign.Test
        A conditioned test.
    points_per_cycle : int
        Samples per cycle after decimation (halved for a long run, four times for a stroke
        with corners).

    Returns
    -------
    FitTest or None
        None when the test has no nominal, fewer than ``MIN_SAMPLES`` evaluated samples or
        no force.
    """
    if test.nominal is None:
        return None
    ncyc = int(test.meta.get("cycles") or 0)
    ppc = points_per_cycle if ncyc <= LONG_RUN_CYCLES else max(LONG_RUN_MIN_POINTS,
                                                               points_per_cycle // 2)
    if test.meta.get("non_sine"):
        ppc *= NON_SINE_FACTOR
    d = resample_for_fit(test, ppc)
    a, b = d.evaluated if d.evaluated else (d.t[0], d.t[-1])
    mask = (d.t >= a - 1e-9) & (d.t <= b + 1e-9)
    fe = d.force[mask]
    rms = float(np.sqrt(np.mean(fe ** 2)))
    if mask.sum() < MIN_SAMPLES or rms <= 0:
        return None
    return FitTest(d.name, d.source, d.t, d.x, d.force, d.temperature, mask, rms,
                   1.0 / (rms * math.sqrt(mask.sum())), d.nominal.frequency,
                   d.nominal.amplitude, d.nominal.velocity, d, lab_matrix(d))


def lab_matrix(test: Test):
    """The lab's preprocessing of a test's file as a sparse matrix on the test's (decimated)
    grid, or None when the lab exported it unfiltered (``test.meta["lab_filter"]``, set by
    ingestion from a test matrix's ``preprocessing`` column).

    Parameters
    ----------
    test : dampfit.bench.campaign.Test
        A conditioned test (as decimated for the fit).

    Returns
    -------
    scipy.sparse.csr_matrix or None
    """
    lf = test.meta.get("lab_filter")
    if not lf:
        return None
    from dampfit.common.labfilter import LabFilter

    f = LabFilter.parse(lf["text"])
    return f.matrix(test.t, float(lf["fs_hz"])) if f.active else None


def prepare(campaign: Campaign, points_per_cycle: int = POINTS_PER_CYCLE) -> Prepared:
    """Every test of ``campaign`` prepared for a fit (see :func:`prepare_test`).

    Parameters
    ----------
    campaign : dampfit.bench.campaign.Campaign
        The conditioned campaign.
    points_per_cycle : int
        Samples per cycle after decimation.

    Returns
    -------
    Prepared
        The prepared tests (a list of :class:`FitTest`).

    Raises
    ------
    FitError
        When no test has evaluated cycles to fit.
    """
    out, index = [], []
    for i, test in enumerate(campaign.tests):
        ft = prepare_test(test, points_per_cycle)
        if ft is not None:
            out.append(ft)
            index.append(i)
    if not out:
        raise FitError("no test with evaluated cycles to fit")
    return Prepared(out, campaign, index, points_per_cycle)


def as_prepared(data, points_per_cycle: int = POINTS_PER_CYCLE) -> Prepared:
    """``data`` prepared: a :class:`Prepared` at ``points_per_cycle`` as it is, a campaign
    (or a :class:`Prepared` at other points per cycle: its campaign) prepared now.

    Parameters
    ----------
    data : Campaign or Prepared
        What to fit.
    points_per_cycle : int
        Samples per cycle after decimation.

    Returns
    -------
    Prepared
    """
    if isinstance(data, Prepared):
        if data.points_per_cycle == points_per_cycle:
            return data
        return prepare(data.campaign, points_per_cycle)
    return prepare(data, points_per_cycle)
