"""Element laws: numpy reference definitions against the compiled kernel's evaluation."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dampfit import models
from dampfit.models import kernel as K
from dampfit.models import laws

V = np.linspace(-0.4, 0.4, 2001)
BIL = dict(c1_rebound=300e3, v_knee_rebound=0.04, c2_rebound=25e3,
           c1_compression=200e3, v_knee_compression=0.02, c2_compression=15e3)


def kernel_law(model_name, values, v):
    spec = models.get_model(model_name).compile(values)
    f = K.LAW_FUNCTIONS[spec.law_type]
    return np.array([f(vi, spec.law_params)[0] for vi in v])


def test_bilinear_values_and_knees():
    f = laws.bilinear(V, **BIL)
    assert laws.bilinear(0.0, **BIL) == 0.0
    assert laws.bilinear(0.04, **BIL) == pytest.approx(300e3 * 0.04)
    assert laws.bilinear(0.1, **BIL) == pytest.approx(300e3 * 0.04 + 25e3 * 0.06)
    assert laws.bilinear(-0.1, **BIL) == pytest.approx(-200e3 * 0.02 - 15e3 * 0.08)
    assert np.all(np.diff(f) > 0)
    np.testing.assert_allclose(kernel_law("maxwell", BIL, V), f, rtol=1e-12, atol=1e-9)


def test_smooth_bilinear_matches_kernel_and_asymptotes():
    f = laws.smooth_bilinear(V, **BIL)
    # tabulated for the kernel: interpolation error below 1e-5 of the force
    np.testing.assert_allclose(kernel_law("maxwell+smooth_bilinear", BIL, V), f, rtol=1e-5,
                               atol=1e-3)
    # slope c1 at 0, same high-speed asymptote as the bilinear law
    h = 1e-7
    assert (laws.smooth_bilinear(h, **BIL) - laws.smooth_bilinear(-h, **BIL)) / (2 * h) == \
        pytest.approx(0.5 * (300e3 + 200e3), rel=1e-3)
    assert laws.smooth_bilinear(2.0, **BIL) == pytest.approx(laws.bilinear(2.0, **BIL), rel=1e-6)


def test_power_law_matches_kernel():
    p = dict(c_rebound=40e3, n_rebound=0.6, c_compression=30e3, n_compression=0.4)
    f = laws.power_law(V, **p)
    np.testing.assert_allclose(kernel_law("maxwell+power_law", p, V), f, rtol=1e-5, atol=1e-3)
    assert laws.power_law(0.25, **p) == pytest.approx(40e3 * 0.25 ** 0.6)
    assert laws.power_law(-0.25, **p) == pytest.approx(-30e3 * 0.25 ** 0.4)


@pytest.mark.parametrize("n", [0.05, 0.2, 0.4, 0.5, 0.9, 1.0, 1.5, 3.0])
def test_power_law_table_is_spaced_for_its_exponent(n):
    """The table's points follow from the exponent (fewer for n near 1, where the law is
    nearly straight; every point is an event for the kernel), and every exponent the element
    allows stays within 1e-5 of the force between the points, at 2 mm/s to 15 m/s."""
    from dampfit.models.elements import power_law_points
    p = dict(c_rebound=40e3, n_rebound=n, c_compression=30e3, n_compression=n)
    spec = models.get_model("maxwell+power_law").compile(p)
    assert int(spec.law_params[0]) == 2 * power_law_points(n) + 1
    # midpoints between the table's points (where the chord is farthest from the curve)
    s = np.geomspace(1e-3, 20.0, power_law_points(n))
    mid = np.sqrt(s[1:] * s[:-1])
    v = np.concatenate([-mid[::-1], mid])
    v = v[(np.abs(v) > 2e-3) & (np.abs(v) < 15.0)]
    np.testing.assert_allclose(kernel_law("maxwell+power_law", p, v), laws.power_law(v, **p),
                               rtol=1e-5)


def test_table_law_matches_kernel():
    vp = np.array([-0.2, -0.05, 0.0, 0.03, 0.3])
    fp = np.array([-9e3, -5e3, 0.0, 6e3, 11e3])
    m = models.get_model("maxwell").extend(models.TableLaw(vp, fp))
    spec = m.compile()
    f = K.LAW_FUNCTIONS[spec.law_type]
    got = np.array([f(v, spec.law_params)[0] for v in V])
    np.testing.assert_allclose(got, laws.table(V, vp, fp), rtol=1e-12, atol=1e-9)
    with pytest.raises(models.ModelError, match="increasing"):
        models.TableLaw([0.0, 0.1, 0.2], [0.0, 5.0, 4.0])


def test_series_spring_and_play():
    d = np.array([-3e-3, -1e-3, -0.5e-3, 0.0, 0.5e-3, 1e-3, 3e-3])
    f = laws.series_spring(d, 10e6, 6e6, play=1e-3)
    np.testing.assert_allclose(f, [6e6 * -2e-3, 0, 0, 0, 0, 0, 10e6 * 2e-3])
    for di, fi in zip(d, f):
        assert K.spring_eval(di, 10e6, 6e6, 1e-3)[0] == pytest.approx(fi)


def test_friction_table_has_the_fewest_points_for_its_bound():
    """Every interval of the interpolated sigmoid is within 0.1 % of f_c (checked on a fine
    grid, not with the table's own error formula), and no two neighbours could be one:
    merged, any pair is beyond the bound (no point is spent that the bound does not need)."""
    u, g = laws.FRICTION_U, laws.FRICTION_G
    x = np.linspace(0.0, 250.0, 1_000_001)
    assert np.max(np.abs(np.interp(x, u, g) - x / np.sqrt(1 + x * x))) < 1e-3
    for a, c in zip(u[:-2], u[2:]):
        y = np.linspace(a, c, 20001)
        chord = np.interp(y, [a, c], [a / np.hypot(1, a), c / np.hypot(1, c)])
        assert np.max(y / np.sqrt(1 + y * y) - chord) > laws.FRICTION_TOL
    assert len(u) == 25 and u[-1] == 200.0


def test_friction_gas_thermal_position():
    assert laws.coulomb_friction(1.0, 150.0) == pytest.approx(150.0, rel=2e-5)
    assert laws.coulomb_friction(-1.0, 150.0) == pytest.approx(-150.0, rel=2e-5)
    # the piecewise-linear sigmoid: within 0.1 % of f_c of the smooth one, odd, monotone,
    # and the kernel's pieces give the same force and slope
    v = np.linspace(-0.05, 0.05, 20001)
    f = laws.coulomb_friction(v, 150.0)
    smooth = 150.0 * v / np.sqrt(v * v + 1e-6)
    assert np.max(np.abs(f - smooth)) < 0.15
    assert np.all(np.diff(f) >= 0) and np.allclose(f, -f[::-1])
    for vi in (-0.3, -2e-3, -1e-4, 0.0, 3e-4, 1e-3, 0.3):
        fk, sk, lo, hi = K.friction_piece(vi, 1, 150.0, 150.0, 1e-3, 0.0)
        assert fk == pytest.approx(float(laws.coulomb_friction(vi, 150.0)), abs=1e-9)
        assert lo <= vi <= hi
        if np.isfinite(lo) and np.isfinite(hi):  # linear on its piece
            m = 0.5 * (lo + hi)
            assert fk + sk * (m - vi) == pytest.approx(float(laws.coulomb_friction(m, 150.0)))
    assert laws.gas_spring(0.01, -500.0, 2e4) == pytest.approx(-300.0)
    assert laws.thermal_scale(313.15, 0.004, 293.15) == pytest.approx(0.92)
    assert laws.position_valve_opening(0.0, 0.04, 0.002) == 0.0
    assert laws.position_valve_opening(0.05, 0.04, 0.002) == 1.0
    assert laws.position_valve_opening(-0.04, 0.04, 0.002) == pytest.approx(0.5)
    assert K.pos_opening(0.0405, 0.04, 0.002) == pytest.approx(
        laws.position_valve_opening(0.0405, 0.04, 0.002))


@settings(max_examples=60, deadline=None)
@given(c1=st.floats(1e3, 1e7), c2=st.floats(1e2, 1e6), vk=st.floats(1e-3, 0.5),
       v=st.floats(-2.0, 2.0))
def test_bilinear_is_dissipative_and_monotone(c1, c2, vk, v):
    p = dict(c1_rebound=c1, v_knee_rebound=vk, c2_rebound=c2,
             c1_compression=c1, v_knee_compression=vk, c2_compression=c2)
    f = float(laws.bilinear(v, **p))
    assert f * v >= 0.0
    assert float(laws.bilinear(v + 1e-3, **p)) > f


def test_friction_per_direction_pieces():
    """Rebound and compression levels: each side is the symmetric sigmoid of its own level,
    the kernel's pieces agree with laws.coulomb_friction, and the force is continuous and
    monotone through v = 0."""
    v = np.linspace(-0.01, 0.01, 4001)
    f = laws.coulomb_friction(v, 200.0, 1e-3, 120.0)
    assert np.all(np.diff(f) >= 0)
    assert np.allclose(f[v > 0], laws.coulomb_friction(v[v > 0], 200.0))
    assert np.allclose(f[v < 0], laws.coulomb_friction(v[v < 0], 120.0))
    for vi in (-0.3, -2e-3, -1e-4, 0.0, 3e-4, 1e-3, 0.3):
        for dirn in (1, -1):
            fk, _sk, lo, hi = K.friction_piece(vi, dirn, 200.0, 120.0, 1e-3, 0.0)
            assert fk == pytest.approx(float(laws.coulomb_friction(vi, 200.0, 1e-3, 120.0)),
                                       abs=1e-9)
            assert lo <= vi <= hi
    # at v = 0 the piece on the compression side has the compression level's slope
    _, s_up, _, _ = K.friction_piece(0.0, 1, 200.0, 120.0, 1e-3, 0.0)
    _, s_dn, _, _ = K.friction_piece(0.0, -1, 200.0, 120.0, 1e-3, 0.0)
    assert s_up / s_dn == pytest.approx(200.0 / 120.0)


def test_regularised_friction_ramp_pieces():
    """friction_transition: linear up to v_eps, the level beyond, per direction."""
    for vi, want in ((0.002, 100.0), (0.01, 500.0), (0.05, 1000.0), (-0.01, -300.0),
                     (-0.3, -600.0)):
        fk, _sk, lo, hi = K.friction_piece(vi, 1, 1000.0, 600.0, 0.02, 1.0)
        assert fk == pytest.approx(want)
        assert fk == pytest.approx(float(laws.coulomb_friction(vi, 1000.0, 0.02, 600.0, True)))
        assert lo <= vi <= hi
    # at v = v_eps the side dirn points to
    assert K.friction_piece(0.02, 1, 1000.0, 600.0, 0.02, 1.0)[1] == 0.0
    assert K.friction_piece(0.02, -1, 1000.0, 600.0, 0.02, 1.0)[1] == pytest.approx(5e4)
