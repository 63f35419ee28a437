"""The long-record paths give the numbers the line-by-line paths give: the one-call parse of
a clean file, the bounded minimiser (against scipy's), the gradient on one time base (against
np.gradient), the local medians (against np.median window by window); and a long file that
is not clean still goes line by line and says where."""
import numpy as np
import pytest

from dampfit.bench.condition import _local_medians, gradient_of
from dampfit.bench.dsp import fminbound
from dampfit.bench.readers import csvtext as C
from dampfit.bench.readers.columns import Options
from dampfit.bench.record import IngestError


def _long_csv(path, n=40_000, bad=None, sep=",", dec="."):
    t = np.arange(n) / 1000.0
    x = 25.0 * np.sin(2 * np.pi * 0.5 * t)
    f = 5000.0 * np.cos(2 * np.pi * 0.5 * t)
    rows = [f"{a:.3f}{sep}{b:.5f}{sep}{c:.2f}".replace(".", dec) if dec != "." else
            f"{a:.3f}{sep}{b:.5f}{sep}{c:.2f}" for a, b, c in zip(t, x, f)]
    if bad:
        for k, v in bad.items():
            rows[k] = v
    path.write_text("operator: x\ntime [s]" + sep + "Weg [mm]" + sep + "Kraft [kN]\n"
                    + "\n".join(rows) + "\n\n")
    return path


def _line_by_line(path):
    """read_text as it was before the fast path: every block found line by line."""
    raw = path.read_bytes()
    blocks = C.find_blocks(raw, "utf-8", *C.sniff(raw.decode().splitlines(), str(path)),
                           str(path))
    sep, dec = C.sniff(raw.decode().splitlines(), str(path))
    return [C._record(b, raw, sep, dec, "utf-8", str(path), Options()) for b in blocks]


@pytest.mark.parametrize("sep,dec", [(",", "."), (";", ","), ("\t", ".")])
def test_clean_long_file_reads_as_line_by_line(tmp_path, sep, dec):
    f = _long_csv(tmp_path / "a.csv", sep=sep, dec=dec)
    assert f.stat().st_size > 400_000
    raw = f.read_bytes()
    assert C._one_clean_block(raw, "utf-8", sep, dec, str(f)) is not None  # the fast path
    fast, = C.read_text(f)
    slow, = _line_by_line(f)
    for ch in ("displacement", "force"):
        assert np.array_equal(fast.channels[ch], slow.channels[ch])
    assert np.array_equal(fast.t, slow.t)
    assert fast.notes == slow.notes and fast.quality == slow.quality
    assert fast.units == slow.units == {"time": "s", "displacement": "mm", "force": "kn"}


def test_long_file_that_is_not_clean_goes_line_by_line(tmp_path):
    # a bad cell deep in the file: named by line and column, as in a short file
    f = _long_csv(tmp_path / "b.csv", bad={30_000: "30.000,1.2x3,5.0"})
    assert C._one_clean_block(f.read_bytes(), "utf-8", ",", ".", str(f)) is None
    with pytest.raises(IngestError, match=r"b.csv, line 30003, column 2 \('Weg \[mm\]'\): "
                       r"'1.2x3' is not a number"):
        C.read_text(f)
    # a dropout (empty cells): cut there, as line by line
    g = _long_csv(tmp_path / "c.csv", bad={20_000: "20.000,,"})
    rec, = C.read_text(g)
    assert rec.cuts == [20_000] and any("lines 20003" in q or "line 20003" in q
                                        for q in rec.quality)
    # a second block (a header in the middle): two records
    h = _long_csv(tmp_path / "d.csv", bad={25_000: "time [s],Weg [mm],Kraft [kN]"})
    assert [r.source.rsplit("#", 1)[1] for r in C.read_text(h)] == ["block1", "block2"]


def test_fminbound_is_scipys_bounded_brent():
    from scipy.optimize import minimize_scalar

    rng = np.random.default_rng(3)
    for _ in range(20):
        a, b, c = rng.uniform(-2, 2, 3)
        f = (lambda a, b, c: lambda x: (x - a) ** 2 * (1 + 0.3 * np.sin(5 * x + b)) + c)(  # noqa: B023
            a, b, c)  # (bound by the outer lambda)
        lo, hi = sorted(rng.uniform(-3, 3, 2))
        ref = minimize_scalar(f, bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-9}).x
        assert fminbound(f, lo, hi, xatol=1e-9) == ref


def test_gradient_on_one_time_base_is_np_gradient():
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.9e-3, 1.1e-3, 5001))
    g = gradient_of(t)
    for y in (np.sin(t * 7), rng.normal(size=t.size)):
        assert np.array_equal(g(y), np.gradient(y, t, edge_order=2))
    tu = np.arange(100) * 0.5  # uniform: numpy's own path
    assert np.array_equal(gradient_of(tu)(np.cos(tu)), np.gradient(np.cos(tu), tu, edge_order=2))


def test_local_medians_are_np_median_window_by_window():
    rng = np.random.default_rng(2)
    for n in (1, 2, 5, 7, 8, 50):
        amp = rng.uniform(size=n)
        want = [np.median(amp[max(0, k - 3):k + 4]) for k in range(n)]
        assert np.array_equal(_local_medians(amp), want)


def test_noise_sigma_is_np_medians_of_the_second_difference():
    """The noise estimate partitions one scratch array in place: np.median's numbers, to the
    last bit, on odd and even lengths, quantised, constant and non-finite signals."""
    import math

    from dampfit.bench.condition import noise_sigma

    def numpy_medians(x):
        d2 = np.diff(x, 2)
        return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6.0))

    rng = np.random.default_rng(4)
    for i in range(400):
        n = int(rng.integers(5, 4000))
        x = np.sin(np.linspace(0, rng.uniform(1, 50), n)) + rng.normal(0, rng.uniform(0, .1), n)
        if i % 5 == 0:
            x = np.round(x, 2)
        if i % 7 == 0:
            x[:] = 1.0
        assert noise_sigma(x) == numpy_medians(x)
    x = np.ones(10)
    x[3] = np.nan
    assert math.isnan(noise_sigma(x))
