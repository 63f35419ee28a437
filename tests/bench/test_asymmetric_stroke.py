"""Strokes whose rising and falling halves differ in duration (a crank, a shaking table) are
steady tests at the default tolerances, and said; a change of frequency between two tests
still cuts them apart without a spurious one-cycle test between."""
import re

import numpy as np
import pytest

from dampfit.bench.condition import ConditionOptions
from dampfit.bench.ingest import ingest
from tests.helpers import REAL_DATA

FS = 500.0


def crank(t, amplitude, frequency, rising_share):
    """x = -A cos(theta): theta runs 0 -> pi (rising) in rising_share of the period and
    pi -> 2 pi (falling) in the rest."""
    ph = (t * frequency) % 1.0
    r = rising_share
    theta = np.where(ph < r, np.pi * ph / r, np.pi + np.pi * (ph - r) / (1 - r))
    return -amplitude * np.cos(theta)


def _write(path, t, x, c=20e3, seed=0):
    rng = np.random.default_rng(seed)
    v = np.gradient(x, t)
    F = c * v + 40.0 + rng.normal(0, 2.0, len(t))
    xm = x + rng.normal(0, 1e-6, len(t))
    np.savetxt(path, np.column_stack([t, xm * 1e3, F]), delimiter=",",
               header="time [s],displacement [mm],force [N]", comments="", fmt="%.9g")


@pytest.mark.parametrize("share", [0.44, 0.40, 0.56])
def test_a_crank_s_stroke_is_one_steady_test_and_said(tmp_path, share):
    t = np.arange(0, 12.0, 1 / FS)
    _write(tmp_path / "crank.csv", t, crank(t, 0.010, 1.0, share))
    camp = ingest([tmp_path / "crank.csv"])
    assert len(camp.tests) == 1
    test = camp.tests[0]
    assert test.nominal.frequency == pytest.approx(1.0, rel=0.01)
    assert test.nominal.amplitude == pytest.approx(0.010, rel=0.01)
    assert test.meta["cycles"] >= 9
    said = [q for q in test.quality if "rises in" in q]
    assert len(said) == 1
    m = re.search(r"rises in ([\d.]+) s and falls in ([\d.]+) s \((\d+) % apart", said[0])
    assert float(m.group(1)) == pytest.approx(share, abs=3 / FS)
    assert float(m.group(2)) == pytest.approx(1 - share, abs=3 / FS)
    assert int(m.group(3)) == pytest.approx(100 * abs(1 - 2 * share) / 0.5, abs=1.5)


def test_a_sine_is_not_said_to_be_a_crank(tmp_path):
    t = np.arange(0, 12.0, 1 / FS)
    _write(tmp_path / "sine.csv", t, 0.010 * np.sin(2 * np.pi * t))
    (test,) = ingest([tmp_path / "sine.csv"]).tests
    assert not [q for q in test.quality if "rises in" in q]


@pytest.mark.parametrize("f2", [1.25, 1.6])
def test_two_tests_of_other_frequencies_stay_two(tmp_path, f2):
    """A 1 Hz test followed at once (at a reversal) by one at f2, the same amplitude: two
    tests, each with all but its edge cycles, nothing in between."""
    t1 = np.arange(0, 6.0, 1 / FS)
    x1 = -0.01 * np.cos(2 * np.pi * t1)
    t2 = np.arange(1 / FS, 6.0, 1 / FS)
    x2 = -0.01 * np.cos(2 * np.pi * f2 * t2)
    t = np.concatenate([t1, 6.0 + t2])
    _write(tmp_path / "two.csv", t, np.concatenate([x1, x2]))
    camp = ingest([tmp_path / "two.csv"], None)
    assert [round(x.nominal.frequency, 2) for x in camp.tests] == [1.0, f2]
    assert all(x.meta["cycles"] >= 4 for x in camp.tests)


def test_labcontrol_reads_whole_at_the_default_tolerances():
    folder = REAL_DATA / "labcontrol-mr"
    if not folder.is_dir():
        pytest.skip("../shared/real-data/labcontrol-mr is absent")
    files = sorted(folder.glob("mr_*.csv"))
    camp = ingest([folder])
    assert {t.source for t in camp.tests} == {str(f) for f in files}
    crank_like = [t for t in camp.tests if any("rises in" in q for q in t.quality)]
    assert len(crank_like) >= len(files) // 2
    # the tolerance still applies to each direction: at 2 % most tests are refused
    strict = ingest([folder], _opts(tolerance=0.02))
    assert len({t.source for t in strict.tests}) < len(files)


def _opts(**kw):
    from dampfit.bench.ingest import IngestOptions

    return IngestOptions(condition=ConditionOptions(**kw))
