"""The compiled simulation core (models/kernel.py, through models.simulate and models.Stepper):
convergence on halving the internal step, coarse samples of a curved law, the co-simulation
step against the batch run, the scipy and pure-python references, the parameter tuple."""
import numpy as np
import pytest

from dampfit import models
from dampfit.models import kernel as K
from dampfit.models.reference import ifsd_reference, maxwell_reference

from tests.helpers import nrmse, sine
from tests.models.test_behaviour import BIL

MODELS = ["dashpot", "maxwell", "maxwell_mass", "equivalent", "ifsd", "pdyd",
          "maxwell+friction+gas_spring", "maxwell+backlash", "maxwell+stiffness_asymmetry",
          "maxwell+power_law", "maxwell+smooth_bilinear", "ifsd+thermal_fade+thermal_mass",
          "maxwell+inertia+offset+channel_delay", "maxwell+friction_asymmetry+backlash"]


@pytest.mark.parametrize("name", MODELS)
def test_halving_internal_step_changes_nothing(name):
    """Internal step halved: <= 0.1 % NRMSE, on a small fast and a large slow stroke."""
    drives = [sine(2.5e-3, 6.37, cycles=4, rate=1000.0), sine(25e-3, 0.637, cycles=2, rate=1000.0),
              sine(2.5e-3, 0.637, cycles=2, rate=1000.0)]
    if name.startswith("pdyd"):
        drives.append(sine(50e-3, 0.318, cycles=2, rate=1000.0))
    for t, x in drives:
        a = models.simulate(name, None, t, x)
        b = models.simulate(name, None, t, x, accuracy=0.5)
        assert nrmse(a, b) < 1e-3


def test_position_bypass_is_resolved_in_stroke_at_any_sampling():
    """The position by-pass through its ramp at 100 and 1000 samples per cycle, 0.1-2 Hz:
    within 0.2 % NRMSE of a reference at a fiftieth of the stroke per sub-step, halving the
    step moves it by under 0.1 %; a test that never reaches the ramp is not sub-stepped (the
    same force at any step); the cost per cycle does not grow as the test gets slower."""
    import time

    cases = [(50e-3, 0.1, 100), (50e-3, 0.318, 100), (40e-3, 1.0, 100), (45e-3, 2.0, 400),
             (45e-3, 0.637, 1000)]
    for A, f, ppc in cases:
        t, x = sine(A, f, cycles=2, points_per_cycle=ppc)
        a = models.simulate("pdyd", None, t, x)
        assert nrmse(a, models.simulate("pdyd", None, t, x, accuracy=0.5)) < 1e-3, (A, f)
        assert nrmse(a, models.simulate("pdyd", None, t, x, accuracy=0.02)) < 2e-3, (A, f)
    t, x = sine(25e-3, 0.637, cycles=2, points_per_cycle=1000)  # x_h = 40 mm: never reached
    assert np.array_equal(models.simulate("pdyd", None, t, x),
                          models.simulate("pdyd", None, t, x, accuracy=0.01))
    cost = []
    for f in (0.01, 1.0):
        t, x = sine(50e-3, f, cycles=4, points_per_cycle=200)
        models.simulate("pdyd", None, t, x)
        # the best of several runs: the machine's other work only ever adds time
        best = np.inf
        for _ in range(9):
            t0 = time.perf_counter()
            models.simulate("pdyd", None, t, x)
            best = min(best, time.perf_counter() - t0)
        cost.append(best)
    assert cost[0] < 3.0 * cost[1], cost


@pytest.mark.parametrize("name", ["maxwell+power_law", "maxwell+smooth_bilinear",
                                  "maxwell+friction+friction_transition"])
def test_coarse_samples_of_a_curved_law_change_nothing(name):
    """The exact scheme crosses every piece of a finely tabulated law (power law: 2000 points
    per side) whatever the sample step: the same sine at 50 and at 1600 samples per cycle
    gives the same force at the common samples."""
    A, f = 25e-3, 0.955
    fine_t, fine_x = sine(A, f, cycles=3, points_per_cycle=1600)
    coarse_t, coarse_x = fine_t[::32], fine_x[::32]
    fine = models.simulate(name, None, fine_t, fine_x)[::32]
    coarse = models.simulate(name, None, coarse_t, coarse_x)
    late = coarse_t > 1.0 / f
    assert nrmse(coarse[late], fine[late]) < 5e-3


@pytest.mark.parametrize("name", ["maxwell", "ifsd", "pdyd", "maxwell_mass", "dashpot",
                                  "maxwell+friction+backlash+gas_spring", "maxwell+power_law",
                                  "maxwell+friction_asymmetry+backlash"])
def test_step_equals_batch(name):
    t = np.arange(0, 6.0, 1e-3)
    x = 2.5e-3 * np.sin(2 * np.pi * 1.91 * t) + 0.02 * np.sin(2 * np.pi * 0.2 * t)
    batch = models.simulate(name, None, t, x)
    st = models.Stepper(name, x0=x[0], t0=t[0])
    co = np.array([st.force] + [st.step(xi, 1e-3) for xi in x[1:]])
    assert np.max(np.abs(co - batch)) < 1e-6 * np.max(np.abs(batch))


def test_step_rejects_bad_dt():
    st = models.Stepper("maxwell")
    with pytest.raises(models.ModelError):
        st.step(0.0, 0.0)


def test_kernel_agrees_with_scipy_reference():
    p = {**BIL, "k_s": 8e6}
    t = np.arange(0, 4.0, 1e-3)
    x = 2.5e-3 * np.sin(2 * np.pi * 1.91 * t) + 0.01 * np.sin(2 * np.pi * 0.3 * t)
    fast = models.simulate("maxwell", p, t, x)
    ref = maxwell_reference(p, t, x)
    assert nrmse(fast, ref) < 5e-4


def test_ifsd_agrees_with_pure_python_reference():
    p = {**BIL, "k_s": 8e6, "t_open": 0.4, "force_ratio": 0.35, "tau_valve": 0.03}
    t = np.arange(0, 3.0, 2e-3)
    x = 5e-3 * np.sin(2 * np.pi * 0.637 * t)
    fast = models.simulate("ifsd", p, t, x)
    ref = ifsd_reference(p, t, x, substeps=16)
    assert nrmse(fast, ref) < 5e-3


def test_kernel_parameter_tuple_has_every_slot():
    p = np.arange(K.NP, dtype=float)
    assert len(K.ptuple(p)) == K.NP


def test_the_kernel_text_changes_with_the_constants_it_compiles_in(monkeypatch):
    """numba's disk cache is keyed on kernel.py's text only; the friction table and the layout's
    indices are compiled in as constants.  Their digest is in the text (DEPENDENCY_KEY, checked
    at import): a changed table or index changes the digest, so the stale key stops the import
    until the text, and with it the cache key, is changed too."""
    from dampfit.models import layout

    assert K.dependency_key() == K.DEPENDENCY_KEY
    monkeypatch.setattr(K, "FRICTION_U", K.FRICTION_U * (1 + 1e-9))
    assert K.dependency_key() != K.DEPENDENCY_KEY
    monkeypatch.undo()
    monkeypatch.setattr(layout, "P_FC", layout.P_FC + 100)
    assert K.dependency_key() != K.DEPENDENCY_KEY


def _ifsd_run(p, t, x, fixed_step, temperature=None):
    from dampfit.models.simulation import Series, compiled

    spec = compiled(models.get_model("ifsd+thermal_fade" if temperature is not None else "ifsd"),
                    p)
    if fixed_step:  # the valve's sub-step in every interval, as before P_HSET
        spec.p[K.P_HSET] = spec.p[K.P_HINV]
    s = Series(t, x, temperature)
    force = np.empty_like(t)
    rec = np.zeros((len(t), K.NREC))
    K.simulate_kernel(s.t, s.x, s.T, s.has_t, s.U, s.has_u, spec.p, spec.law_params, force, rec,
                      True)
    return force, rec


@pytest.mark.parametrize("f, A", [(0.1, 0.04), (0.3, 0.03), (1.0, 0.01), (2.5, 0.004)])
def test_a_settled_fsd_valve_takes_no_sub_steps_and_the_force_stays(f, A):
    """Where the FSD valve is settled (its opening within FSD_SETTLED of its target, no
    reservoir running empty in the interval) the interval is solved in one piece; an interval
    holding a reversal is solved again on the valve's sub-steps, which time the reservoir's
    clock.  Against the valve's sub-step in every interval (P_HSET = P_HINV): the force within
    2e-7 of its peak, the valve opening within 1e-6, in tests where the valve opens (slow) and
    where it never does (fast).  With a temperature channel the settled interval holds the
    temperature of its end, as every model without valves does: the force then moves by less
    than that hold can move it, kappa times the temperature's change over a sample."""
    p = {**BIL, "k_s": 8e6, "t_open": 0.45, "force_ratio": 0.4, "tau_valve": 0.03}
    t = np.arange(0.0, 4.0 / f, 1.0 / (100.0 * f))
    x = A * np.sin(2 * np.pi * f * t)
    fa, ra = _ifsd_run(p, t, x, False)
    ff, rf = _ifsd_run(p, t, x, True)
    assert np.abs(fa - ff).max() < 2e-7 * np.abs(ff).max()
    assert np.abs(ra[:, K.REC_SF] - rf[:, K.REC_SF]).max() < 1e-6
    assert np.abs(ra[:, K.REC_Q] - rf[:, K.REC_Q]).max() < 1e-9
    temperature = 300.0 + 20.0 * t / t[-1]   # 20 K over the test
    q = {**p, "kappa": 0.01}
    fa, _ = _ifsd_run(q, t, x, False, temperature)
    ff, _ = _ifsd_run(q, t, x, True, temperature)
    hold = q["kappa"] * np.abs(np.diff(temperature)).max() * np.abs(ff).max()
    assert np.abs(fa - ff).max() < hold
    if f <= 0.3:  # the valve opened and closed again: a test of something
        assert rf[:, K.REC_SF].max() > 0.99 and rf[-len(t) // 8:, K.REC_SF].min() < 0.5
