"""Model behaviour against the physics the seed papers report, and numerical convergence."""
import numpy as np
import pytest

from dampfit import models
from dampfit.models import laws

from tests.helpers import nrmse, sine
import itertools

BIL = dict(c1_rebound=300e3, v_knee_rebound=0.04, c2_rebound=25e3,
           c1_compression=200e3, v_knee_compression=0.02, c2_compression=15e3)


def test_bilinear_quasi_static_reproduces_law():
    """Very slow sine with a stiff spring: the F-v points lie on the law."""
    p = {**BIL, "k_s": 1e9}
    t, x = sine(0.05, 0.2, cycles=2, points_per_cycle=4000)  # 63 mm/s peak
    force = models.simulate("maxwell", p, t, x)
    v = np.gradient(x, t)
    mid = slice(len(t) // 4, None)
    err = force[mid] - laws.bilinear(v[mid], **BIL)
    assert np.max(np.abs(err)) < 2e-3 * np.max(np.abs(force))


def test_ifsd_opens_in_long_slow_strokes_only():
    """Seed 000: 25 mm at 10 mm/s (7.85 s per half cycle) opens the by-pass; 2.5 mm at
    30 mm/s (0.26 s) does not; 2.5 mm at 10 mm/s (0.79 s) does: the threshold is a time."""
    p = {**BIL, "t_open": 0.4, "force_ratio": 0.35}

    def run(A_mm, v_mms, cycles=3):
        A = A_mm * 1e-3
        f = v_mms * 1e-3 / (2 * np.pi * A)
        t, x = sine(A, f, cycles=cycles, rate=1000.0)
        r = models.simulate("ifsd", p, t, x, states=True)
        std = models.simulate("maxwell", BIL, t, x)
        return r, std, t >= t[-1] - 1 / f, x

    for A_mm, v_mms, opens in [(25, 10, True), (2.5, 10, True), (2.5, 30, False),
                               (9.55, 30, True), (4.78, 30, True), (2.39, 30, False),
                               (1.59, 30, False)]:
        r, std, last, x = run(A_mm, v_mms)
        opened = r.fsd_opening[last].max() > 0.5
        assert opened == opens, (A_mm, v_mms)
        e_fsd = np.trapezoid(r.force[last], x[last])
        e_std = np.trapezoid(std[last], x[last])
        if opens:
            assert e_fsd < 0.99 * e_std  # the open by-pass dissipates less
            big = np.abs(std[last]) > 0.3 * np.abs(std[last]).max()
            wide = (r.fsd_opening[last] > 0.9) & big
            if wide.sum() > 20:
                ratio = np.abs(r.force[last][wide]) / np.abs(std[last][wide])
                assert np.median(ratio) < 0.5
            if A_mm == 25:  # long open phase: the force settles on force_ratio
                assert np.median(ratio) == pytest.approx(0.35, abs=0.01)
        else:
            assert nrmse(r.force[last], std[last]) < 2e-4  # discretisation only
    # the reservoir runs empty t_open after it refilled at the last reversal
    r, std, last, x = run(25, 10, cycles=2)
    t, q = r.t, r.reservoir
    refill = np.where(np.diff(q) < -0.5)[0] + 1
    full = np.where((q[:-1] < 1) & (q[1:] >= 1))[0] + 1
    gaps = [t[k] - t[refill[refill < k][-1]] for k in full if np.any(refill < k)]
    assert len(gaps) >= 3 and np.allclose(gaps, 0.4, atol=2e-3)
    # each refill happens while the piston velocity is within v_reverse of a reversal
    assert np.all(np.abs(r.piston_velocity[refill]) < 2e-3)


def test_pdyd_cuts_force_only_beyond_x_h():
    p = {**BIL, "x_h": 0.03, "force_ratio": 0.4}
    t, x = sine(0.05, 0.096, cycles=2, rate=500.0)  # 30 mm/s, 50 mm: seed 001 table
    cut = models.simulate("pdyd", p, t, x, states=True)
    std = models.simulate("maxwell", BIL, t, x)
    # away from the port by more than the Maxwell relaxation travel (c1 / k_s x 30 mm/s)
    inside = np.abs(cut.piston_displacement) < 0.03 - 0.005
    outside = np.abs(cut.piston_displacement) > 0.03 + 0.005
    settled = t > 2.0
    assert np.allclose(cut.force[inside & settled], std[inside & settled], rtol=0.02, atol=5.0)
    busy = np.abs(std) > 1000.0  # away from the stroke ends, where both forces pass zero
    ratio = cut.force[outside & settled & busy] / std[outside & settled & busy]
    assert np.all(ratio < 0.45) and np.all(ratio > 0.35)


def test_backlash_plateau():
    """Free play: zero force while the rod travels 2 x play after each reversal."""
    play = 0.3e-3
    t, x = sine(2e-3, 1.0, cycles=3, points_per_cycle=20000)
    r = models.simulate("maxwell+backlash", {**BIL, "play": play}, t, x, states=True)
    last = t >= t[-1] - 1.0
    xs, fs = x[last], r.force[last]
    zero = np.abs(fs) < 1e-6
    # contiguous zero-force runs; the rod moves about 2 * play during each
    edges = np.flatnonzero(np.diff(zero.astype(int)))
    runs = [(a + 1, b) for a, b in itertools.pairwise(edges) if zero[a + 1]]
    travel = [abs(xs[b] - xs[a]) for a, b in runs if b - a > 10]
    assert len(travel) >= 1
    assert np.allclose(travel, 2 * play, rtol=0.05)


def test_friction_and_gas_spring_static_forces():
    t, x = sine(0.04, 0.01, cycles=1, points_per_cycle=20000)  # 2.5 mm/s peak
    lin = {"c": 1e3, "k_s": 1e9}
    r = models.simulate("maxwell+linear+friction+gas_spring",
                        {**lin, "f_c": 200.0, "f_gas": -800.0, "k_gas": 1e4}, t, x)
    v = np.gradient(x, t)
    expect = 1e3 * v + laws.coulomb_friction(v, 200.0) - 800.0 + 1e4 * x
    mid = t > 5.0
    assert np.max(np.abs(r[mid] - expect[mid])) < 2.0


@pytest.mark.parametrize("v_eps", [1e-3, 3e-3, 1.7e-2, 0.06])
def test_friction_transition_velocity_quasi_static(v_eps):
    """Any transition velocity (the exact scheme walks the friction pieces in velocity, so a
    piece's end must find the next piece however v_eps rounds): on a stiff damper driven
    slowly the force is c v + f_c sat(v / v_eps), per direction."""
    t, x = sine(0.2, 0.05, cycles=2, points_per_cycle=8000)  # 63 mm/s peak
    vals = {"c": 1e3, "k_s": 1e10, "f_c_rebound": 900.0, "f_c_compression": 600.0,
            "v_eps": v_eps}
    r = models.simulate("maxwell+linear+friction_asymmetry+friction_transition", vals, t, x)
    v = np.gradient(x, t)
    expect = 1e3 * v + laws.coulomb_friction(v, 900.0, v_eps, 600.0, ramp=True)
    late = t > 5.0
    assert np.max(np.abs(r[late] - expect[late])) < 5.0


def test_friction_per_direction_levels_and_loop_work():
    """A friction damper (dry friction of 11 kN in rebound, 8 kN in compression, a stiff
    linkage, no viscous law to speak of): the force sits on +f_r and -f_c while sliding, and
    the loop work of a sine of amplitude A is (f_r + f_c) (2 A - (f_r + f_c) / k) per cycle:
    2 A (f_r + f_c) as the linkage stiffens."""
    A = 0.025
    t, x = sine(A, 1.0, cycles=3, points_per_cycle=4000)
    vals = {"f_c_rebound": 11e3, "f_c_compression": 8e3, "c1_rebound": 10.0,
            "c1_compression": 10.0, "c2_rebound": 10.0, "c2_compression": 10.0,
            "v_knee_rebound": 1.0, "v_knee_compression": 1.0}
    works = []
    for k in (5e6, 5e7, 5e8):
        f = models.simulate("maxwell+friction_asymmetry", {**vals, "k_s": k}, t, x)
        last = t >= 2.0
        w = float(np.sum(0.5 * (f[last][1:] + f[last][:-1]) * np.diff(x[last])))
        # sliding: the levels (less the tiny viscous part c v)
        v = np.gradient(x, t)
        assert np.allclose(f[last & (v > 0.12)], 11e3, rtol=2e-3, atol=0)
        assert np.allclose(f[last & (v < -0.12)], -8e3, rtol=2e-3, atol=0)
        # the elasto-plastic parallelogram: height f_r + f_c, width 2 A less the spring's
        # travel (f_r + f_c) / k while the piston sticks after each reversal
        df = 11e3 + 8e3
        assert w == pytest.approx(df * (2 * A - df / k), rel=6e-3)
        works.append(w)
    assert works[0] < works[1] < works[2]


def test_thermal_fade_with_temperature_channel():
    t, x = sine(5e-3, 1.0, cycles=4, rate=1000.0)
    cold = models.simulate("maxwell+thermal_fade", {"kappa": 0.004}, t, x, temperature=293.15)
    hot = models.simulate("maxwell+thermal_fade", {"kappa": 0.004}, t, x, temperature=313.15)
    base = models.simulate("maxwell", None, t, x)
    assert nrmse(cold, base) < 1e-9
    last = t > 2.0
    assert np.max(hot[last]) / np.max(base[last]) == pytest.approx(0.92, abs=0.01)


def test_thermal_mass_heats_with_dissipated_energy():
    t, x = sine(25e-3, 0.637, cycles=10, rate=500.0)
    r = models.simulate("maxwell+thermal_mass", {"heat_transfer": 0.0}, t, x, states=True)
    energy = np.trapezoid(r.force, x)  # total work done on the damper
    assert r.temperature[-1] - r.temperature[0] == pytest.approx(energy / 5000.0, rel=0.02)


def test_measurement_terms():
    t, x = sine(2e-3, 10.0, cycles=6, rate=5000.0)
    base = models.simulate("maxwell", None, t, x)
    off = models.simulate("maxwell+offset", {"offset": 123.0}, t, x)
    assert np.allclose(off - base, 123.0)
    mass = models.simulate("maxwell+inertia", {"mass": 12.0}, t, x)
    acc = -(2 * np.pi * 10.0) ** 2 * x
    assert np.allclose((mass - base)[5:-5], 12.0 * acc[5:-5], rtol=1e-3, atol=0.5)
    d = 2e-3
    dl = models.simulate("maxwell+channel_delay", {"delay": d}, t, x)
    assert np.allclose(dl[t > d + 0.01], np.interp(t[t > d + 0.01] - d, t, base), atol=1e-9)
    m = models.get_model("maxwell+inertia+offset")
    assert m.measurement_params.names() == ["mass", "offset"]
    assert "offset" not in m.damper_params


def test_non_uniform_time_base():
    rng = np.random.default_rng(1)
    dt = rng.uniform(0.5e-3, 1.5e-3, 6000)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    x = 2.5e-3 * np.sin(2 * np.pi * 1.91 * t)
    f = models.simulate("maxwell", None, t, x)
    tu = np.arange(0, t[-1], 1e-4)
    fu = models.simulate("maxwell", None, tu, 2.5e-3 * np.sin(2 * np.pi * 1.91 * tu))
    assert nrmse(f, np.interp(t, tu, fu)) < 2e-3


def test_composition_and_errors():
    m = models.get_model("maxwell+friction+gas_spring")
    assert m.element_names() == ["series_stiffness", "bilinear", "friction", "gas_spring"]
    assert models.get_model("maxwell+stiffness_asymmetry").params.names()[:2] == ["k_t", "k_c"]
    both = models.get_model("ifsd+position_bypass")
    assert "force_ratio" in both.params and "position_bypass_force_ratio" in both.params
    assert models.get_model("equivalent").params.names() == ["k", "c", "k_c"]
    with pytest.raises(models.ModelError, match="unknown model"):
        models.get_model("maxwel")
    with pytest.raises(models.ModelError, match="unknown model element"):
        models.get_model("maxwell+fricton")
    with pytest.raises(models.ModelError, match="already has"):
        models.get_model("maxwell+friction+friction")
    with pytest.raises(models.ModelError, match="series stiffness"):
        models.get_model("dashpot+backlash")
    with pytest.raises(models.ModelError, match="outside its physical bounds"):
        models.simulate("maxwell", {"k_s": -1.0}, [0, 1e-3], [0, 0])
    with pytest.raises(models.ModelError, match="unknown parameter"):
        models.simulate("maxwell", {"ks": 1.0}, [0, 1e-3], [0, 0])
    with pytest.raises(models.ModelError, match="increase strictly"):
        models.simulate("maxwell", None, [0, 1e-3, 1e-3], [0, 0, 0])
    with pytest.raises(models.ModelError, match="non-finite"):
        models.simulate("maxwell", None, [0, 1e-3, 2e-3], [0, np.nan, 0])


@pytest.mark.parametrize("name, param, value", [
    ("maxwell+backlash", "play", 5e-5), ("maxwell+backlash", "play", 1.13e-4),
    ("maxwell+stiffness_asymmetry", "k_t", 5e6), ("maxwell+friction", "f_c", 300.0),
    ("maxwell+friction+backlash+gas_spring", "play", 2e-4)])
def test_force_is_a_smooth_function_of_the_parameters(name, param, value):
    """The exact scheme locates every breakpoint crossing: a relative change of 1e-7 in a
    parameter moves the force by about 1e-7, never by a missed or chattering event (which
    would give the fitter a wrong Jacobian)."""
    t = np.arange(0, 2, 1e-3)
    x = 0.5e-3 * np.sin(2 * np.pi * 3 * t) + 1e-7 * np.random.default_rng(1).normal(size=len(t))
    a = models.simulate(name, {param: value}, t, x)
    b = models.simulate(name, {param: value * (1 + 1e-7)}, t, x)
    c = models.simulate(name, {param: value * (1 + 2e-7)}, t, x)
    assert nrmse(b, a) < 1e-5
    # and the change is linear in the step (no jump hidden between the points)
    np.testing.assert_allclose(c - b, b - a, atol=1e-6 * np.abs(a).max())


def test_a_vanishing_free_play_neither_stalls_nor_changes_the_force():
    """A fit passing through a play of 2.4e-10 m (the demo's yaw damper with its FSD valve, the
    fastest test as the fitter decimates it): at a reversal the deflection sat on the edge of
    the play, both sides pushing it back, and the event walk alternated between the two
    pieces with no time passing - 3.4 s for 2267 samples.  Now the step ends on its piece:
    the force is that of no play at all, at the cost of no play at all."""
    import time

    from dampfit.bench.ingest import IngestOptions, ingest
    from dampfit.bench.readers.canlog import CanOptions
    from dampfit.bench import writers
    from dampfit import datasets as dampfit_datasets
    from dampfit.fitting.identify import prepare

    camp = ingest([dampfit_datasets.path("demo/yaw-damper-full.blf")],
                  IngestOptions(can=CanOptions(dbc=str(writers.BENCH_DBC),
                                               shifts={"force": 0.002})))
    ft = next(t for t in prepare(camp) if t.name.endswith("-17"))
    vals = {"k_s": 9010440.177585302, "play": 2.350531940083608e-10,
            "c1_rebound": 259911.17342126893, "v_knee_rebound": 0.03509530138974368,
            "c2_rebound": 21764.260962691074, "c1_compression": 239975.43901340393,
            "v_knee_compression": 0.03294786064780905, "c2_compression": 19050.72468518418,
            "t_open": 0.4499253651113999, "force_ratio": 0.3798908265899658}
    m = "maxwell+fsd_bypass+backlash"
    models.simulate(m, vals, ft.t[:50], ft.x[:50], h_max=0.0018)
    t0 = time.perf_counter()
    a = models.simulate(m, vals, ft.t, ft.x, h_max=0.0018)
    el = time.perf_counter() - t0
    b = models.simulate(m, {**vals, "play": 0.0}, ft.t, ft.x, h_max=0.0018)
    assert nrmse(a, b) < 1e-3
    assert el < 0.5


def test_a_channel_delay_shifts_the_force_and_does_not_smooth_it():
    """The measurement chain's delay (simulation.delayed, cubic Hermite) on a fit's grid of 100
    samples a cycle: a force with harmonics up to the 15th, shifted by half a sample, follows
    the exact shift within 0.3 % of its peak, where linear interpolation (which averages the
    two neighbours and so damps the 10th harmonic by 5 %) is off by 2.8 %; and a fit's cost is
    smooth in the delay: its slopes either side of a sample time agree, where linear
    interpolation's jump."""
    from dampfit.models.simulation import delayed

    T = 1.0
    t = np.arange(0.0, 3.0 * T, T / 100.0)
    ks = np.arange(1, 16, 2)

    def force(tt):  # a rounded square wave: odd harmonics falling as 1/k
        return sum(np.sin(2 * np.pi * k * tt / T) / k for k in ks)

    y = force(t)
    d = 0.5 * (t[1] - t[0])
    inner = (t > 0.1) & (t < t[-1] - 0.1)
    exact = force(t - d)[inner]
    peak = np.abs(y).max()
    assert np.abs(delayed(t, y, d)[inner] - exact).max() < 3e-3 * peak
    assert np.abs(np.interp(t - d, t, y)[inner] - exact).max() > 2e-2 * peak
    target = force(t - 3.3 * (t[1] - t[0]))

    def slopes(shift, at):
        e = 1e-7 * (t[1] - t[0])
        cost = [float(np.sum((shift(at + s) - target)[inner] ** 2)) for s in (-e, 0.0, e)]
        return (cost[1] - cost[0]) / e, (cost[2] - cost[1]) / e

    at = 3.0 * (t[1] - t[0])  # a sample time: where linear interpolation's cost is kinked
    left, right = slopes(lambda dd: delayed(t, y, dd), at)
    assert right == pytest.approx(left, rel=1e-3)
    left, right = slopes(lambda dd: np.interp(t - dd, t, y), at)
    assert abs(right - left) > 0.05 * abs(left)
