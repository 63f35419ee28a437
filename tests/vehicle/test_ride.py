"""Ride comfort (dampfit/vehicle/ride.py, `dampfit vehicle --ride`): the spectral response of
the 15-DOF lateral model against a time integration of the same system (Parseval), Sperling's
index against his single-frequency formula, the ERRI B176 spectra, the limits, the grid's
convergence, the 14 coordinates without roll against hunting's, and seed 002's damping
optimum."""
from dataclasses import replace

import numpy as np
import pytest
from scipy import signal
from scipy.linalg import expm

from dampfit import vehicle as V
from dampfit.vehicle import hunting as H
from dampfit.vehicle import ride as R

# seed 002's optimum card: the equivalent model, k = K/2 of the joint stiffness K = 25 MN/m,
# structural damping c = 110 kN s/m, additional (oil) stiffness k_c = 4 MN/m
SEED002 = {"k": 12.5e6, "c": 110e3, "k_c": 4e6}


@pytest.fixture(scope="module")
def coach():
    return V.load_vehicle("coach-003")


@pytest.fixture(scope="module")
def card():
    return V.yaw_damper("equivalent", SEED002)


def test_erri_b176_constants_and_units():
    """ORE/ERRI B176 (1989) as used for European high-speed lines: Omega_c = 0.8246,
    Omega_r = 0.0206, Omega_s = 0.438 rad/m, A_a = 2.119e-7 / 6.125e-7 and A_v = 4.032e-7 /
    10.80e-7 m rad (low / high), b = 0.75 m; the same constants in public track codes (a MATLAB
    'German track spectrum' PSD function and an ERRI plotting script found by find_string).
    The spectrum in Hz carries the same variance as in rad/m over the corresponding band."""
    om = np.array([0.01, 0.1, 1.0])
    Sa, Sc = R.erri_psd(om, "low")
    base = R.OMEGA_C ** 2 / ((om ** 2 + 0.0206 ** 2) * (om ** 2 + 0.8246 ** 2))
    assert Sa == pytest.approx(2.119e-7 * base, rel=1e-12)
    assert Sc == pytest.approx(4.032e-7 * base * om ** 2 / (0.75 ** 2 * (om ** 2 + 0.438 ** 2)),
                               rel=1e-12)
    Sah, Sch = R.erri_psd(om, "high")
    assert Sah / Sa == pytest.approx(6.125 / 2.119) and Sch / Sc == pytest.approx(10.80 / 4.032)
    V_ = 60.0
    Om = np.linspace(2 * np.pi / 25, 2 * np.pi / 3, 20001)
    f = Om * V_ / (2 * np.pi)
    Saf, Scf = R.track_psd_hz(f, V_)
    Sao, Sco = R.erri_psd(Om)
    assert np.trapezoid(Saf, f) == pytest.approx(np.trapezoid(Sao, Om), rel=1e-9)
    assert np.trapezoid(Scf, f) == pytest.approx(np.trapezoid(Sco, Om), rel=1e-9)
    # the low level's alignment over 3-25 m wavelengths: about a millimetre rms
    assert 0.3e-3 < np.sqrt(np.trapezoid(Sao, Om)) < 2e-3


@pytest.mark.parametrize("f", [1.0, 2.0, 4.0, 8.0, 15.0, 20.0])
def test_sperling_sinusoid_gives_the_textbook_index(f):
    """A sinusoid of amplitude a: its periodogram through sperling_wz gives Sperling's
    (100 a B_s(f))^0.3 exactly, and within 4 % his piecewise form
    0.896 (a^3 F(f) / f)^0.1 with a in cm/s^2 and the lateral F = 0.8 f^2 (0.5-5.4 Hz),
    650 / f^2 (5.4-26 Hz) (Sperling 1941, as Garg & Dukkipati 1984 give it), of which the
    continuous B_s is the fit."""
    a, rate, T = 0.3, 200.0, 20.0
    t = np.arange(int(rate * T)) / rate
    x = a * np.sin(2 * np.pi * f * t)
    X = np.fft.rfft(x)
    fr = np.fft.rfftfreq(len(x), 1 / rate)
    S = 2 * np.abs(X) ** 2 / (rate * len(x))        # one-sided PSD
    wz = R.sperling_wz(fr, S)
    assert wz == pytest.approx((100 * a * R.sperling_weight(f)) ** 0.3, rel=1e-9)
    F = 0.8 * f ** 2 if f < 5.4 else 650 / f ** 2
    assert wz == pytest.approx(0.896 * ((100 * a) ** 3 * F / f) ** 0.1, rel=0.04)


def test_roll_free_part_is_huntings_system(coach, card):
    """With the secondary lateral elements at the carbody's cg height (h_cs = 0) and the
    frames rolling with the track the roll is uncoupled: every eigenvalue of hunting's
    30-state system is one of the ride model's; with the preset's heights the roll couples
    and the sway modes move."""
    veh = replace(coach, h_s=coach.h_c, I_bx=None)
    for speed in (40.0, 80.0):
        lam_h = np.linalg.eigvals(H.system_matrix(veh, speed, card))
        lam_r = np.linalg.eigvals(R.ride_system(veh, speed, card).A)
        d = np.abs(lam_h[:, None] - lam_r[None, :]).min(axis=1)
        assert (d <= 1e-7 * np.maximum(1.0, np.abs(lam_h))).all()
        lam_c = np.linalg.eigvals(R.ride_system(coach, speed, card).A)
        d = np.abs(lam_h[:, None] - lam_c[None, :]).min(axis=1)
        assert d.max() > 0.1


def _periodic_run(rs, w, dt):
    """The exactly periodic response of x' = A x + B w to the periodic input w (one period of
    samples): one run from rest gives x(T); the periodic start solves (I - e^{AT}) x0 = x(T)."""
    sys = signal.StateSpace(rs.A, rs.B, rs.C, rs.D)
    t = np.arange(len(w)) * dt
    wc = np.vstack([w, w[:1]])                        # close the period
    tc = np.r_[t, len(w) * dt]
    _, _, x = signal.lsim(sys, wc, tc)
    x0 = np.linalg.solve(np.eye(len(rs.A)) - expm(rs.A * tc[-1]), x[-1])
    _, y, _ = signal.lsim(sys, wc, tc, X0=x0)
    return y[:-1]


@pytest.mark.parametrize("speed", [50.0, 80.0])
def test_time_domain_run_equals_the_spectral_integral(coach, card, speed):
    """Parseval: a synthetic irregularity of the ERRI low spectrum (random phases on lines
    every 0.02 Hz over 0.1-30 Hz, each wheelset seeing it delayed by its distance / V) run
    through the same linear system in the time domain (scipy's lsim: exact for inputs linear
    between the 1 ms samples; the periodic steady state) gives the floor's rms acceleration of
    the spectral integral within 2 %.  Alignment and cross-level are independent, so their
    mean squares add: each is run on its own (on common lines their cross terms would not
    average out over the period)."""
    rs = R.ride_system(coach, speed, card)
    T, dt = 50.0, 1e-3
    N = int(round(T / dt))
    k = np.arange(int(round(0.1 * T)), int(round(30.0 * T)) + 1)
    fk = k / T
    rng = np.random.default_rng(2)
    ms = np.zeros(3)
    for ch, S in zip((0, 4), R.track_psd_hz(fk, speed)):
        w = np.zeros((N, 16))
        amp = np.sqrt(2 * S / T) * np.exp(2j * np.pi * rng.random(len(k)))
        for i, tau in enumerate(rs.delays):
            X = np.zeros(N // 2 + 1, dtype=complex)
            X[k] = 0.5 * N * amp * np.exp(-2j * np.pi * fk * tau)
            w[:, ch + i] = np.fft.irfft(X, N)
            X[k] *= 2j * np.pi * fk
            w[:, 8 + ch + i] = np.fft.irfft(X, N)
        ms += np.mean(_periodic_run(rs, w, dt) ** 2, axis=0)
    f, S = R.spectra(rs, speed)
    for r in range(3):
        assert np.sqrt(ms[r]) == pytest.approx(np.sqrt(np.trapezoid(S[:, r], f)), rel=0.02)


def test_limits_no_irregularity_and_doubling(coach, card):
    """No irregularity: no acceleration; twice the irregularity: twice the rms, and Wz
    times 2^0.3 (Wz goes as the amplitude to the power 0.3)."""
    rs = R.ride_system(coach, 60.0, card)
    f = R.frequency_grid(rs)
    _, S0 = R.spectra(rs, 60.0, f=f, scale=0.0)
    assert not S0.any()
    _, S1 = R.spectra(rs, 60.0, f=f)
    _, S2 = R.spectra(rs, 60.0, f=f, scale=2.0)
    for r in range(3):
        assert np.sqrt(np.trapezoid(S2[:, r], f)) == pytest.approx(
            2 * np.sqrt(np.trapezoid(S1[:, r], f)), rel=1e-12)
        assert R.sperling_wz(f, S2[:, r]) == pytest.approx(
            2 ** 0.3 * R.sperling_wz(f, S1[:, r]), rel=1e-12)
    assert R.sperling_wz(f, S1[:, 0]) > 1.0


@pytest.mark.parametrize("speed", [50.0, 90.0])
def test_frequency_grid_is_converged(coach, card, speed):
    """Doubling the grid (800 logarithmic points, 81 per lightly damped peak over 8
    half-bandwidths) moves Wz by less than 0.5 %; near the critical speed (96 m/s with this
    card) too."""
    rs = R.ride_system(coach, speed, card)
    f1, S1 = R.spectra(rs, speed)
    f2, S2 = R.spectra(rs, speed, f=R.frequency_grid(rs, 800, 81, 8.0))
    for r in range(3):
        assert R.sperling_wz(f2, S2[:, r]) == pytest.approx(R.sperling_wz(f1, S1[:, r]),
                                                            rel=0.005)


def test_above_the_critical_speed_gives_no_number(coach, card):
    """Above the linear critical speed (96.5 m/s for this card on coach-003) the response is
    unbounded: ride_at says so and gives no Wz."""
    vc = V.stability(coach, card, np.arange(60.0, 120.0, 2.0)).critical_speed
    below = R.ride_at(coach, vc - 2.0, card)
    above = R.ride_at(coach, vc + 2.0, card)
    assert below["stable"] and below["sperling_wz_lateral"] > 0
    assert not above["stable"] and above["sperling_wz_lateral"] is None
    assert "critical speed" in above["note"]
    assert above["n_mv"] is None and 0.5 < below["n_mv"] < 4.0 and "N_MV" in below["n_mv_note"]


def test_old_vehicle_files_load_and_ride_asks_for_roll():
    """loco-004 has no roll data: it loads and runs the stability as before, and the ride
    model names the keys it needs."""
    loco = V.load_vehicle("loco-004")
    with pytest.raises(V.VehicleError, match=r"\[carbody\] roll_inertia_kgm2"):
        R.ride_at(loco, 30.0, None)


def test_seed002_damping_optimum(coach, card):
    """Seed 002 (CRH380B in UM, Sperling over conicity and speed) finds the yaw damper's
    best structural damping at 110 kN s/m with k = 25 MN/m and k_c = 4 MN/m, the ride first
    improving then worsening as c grows.  On coach-003 (not the CRH380B: seed 003's 32 t
    coach, its roll data from tables A2 and A4) with that card, sweeping c over 10-550 kN s/m:
    at worn-wheel conicities of 0.3 and 0.4 and 50 m/s the lowest Wz is at 210 kN s/m (20 kN s/m
    steps; 210-250 at 40 m/s), Wz higher at both ends: the paper's shape, at about twice its
    damping (asserted: the minimum inside 110-330 kN s/m, both ends higher).  The dependence
    is weak (0.03-0.08 in Wz over the sweep); at conicity 0.2 the most damping is best, and
    near the critical speed (conicity 0.3 at 70 m/s) more damping always helps (the paper's
    'increase damping for worn wheels'): the optimum is a compromise, not one number."""
    cs = np.r_[10e3, np.arange(55e3, 560e3, 55e3)]
    for lam in (0.3, 0.4):
        wz = np.array([w for _c, w in R.damping_sweep(V.override(coach, lam), card, 50.0, "c",
                                                       cs)])
        best = cs[int(np.argmin(wz))]
        assert 110e3 <= best <= 330e3
        assert wz[0] > wz.min() + 0.01 and wz[-1] > wz.min() + 0.01
    near = R.damping_sweep(V.override(coach, 0.3), card, 70.0, "c", [110e3, 220e3, 440e3])
    assert near[0][1] > near[1][1] > near[2][1]


def test_free_play_card_rides_as_without_dampers(coach):
    """A card with free play carries nothing at the small strokes of random track (as at
    rest in the stability): its ride is the vehicle's without yaw dampers; without the play
    the same card changes it."""
    play = V.yaw_damper("maxwell+linear+backlash", {"k_s": 30e6, "c": 200e3, "play": 1e-3})
    tight = V.yaw_damper("maxwell+linear", {"k_s": 30e6, "c": 200e3})
    w0 = R.ride_at(coach, 50.0, None)["sperling_wz_lateral"]
    assert R.ride_at(coach, 50.0, play)["sperling_wz_lateral"] == pytest.approx(w0, rel=1e-6)
    assert abs(R.ride_at(coach, 50.0, tight)["sperling_wz_lateral"] - w0) > 1e-3


def test_wd_weighting_against_the_iso_table():
    """W_d of ISO 2631-1 (1997) Table 3 (x 1000): 853 at 0.5 Hz, 1011 at 1 Hz, 890 at 2 Hz,
    512 at 4 Hz."""
    f = np.array([0.5, 1.0, 2.0, 4.0])
    assert 1000 * R.wd_weight(f) == pytest.approx([853, 1011, 890, 512], abs=1.0)


def test_p95_of_five_second_rms_against_a_gaussian_record():
    """a_P95 from the spectrum (Gaussian, stationary: the 5 s mean square's mean and
    variance) against the 95th percentile of the 5 s rms values of a 4000 s Gaussian record
    of that spectrum, W_d-weighted by FFT: within 5 % (800 windows; -1 % with this seed, up
    to -4 % with others: the 5 s mean square is chi-square, not Gaussian); the plain rms is
    19 % below, so the 95th-percentile term is what is checked."""
    rate, T = 100.0, 4000.0
    n = int(rate * T)
    fr = np.fft.rfftfreq(n, 1 / rate)
    S = np.where((fr > 0.5) & (fr < 8.0), 0.01 / (1 + (fr / 1.5) ** 2), 0.0)   # (m/s2)2/Hz
    rng = np.random.default_rng(7)
    X = np.sqrt(S * rate * n / 2) * (rng.standard_normal(len(fr)) +
                                      1j * rng.standard_normal(len(fr))) / np.sqrt(2)
    a = np.fft.irfft(X * R.wd_weight(np.maximum(fr, 1e-9)), n)
    rms5 = np.sqrt(np.mean(a.reshape(-1, int(5 * rate)) ** 2, axis=1))
    band = (fr > 0.3) & (fr < 10)
    p95 = np.percentile(rms5, 95)
    assert R.p95_weighted(fr[band], S[band]) == pytest.approx(p95, rel=0.05)
    assert np.sqrt(np.trapezoid(R.wd_weight(fr[band]) ** 2 * S[band], fr[band])) < 0.9 * p95


@pytest.mark.parametrize("k_arb", [0.0, 16406.0, 1.5e6])
def test_quasi_static_roll_coefficient(coach, card, k_arb):
    """At 1e-3 Hz the track's alignment is a gentle curve and its cross-level a steady cant:
    the floor feels the curve's acceleration -omega^2 y_a, or g phi_t, times 1 + s, the same
    roll coefficient for both (the body rolls on its suspension under the lateral specific
    force in the track plane, whatever makes it).  s from the body on its springs alone:
    lateral spring h_cs below the cg, roll stiffness K_phi = 2 (2 k_2z d_2z^2 + k_arb),
    s = m g h_cs / (K_phi - m g h_cs) (the frames rolling with the track, I_bx None: their
    own roll on the primary springs adds its flexibility)."""
    veh = replace(coach, k_arb=k_arb, I_bx=None)
    rs = R.ride_system(veh, 50.0, card)
    f = np.array([1e-3])
    Ha, Hc = R.frequency_response(rs, f)
    h = veh.h_c - veh.h_s
    K = 2 * (2 * veh.k2z * veh.d2z ** 2 + veh.k_arb)
    mgh = veh.m_c * V.G_ACC * h
    s = mgh / (K - mgh)
    w2 = (2 * np.pi * f[0]) ** 2
    assert (Ha[0] / -w2).real == pytest.approx([1 + s] * 3, rel=2e-3)
    assert (Hc[0] / V.G_ACC).real == pytest.approx([1 + s] * 3, rel=2e-3)


def test_vertical_time_domain_run_equals_the_spectral_integral(coach):
    """Parseval for the vertical model as for the lateral: ERRI low vertical profile on lines
    every 0.02 Hz, lsim of the same system, the floor's vertical and longitudinal rms within
    2 % of the spectral integrals (the pitch-only longitudinal too)."""
    speed = 60.0
    vs = R.vertical_system(coach, speed)
    T, dt = 50.0, 1e-3
    N = int(round(T / dt))
    k = np.arange(int(round(0.1 * T)), int(round(30.0 * T)) + 1)
    fk = k / T
    S = R.erri_vertical_psd(2 * np.pi * fk / speed) * 2 * np.pi / speed
    amp = np.sqrt(2 * S / T) * np.exp(2j * np.pi * np.random.default_rng(3).random(len(k)))
    w = np.zeros((N, 8))
    for i, tau in enumerate(vs.delays):
        X = np.zeros(N // 2 + 1, dtype=complex)
        X[k] = 0.5 * N * amp * np.exp(-2j * np.pi * fk * tau)
        w[:, i] = np.fft.irfft(X, N)
        X[k] *= 2j * np.pi * fk
        w[:, 4 + i] = np.fft.irfft(X, N)
    y = _periodic_run(vs, w, dt)
    f, Sz, Sx = R.vertical_spectra(vs, speed)
    for r in range(3):
        assert np.sqrt(np.mean(y[:, r] ** 2)) == pytest.approx(
            np.sqrt(np.trapezoid(Sz[:, r], f)), rel=0.02)
        assert np.sqrt(np.mean(y[:, 3 + r] ** 2)) == pytest.approx(
            np.sqrt(np.trapezoid(Sx[:, r], f)), rel=0.02)


def test_vertical_model_closed_forms(coach):
    """The carbody's bounce at sqrt(k_eff / m_c) / 2 pi, k_eff = 2 (2 k_2z)(4 k_1z) /
    (2 k_2z + 4 k_1z) per bogie in series (the frames' mass aside: within 2 %); at 1e-3 Hz the
    floor follows the profile, vertical acceleration -omega^2 z_v at every position."""
    vs = R.vertical_system(coach, 50.0)
    lam = np.linalg.eigvals(vs.A)
    f_modes = np.sort(lam[lam.imag > 0].imag) / (2 * np.pi)
    k2, k1 = 2 * coach.k2z, 4 * coach.k1z
    f_bounce = np.sqrt(2 * k2 * k1 / (k2 + k1) / coach.m_c) / (2 * np.pi)
    assert np.abs(f_modes - f_bounce).min() == pytest.approx(0.0, abs=0.02 * f_bounce)
    w = 2 * np.pi * 1e-3
    H = R._channel_response(vs, np.array([w]), 0, 4)[0]
    assert (H[:3] / -w ** 2).real == pytest.approx([1.0] * 3, rel=1e-3)


def test_wb_weighting_against_its_polynomials():
    """W_b as the product of its four factors against the same filter multiplied out as
    polynomials in s (scipy.signal.freqs, EN 12299's constants as the public comfpy writes
    them): to 1e-9; and its plateaus, 0.4 at 1 Hz-ish, about 1.02 at 8 Hz."""
    from scipy.signal import freqs

    tw = 2 * np.pi
    q1 = 1 / np.sqrt(2)
    lo = ([(tw * 100) ** 2], [1, tw * 100 / q1, (tw * 100) ** 2])
    hi = ([1, 0, 0], [1, tw * 0.4 / q1, (tw * 0.4) ** 2])
    tr = ([(tw * 16) ** 2 / (tw * 16), (tw * 16) ** 2], [1, tw * 16 / 0.63, (tw * 16) ** 2])
    st = ([0.4 / (tw * 2.5) ** 2, 0.4 / (0.8 * tw * 2.5), 0.4],
          [1 / (tw * 4) ** 2, 1 / (0.8 * tw * 4), 1])
    b, a = [1.0], [1.0]
    for nb, na in (lo, hi, tr, st):
        b, a = np.convolve(b, nb), np.convolve(a, na)
    f = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 30.0])
    _, h = freqs(b, a, worN=tw * f)
    assert R.wb_weight(f) == pytest.approx(np.abs(h), rel=1e-9)
    assert R.wb_weight(np.array([1.0]))[0] == pytest.approx(0.4, rel=0.1)
    assert R.wb_weight(np.array([8.0]))[0] == pytest.approx(1.02, rel=0.1)


def test_n_mv_composition_and_missing_vertical_data(coach, card):
    """N_MV at each position is 6 sqrt(a_XP95^2 + a_YP95^2 + a_ZP95^2) of the listed parts;
    a vehicle without the vertical keys gets no N_MV and the note names them."""
    r = R.ride_at(coach, 60.0, card)
    for p in r["positions"]:
        assert p["n_mv"] == pytest.approx(6 * np.sqrt(p["a_xp95_wd_m_per_s2"] ** 2 +
                                                      p["a_yp95_wd_m_per_s2"] ** 2 +
                                                      p["a_zp95_wb_m_per_s2"] ** 2))
        assert p["a_xp95_wd_m_per_s2"] < p["a_zp95_wb_m_per_s2"]
    assert r["n_mv"] == max(p["n_mv"] for p in r["positions"])
    r2 = R.ride_at(replace(coach, I_cy=None), 60.0, card)
    assert r2["n_mv"] is None and "[carbody] pitch_inertia_kgm2" in r2["n_mv_note"]
    assert r2["sperling_wz_lateral"] == pytest.approx(r["sperling_wz_lateral"])


def test_frames_roll_tends_to_rolling_with_the_track(coach, card):
    """The frames' own roll on the primary springs: with a primary 1000 times stiffer (and
    damped) they roll with the track, and Wz tends to that model's (within 0.05 %); with
    the preset's springs it differs (by more than 0.5 % at 50 m/s)."""
    on_track = R.ride_at(replace(coach, I_bx=None), 50.0, card, vertical=False)
    stiff = replace(coach, k1z=1e3 * coach.k1z, c1z=1e3 * coach.c1z)
    assert R.frames_roll(stiff) and not R.frames_roll(replace(coach, I_bx=None))
    assert R.ride_at(stiff, 50.0, card, vertical=False)["sperling_wz_lateral"] == pytest.approx(
        on_track["sperling_wz_lateral"], rel=5e-4)
    own = R.ride_at(coach, 50.0, card, vertical=False)["sperling_wz_lateral"]
    assert abs(own / on_track["sperling_wz_lateral"] - 1) > 5e-3
