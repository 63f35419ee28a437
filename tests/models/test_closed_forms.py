"""Simulated steady states against closed forms (linear elements)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dampfit import models
from dampfit.models import frequency as Fq

from tests.helpers import sine

FREQS = [0.5, 1.0, 2.0, 4.0, 6.0, 10.0]


@pytest.mark.parametrize("f", FREQS)
def test_linear_maxwell_steady_state_equals_closed_form(f):
    k_s, c = 8e6, 250e3  # corner frequency k_s / (2 pi c) = 5.1 Hz
    m = models.get_model("maxwell+linear")
    A = 2e-3
    t, x = sine(A, f, cycles=8, points_per_cycle=500)
    force = models.simulate(m, {"k_s": k_s, "c": c}, t, x)
    keep = t >= t[-1] - 2 / f - 1e-12
    h = Fq.first_harmonic(t[keep], x[keep], force[keep], f)
    ks = Fq.maxwell_kstar(2 * np.pi * f, k_s, c)
    assert h.force_amplitude / A == pytest.approx(abs(ks), rel=5e-3)
    assert h.loss_angle == pytest.approx(np.angle(ks), rel=5e-3)
    # energy per cycle: loop integral = pi A^2 K''
    assert h.energy_per_cycle == pytest.approx(np.pi * A * A * ks.imag, rel=5e-3)
    assert h.energy_per_cycle > 0
    # C_e = c / (1 + (w tau)^2)
    tau = c / k_s
    assert h.c_e == pytest.approx(c / (1 + (2 * np.pi * f * tau) ** 2), rel=5e-3)


def test_closed_form_energy_identity():
    w = 2 * np.pi * np.array(FREQS)
    ks = Fq.maxwell_kstar(w, 8e6, 250e3)
    # K'' = w Ce and the loop work of the closed form phasor equals pi A^2 K''
    A = 1e-3
    for wi, k in zip(w, ks):
        tt = np.linspace(0, 2 * np.pi / wi, 20001)
        x = A * np.sin(wi * tt)
        F = np.real(k * A * np.exp(1j * (wi * tt - np.pi / 2)))
        assert np.trapezoid(F, x) == pytest.approx(np.pi * A * A * k.imag, rel=1e-6)


@pytest.mark.parametrize("f", [0.5, 1.0, 2.0, 4.0, 10.0])
def test_equivalent_closed_form_equals_first_harmonic(f):
    k, k_c, c = 25e6, 4e6, 110e3  # seed 002's optimised values
    ke, ce = Fq.equivalent_ke_ce(2 * np.pi * f, k, k_c, c)
    h = Fq.simulated_kstar("equivalent", {"k": k, "k_c": k_c, "c": c}, [f], 2e-3)[0]
    assert h.k_e == pytest.approx(ke, rel=5e-3)
    assert h.c_e == pytest.approx(ce, rel=5e-3)
    assert ce > 0


def test_mass_maxwell_closed_form():
    k_s, c, m_int = 10e6, 60e3, 25.0
    model = models.get_model("maxwell_mass+linear")
    for f in [2.0, 20.0, 60.0]:
        h = Fq.simulated_kstar(model, {"k_s": k_s, "c": c, "m_int": m_int}, [f], 1e-4,
                               points_per_cycle=800)[0]
        ks = Fq.mass_maxwell_kstar(2 * np.pi * f, k_s, c, m_int)
        assert h.k_storage == pytest.approx(ks.real, rel=5e-3, abs=1e-3 * abs(ks))
        assert h.k_loss == pytest.approx(ks.imag, rel=5e-3)


def test_paper_sign_form_generates_energy():
    """Seed 002 writes k(y - y1) + k_c y1 + c y1' = 0: its periodic solution has K'' < 0."""
    k, k_c, c = 25e6, 4e6, 110e3
    w = 2 * np.pi * np.array([0.5, 4.0, 10.0])
    kstar_paper, _ke_printed, _ce_printed = Fq.equivalent_paper_form(w, k, k_c, c)
    assert np.all(kstar_paper.imag < 0)          # loop work pi A^2 K'' < 0
    assert np.all(Fq.equivalent_kstar(w, k, k_c, c).imag > 0)
    # the printed Ce (eq. 10) is negative whenever k < 2 k_c
    _, _, ce_small_k = Fq.equivalent_paper_form(w, 6e6, 4e6, 110e3)
    assert np.all(ce_small_k < 0)


def test_paper_sign_form_in_time_domain():
    """Integrating the paper's ODE: for k < k_c it settles to a loop with negative work, for
    k > k_c it diverges (positive eigenvalue (k - k_c)/c); the correct form is dissipative."""
    c, f, A = 110e3, 2.0, 2e-3
    w = 2 * np.pi * f

    # 4 cycles: the transients decay at (k_c - k)/c = 18 /s (paper form) and (k + k_c)/c =
    # 55 /s (the correct one), e^-27 or less by the last cycle; 20 cycles gave the same signs
    def loop_work(k, k_c, paper, cycles=4):
        def rhs(t, y):
            x = A * np.sin(w * t)
            if paper:   # k(x - y) + k_c y + c y' = 0
                return [-(k * (x - y[0]) + k_c * y[0]) / c]
            return [(k * (x - y[0]) - k_c * y[0]) / c]  # k(x - y) = k_c y + c y'
        t = np.linspace(0, cycles / f, int(2000 * cycles) + 1)
        sol = solve_ivp(rhs, (t[0], t[-1]), [0.0], t_eval=t, method="Radau", rtol=1e-10,
                        atol=1e-14)
        x = A * np.sin(w * t)
        F = k * (x - sol.y[0])
        last = t >= t[-1] - 1 / f
        return np.trapezoid(F[last], x[last]), np.abs(sol.y[0]).max()

    e_paper, _ = loop_work(2e6, 4e6, paper=True)
    e_right, _ = loop_work(2e6, 4e6, paper=False)
    assert e_paper < 0 < e_right
    _, growth = loop_work(25e6, 4e6, paper=True, cycles=0.2)
    assert growth > 1e3 * A  # unstable: the piston runs away


@pytest.mark.parametrize("k_s, c", [(1e7, 100.0), (2e9, 250e3), (2e9, 100.0), (1e4, 250e3)])
def test_stiff_and_soft_maxwell_equal_the_closed_form_at_the_same_cost(k_s, c):
    """tau = c / k_s from 50 ns to 25 s, sampled at 1 kHz: the exact scheme gives the closed
    form at any stiffness (no sub-step follows tau), and costs about the same."""
    import time

    m = models.get_model("maxwell+linear")
    f, A = 2.0, 2e-3
    t = np.arange(0, 20 / f, 1e-3)
    x = A * np.sin(2 * np.pi * f * t)
    force = models.simulate(m, {"k_s": k_s, "c": c}, t, x)
    keep = t >= t[-1] - 2 / f - 1e-12
    h = Fq.first_harmonic(t[keep], x[keep], force[keep], f)
    ks = Fq.maxwell_kstar(2 * np.pi * f, k_s, c)
    if c / k_s < 1.0:  # the slow case has not reached its steady state in 10 s
        assert h.force_amplitude / A == pytest.approx(abs(ks), rel=2e-3)
        assert h.loss_angle == pytest.approx(np.angle(ks), abs=2e-3)
    # halving the sample step (the drive sampled at 2 kHz) moves nothing
    t2 = np.arange(0, 20 / f, 0.5e-3)
    f2 = models.simulate(m, {"k_s": k_s, "c": c}, t2, A * np.sin(2 * np.pi * f * t2))
    assert np.sqrt(np.mean((f2[::2][:len(force)] - force) ** 2) / np.mean(force ** 2)) < 1e-3
    # cost: the same order whatever tau (an explicit or tau-limited scheme differs 1000x)
    tl = np.arange(0, 200.0, 1e-3)
    xl = A * np.sin(2 * np.pi * f * tl)
    ref = {"k_s": 1e7, "c": 250e3}
    models.simulate(m, ref, tl[:10], xl[:10])
    times = []
    for p in (ref, {"k_s": k_s, "c": c}):
        t0 = time.perf_counter()
        models.simulate(m, p, tl, xl)
        times.append(time.perf_counter() - t0)
    assert times[1] < 3 * times[0] + 0.02
