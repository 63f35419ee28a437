"""A second independent virtual damper test bench.

This module writes bench campaigns (folders of lab-style CSV files) for a
railway hydraulic damper with hidden physical effects of known size, so that
``dampfit``'s diagnosis can be checked on data generated in a way it was not
built around.  It was written from a physical description only: it imports
nothing from ``dampfit`` (numpy, scipy, numba and math only) and shares no code
with the first independent bench.

All quantities inside are SI (m, s, N, kg, K); only the files use mm and degC.

Physics
=======

Sign convention: displacement ``x`` positive = extension (rebound), force
``F`` positive = tension.  The actuator imposes the rod-end position
``x_a(t)``.  A massless "piston node" at position ``x_p`` is linked to the rod
end by a series spring (end mounts + oil column):

    d      = x_a - x_p                                  (spring deflection)
    d_e    = d - play   if d >  play
           = d + play   if d < -play                    (dead zone, free play)
           = 0          otherwise
    F_s(d) = k_t * d_e  if d_e > 0   (tension)
           = k_c * d_e  if d_e <= 0  (compression)      k_t = k_c = k_s unless
                                                         stiffness_asymmetry

At the piston node, with v = dx_p/dt, the parallel forces balance the spring:

    F_s(x_a - x_p) = s(t) * F_law(v) + F_fr(v) + f_gas + k_gas * x_p

    F_law(v) = c1_r * v                                 0 <= v <= vk_r
             = c1_r * vk_r + c2_r * (v - vk_r)          v > vk_r
             = c1_c * v                                 -vk_c <= v < 0
             = -c1_c * vk_c + c2_c * (v + vk_c)         v < -vk_c
    F_fr(v)  = f_c * (2/pi) * arctan(v / v_s),  v_s = 0.5 mm/s
               (arctan regularisation of Coulomb friction; NOT tanh)
    f_gas    = 0 by default (a preload is indistinguishable from the
               load-cell zero; a truth key ``f_gas`` is honoured if given)

The valve factor s(t) = s_fsd * s_pos * s_th scales the damping law only:

    FSD by-pass (t_open, force_ratio):
        a reversal is the moment the piston flow in the last direction in
        which |v| exceeded v_arm = 1 mm/s stops or reverses (v crosses or
        reaches 0; the arming hysteresis ignores chatter at rest; with free
        play v sits at 0 in the dead zone, the reversal is when it gets
        there); t_rev = interpolated crossing time of v through 0.  Target opening
        o* = 1 if t - t_rev > t_open else 0, the opening o follows o* by a
        first-order lag, tau_open = 15 ms (10-90 % in 33 ms) when opening and
        tau_close = 5 ms when closing, integrated exactly (piecewise
        exponential with sub-step switching times).
        s_fsd = 1 - (1 - force_ratio) * o.
        Before the first stroke t_rev = start of the motion, o = 0.
    position by-pass (x_h, force_ratio):
        u = clip((|x_p| - x_h + w) / (2 w), 0, 1),  w = 1 mm,
        S = u^2 (3 - 2 u)  (cubic smoothstep over x_h +- 1 mm),
        s_pos = 1 - (1 - force_ratio) * S.
    thermal fade (kappa):
        s_th = 1 - kappa * (T - 293.15 K).

Oil temperature, lumped heat balance (always computed and recorded):

    C_th dT/dt = (s F_law(v) + F_fr(v)) * v - G_th (T - T_amb)

with C_th ~ U(2.5, 3.5) kJ/K and G_th ~ U(5, 10) W/K per campaign, T_amb ~
U(19.5, 20.5) degC.  The temperature carries over from one test to the next
with a 60 s cooling pause between tests (exact exponential cooling).

Measurement chain:

    F_cell(t)  = F_s(t) + mass * a_a(t)       (a_a: analytic actuator accel.)
    F_meas(t)  = F_cell(t - delay) + z_0 + z_file + drift_file * t / t_end
                 + N(0, (0.003 * max|F_cell|)^2), quantised to 100 kN / 2^16
    x_meas(t)  = x_a(t) + N(0, (2 um)^2), quantised to 1 um
    T_meas(t)  = T(t) + N(0, (0.03 K)^2), quantised to 0.01 K

z_0 = +-U(150, 400) N per campaign; z_file a random walk of 8 N per file;
drift_file ~ N(0, 4 N) over the file.

Integration
===========

BDF2 (first step backward Euler) on a fine fixed step h ~ 1e-4 s (an integer
number of sub-steps per sample) for the single fast state x_p:

    x_p^{n+1} = (4 x_p^n - x_p^{n-1}) / 3 + (2h/3) v^{n+1}

v^{n+1} is found from the node balance at t^{n+1}, a strictly increasing
scalar function of v (law slope >= c2 * s > 0, friction slope > 0, spring
and gas terms increase with v), by safeguarded Newton (bisection inside the
bracket).  The slow states are handled with second order or better accuracy:
the FSD opening exactly in time, the position factor from the linear
extrapolation 2 x_p^n - x_p^{n-1}, the temperature by explicit Euler (it
moves by ~1e-5 K per step).  ``convergence_check`` halves the step and
``maxwell_check`` compares with the closed form for a linear Maxwell element.

The programme
=============

See ``PROGRAMME`` (and ``programme_table()``): an EN 13802-style velocity
ladder at a constant 20 mm amplitude, small high-frequency tests (series
stiffness, mass, delay), long slow strokes and short fast strokes at equal
peak velocities (FSD by-pass), 45 mm strokes at ladder speeds (position
by-pass, x_h in 33-38 mm), small slow strokes (free play, friction) and a long
continuous warm-up run (thermal fade).  Drives are sines with a half-cosine
amplitude envelope over one cycle in and one cycle out, 1.5 s at rest before
and after (the rest gives the load-cell zero: the true force at rest is 0).
``cyc`` counts all cycles including the fades:

    id   purpose               A[mm]   f[Hz]  v[m/s]  cyc  fs[Hz]  T/2[s]
    P01  ladder                 20.0   0.080  0.0100    5     500   6.283
    P02  ladder                 20.0   0.239  0.0300    6     500   2.094
    P03  ladder                 20.0   0.398  0.0500    6     500   1.257
    P04  ladder                 20.0   0.796  0.1000    6    1024   0.628
    P05  ladder                 20.0   1.194  0.1500    8    1024   0.419
    P06  ladder                 20.0   1.592  0.2000    8    1024   0.314
    P07  ladder                 20.0   2.387  0.3000    8    1024   0.209
    P08  stiffness/mass/delay    1.0   5.000  0.0314   10    2048   0.100
    P09  stiffness/mass/delay    0.5  10.000  0.0314   10    2048   0.050
    P10  stiffness/mass/delay    1.5  12.000  0.1131   10    2048   0.042
    P11  stiffness/mass/delay    2.0  15.000  0.1885   10    2048   0.033
    P12  fsd slow long          30.0   0.100  0.0188    5     500   5.000
    P13  fsd fast short          2.0   1.500  0.0188    8    1024   0.333
    P14  fsd slow long          30.0   0.250  0.0471    6     500   2.000
    P15  fsd fast short          4.0   1.875  0.0471    8    1024   0.267
    P16  position above x_h     45.0   0.354  0.1000    6     500   1.414
    P17  position above x_h     45.0   0.707  0.2000    6    1024   0.707
    P18  play/friction           1.0   0.500  0.0031    6    1024   1.000
    P19  play/friction           2.5   0.200  0.0031    6     500   2.500
    P20  thermal run            15.0   1.600  0.1508   48    1024   0.312

Noise-free force samples are taken on a fine grid shifted by the delay so
that every delayed instant t_k - delay is a grid point (no interpolation of
the force across the kinks of the free play).  Noise-free runs of one test:
``simulate_test``; the nuisance draws of the last campaign (zero offset,
thermal constants, per-file peaks and temperatures): ``last_nuisance``.

Files: ``Pnn_A<amp>mm_f<freq>Hz.csv``, semicolon separated, decimal comma,
header ``time [s];displacement [mm];force [N];temperature [°C]`` (UTF-8).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numba import njit

# --------------------------------------------------------------------------
# constants

T_REF = 293.15          # K, reference of the thermal fade
V_S = 0.5e-3            # m/s, arctan friction regularisation
V_ARM = 1.0e-3          # m/s, FSD reversal hysteresis
TAU_OPEN = 0.015        # s, FSD opening lag
TAU_CLOSE = 0.005       # s, FSD closing lag
W_POS = 1.0e-3          # m, half-width of the position by-pass transition
T_REST = 1.5            # s at rest before and after each drive
PAUSE = 60.0            # s between tests (cooling)
H_TARGET = 1.0e-4       # s, fine integration step (upper bound)
F_LSB = 100e3 / 2**16   # N, force quantisation
X_LSB = 1e-6            # m, displacement quantisation
T_LSB = 0.01            # K, temperature quantisation

RANGES: dict[str, tuple[float, float]] = {
    "delay": (0.003, 0.008),            # s
    "f_c": (250.0, 450.0),              # N
    "play": (0.15e-3, 0.30e-3),         # m
    "x_h": (0.033, 0.038),              # m
    "force_ratio": (0.35, 0.5),         # -
    "k_gas": (15e3, 25e3),              # N/m  (f_gas = 0)
    "t_open": (0.45, 0.6),              # s
    "kappa": (0.007, 0.012),            # 1/K
    "mass": (30.0, 40.0),               # kg
    "k_t": (4e6, 6e6),                  # N/m
    "k_c": (10e6, 14e6),                # N/m
}

EFFECTS: dict[str, tuple[str, ...]] = {
    "channel_delay": ("delay",),
    "friction": ("f_c",),
    "backlash": ("play",),
    "position_bypass": ("x_h", "force_ratio"),
    "gas_spring": ("k_gas",),
    "fsd_bypass": ("t_open", "force_ratio"),
    "thermal_fade": ("kappa",),
    "inertia": ("mass",),
    "stiffness_asymmetry": ("k_t", "k_c"),
}

BASE_RANGES: dict[str, tuple[float, float]] = {
    "k_s": (5e6, 20e6),
    "c1_rebound": (150e3, 400e3),
    "v_knee_rebound": (0.02, 0.05),
    "c2_rebound": (10e3, 40e3),
    "c1_compression": (150e3, 400e3),
    "v_knee_compression": (0.02, 0.05),
    "c2_compression": (10e3, 40e3),
}


def _fs_for(f: float) -> int:
    if f < 0.5:
        return 500
    if f < 4.0:
        return 1024
    return 2048


def _cycles_for(f: float) -> int:
    """Total cycles (1 fade-in + steady + 1 fade-out)."""
    if f <= 0.15:
        return 5
    if f < 1.0:
        return 6
    if f < 5.0:
        return 8
    return 10


def _test(purpose: str, amp_mm: float, f_hz: float | None = None,
          v_mps: float | None = None, cycles: int | None = None) -> dict:
    a = amp_mm * 1e-3
    if f_hz is None:
        f_hz = v_mps / (2.0 * math.pi * a)
    f_hz = float(f_hz)
    return {
        "purpose": purpose,
        "amplitude": a,
        "frequency": f_hz,
        "v_peak": 2.0 * math.pi * f_hz * a,
        "cycles": cycles if cycles is not None else _cycles_for(f_hz),
        "fs": _fs_for(f_hz),
    }


# The lab's programme, in the order it is run.
PROGRAMME: list[dict] = [
    # EN 13802-style velocity ladder, constant 20 mm amplitude
    _test("ladder", 20.0, v_mps=0.010),
    _test("ladder", 20.0, v_mps=0.030),
    _test("ladder", 20.0, v_mps=0.050),
    _test("ladder", 20.0, v_mps=0.100),
    _test("ladder", 20.0, v_mps=0.150),
    _test("ladder", 20.0, v_mps=0.200),
    _test("ladder", 20.0, v_mps=0.300),
    # small amplitude, high frequency: series stiffness, mass, delay
    _test("stiffness/mass/delay", 1.0, 5.0),
    _test("stiffness/mass/delay", 0.5, 10.0),
    _test("stiffness/mass/delay", 1.5, 12.0),
    _test("stiffness/mass/delay", 2.0, 15.0),
    # FSD: long slow strokes vs short fast strokes at equal peak velocity
    _test("fsd slow long", 30.0, 0.10),                 # 18.8 mm/s, T/2 = 5 s
    _test("fsd fast short", 2.0, v_mps=2 * math.pi * 0.030 * 0.10),  # T/2=0.33 s
    _test("fsd slow long", 30.0, 0.25),                 # 47.1 mm/s, T/2 = 2 s
    _test("fsd fast short", 4.0, v_mps=2 * math.pi * 0.030 * 0.25),  # T/2=0.27 s
    # position by-pass: 45 mm at ladder speeds (ladder is at 20 mm)
    _test("position above x_h", 45.0, v_mps=0.100),
    _test("position above x_h", 45.0, v_mps=0.200),
    # free play and friction: small slow strokes
    _test("play/friction", 1.0, 0.5),                   # 3.1 mm/s
    _test("play/friction", 2.5, 0.2),                   # 3.1 mm/s
    # long continuous run for the thermal fade
    _test("thermal run", 15.0, 1.6, cycles=48),         # 0.151 m/s, 30 s
]


def programme_table() -> str:
    rows = ["id   purpose               A[mm]   f[Hz]  v[m/s]  cyc  fs[Hz]  T/2[s]"]
    for i, t in enumerate(PROGRAMME, 1):
        rows.append(
            f"P{i:02d}  {t['purpose']:<20s} {t['amplitude'] * 1e3:6.1f} {t['frequency']:7.3f} "
            f"{t['v_peak']:7.4f} {t['cycles']:4d} {t['fs']:7d} {0.5 / t['frequency']:7.3f}")
    return "\n".join(rows)


def _file_name(i: int, t: dict) -> str:
    return f"P{i:02d}_A{t['amplitude'] * 1e3:.1f}mm_f{t['frequency']:.3f}Hz.csv"


# --------------------------------------------------------------------------
# random draws

def draw_base(rng: np.random.Generator) -> dict:
    """A base damper from realistic railway yaw/lateral ranges (SI)."""
    return {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in BASE_RANGES.items()}


def draw_truth(rng: np.random.Generator, effects: tuple[str, ...]) -> dict:
    """Truth keys for the named hidden effects, drawn uniformly in RANGES."""
    effects = tuple(effects)
    unknown = [e for e in effects if e not in EFFECTS]
    if unknown:
        raise ValueError(f"unknown effects {unknown}; known: {sorted(EFFECTS)}")
    if "fsd_bypass" in effects and "position_bypass" in effects:
        raise ValueError("fsd_bypass and position_bypass share force_ratio; not together")
    truth: dict = {}
    for e in effects:
        for key in EFFECTS[e]:
            if key not in truth:
                lo, hi = RANGES[key]
                truth[key] = float(rng.uniform(lo, hi))
    return truth


# --------------------------------------------------------------------------
# drive

def _drive(t: np.ndarray, amp: float, f: float, cycles: int, t0: float):
    """Sine with half-cosine fade over one cycle in and out; x, v, a."""
    w = 2.0 * math.pi * f
    tc = 1.0 / f
    tm = cycles / f
    tau = t - t0
    env = np.zeros_like(t)
    d1 = np.zeros_like(t)
    d2 = np.zeros_like(t)
    k = math.pi / tc
    m_in = (tau >= 0) & (tau < tc)
    m_mid = (tau >= tc) & (tau <= tm - tc)
    m_out = (tau > tm - tc) & (tau <= tm)
    env[m_in] = 0.5 * (1 - np.cos(k * tau[m_in]))
    d1[m_in] = 0.5 * k * np.sin(k * tau[m_in])
    d2[m_in] = 0.5 * k * k * np.cos(k * tau[m_in])
    env[m_mid] = 1.0
    u = tm - tau[m_out]
    env[m_out] = 0.5 * (1 - np.cos(k * u))
    d1[m_out] = -0.5 * k * np.sin(k * u)
    d2[m_out] = 0.5 * k * k * np.cos(k * u)
    on = (tau >= 0) & (tau <= tm)
    s = np.where(on, np.sin(w * tau), 0.0)
    c = np.where(on, np.cos(w * tau), 0.0)
    x = amp * env * s
    v = amp * (d1 * s + env * w * c)
    a = amp * (d2 * s + 2 * d1 * w * c - env * w * w * s)
    return x, v, a


# --------------------------------------------------------------------------
# the integrator (numba)

@njit(cache=True)
def _law(v, c1r, vkr, c2r, c1c, vkc, c2c):
    if v >= 0.0:
        if v <= vkr:
            return c1r * v, c1r
        return c1r * vkr + c2r * (v - vkr), c2r
    if v >= -vkc:
        return c1c * v, c1c
    return -c1c * vkc + c2c * (v + vkc), c2c


@njit(cache=True)
def _spring(d, kt, kc, play):
    if d > play:
        return kt * (d - play), kt
    if d < -play:
        return kc * (d + play), kc
    return 0.0, 0.0


@njit(cache=True)
def _node(v, s, xb, hh, xa1, p):
    """G(v) = node force - spring force at the new step, and dG/dv."""
    fl, dl = _law(v, p[3], p[4], p[5], p[6], p[7], p[8])
    fc = p[9]
    vs = p[10]
    r = v / vs
    ff = fc * (2.0 / math.pi) * math.atan(r)
    df = fc * (2.0 / math.pi) / (vs * (1.0 + r * r))
    x1 = xb + hh * v
    fsp, dsp = _spring(xa1 - x1, p[0], p[1], p[2])
    g = s * fl + ff + p[11] + p[12] * x1 - fsp
    dg = s * dl + df + p[12] * hh + dsp * hh
    return g, dg


@njit(cache=True)
def _solve_v(v0, s, xb, hh, xa1, p):
    g, dg = _node(v0, s, xb, hh, xa1, p)
    if g == 0.0:
        return v0
    lo = -1e300
    hi = 1e300
    v = v0
    for _ in range(200):
        if g > 0.0:
            if v < hi:
                hi = v
        else:
            if v > lo:
                lo = v
        vn = v - g / dg
        if lo > -1e299 and hi < 1e299:
            if not (lo < vn < hi):
                vn = 0.5 * (lo + hi)
        if abs(vn - v) <= 1e-13 + 1e-11 * abs(v):
            return vn
        v = vn
        g, dg = _node(v, s, xb, hh, xa1, p)
        if g == 0.0:
            return v
    return v


@njit(cache=True)
def _o_adv(o, ta, tb, tsw):
    """Exact first-order lag of the FSD opening from ta to tb; target 0
    before tsw, 1 after."""
    if tb <= tsw:
        return o * math.exp(-(tb - ta) / TAU_CLOSE) if o > 0.0 else 0.0
    if ta >= tsw:
        return 1.0 - (1.0 - o) * math.exp(-(tb - ta) / TAU_OPEN)
    o = o * math.exp(-(tsw - ta) / TAU_CLOSE)
    return 1.0 - (1.0 - o) * math.exp(-(tb - tsw) / TAU_OPEN)


@njit(cache=True)
def _integrate(xa, h, p, T0, t_rev0):
    """Integrate the damper over the fine grid t_i = i*h, x_a given.

    p: k_t, k_c, play, c1r, vkr, c2r, c1c, vkc, c2c, f_c, v_s, f_gas, k_gas,
       fsd_on, t_open, fr_fsd, pos_on, x_h, fr_pos, kappa, C_th, G_th, T_amb
    Returns F (spring force), x_p, v_p, T, s (valve factor).
    """
    n = xa.size
    F = np.empty(n)
    xp = np.empty(n)
    vp = np.empty(n)
    T = np.empty(n)
    S = np.empty(n)
    fsd_on = p[13] > 0.5
    t_open = p[14]
    fr_fsd = p[15]
    pos_on = p[16] > 0.5
    x_h = p[17]
    fr_pos = p[18]
    kappa = p[19]
    cth = p[20]
    gth = p[21]
    tamb = p[22]
    # initial equilibrium at rest: f_gas + k_gas x = F_s(x_a0 - x)
    if p[11] == 0.0 and xa[0] == 0.0:
        xp[0] = 0.0
    else:
        lo = -0.5
        hi = 0.5
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            fsp, _d = _spring(xa[0] - mid, p[0], p[1], p[2])
            if p[11] + p[12] * mid - fsp > 0.0:
                hi = mid
            else:
                lo = mid
        xp[0] = 0.5 * (lo + hi)
    F[0], _d = _spring(xa[0] - xp[0], p[0], p[1], p[2])
    vp[0] = 0.0
    T[0] = T0
    S[0] = 1.0
    o = 0.0
    t_rev = t_rev0
    armed = False
    vdir = 0.0
    for i in range(1, n):
        t_old = (i - 1) * h
        t_new = i * h
        if i == 1:
            xb = xp[0]
            hh = h
            xpred = xp[0]
        else:
            xb = (4.0 * xp[i - 1] - xp[i - 2]) / 3.0
            hh = 2.0 * h / 3.0
            xpred = 2.0 * xp[i - 1] - xp[i - 2]
        s = 1.0
        o_new = o
        if fsd_on:
            o_new = _o_adv(o, t_old, t_new, t_rev + t_open)
            s *= 1.0 - (1.0 - fr_fsd) * o_new
        if pos_on:
            u = (abs(xpred) - x_h + W_POS) / (2.0 * W_POS)
            if u < 0.0:
                u = 0.0
            elif u > 1.0:
                u = 1.0
            s *= 1.0 - (1.0 - fr_pos) * u * u * (3.0 - 2.0 * u)
        if kappa != 0.0:
            s *= 1.0 - kappa * (T[i - 1] - T_REF)
        v0 = vp[i - 1] if i == 1 else 2.0 * vp[i - 1] - vp[i - 2]
        v = _solve_v(v0, s, xb, hh, xa[i], p)
        xp[i] = xb + hh * v
        vp[i] = v
        F[i], _d = _spring(xa[i] - xp[i], p[0], p[1], p[2])
        S[i] = s
        # FSD reversal detection (sign change after arming)
        if fsd_on:
            vprev = vp[i - 1]
            if armed and v * vdir <= 0.0:
                # the flow in the armed direction stops (or reverses); with
                # free play v sits at exactly 0 in the dead zone
                tz = t_old + h * vprev / (vprev - v)
                o_z = _o_adv(o, t_old, tz, t_rev + t_open)
                t_rev = tz
                o_new = _o_adv(o_z, tz, t_new, t_rev + t_open)
                armed = False
            if abs(v) > V_ARM:
                armed = True
                vdir = 1.0 if v > 0.0 else -1.0
            o = o_new
        # heat balance
        fl, _dl = _law(v, p[3], p[4], p[5], p[6], p[7], p[8])
        ff = p[9] * (2.0 / math.pi) * math.atan(v / p[10])
        pw = (s * fl + ff) * v
        T[i] = T[i - 1] + h * (pw - gth * (T[i - 1] - tamb)) / cth
    return F, xp, vp, T, S


# --------------------------------------------------------------------------
# one test, noise free

def _params(base: dict, truth: dict, thermal: dict) -> np.ndarray:
    if ("t_open" in truth) and ("x_h" in truth):
        raise ValueError("fsd (t_open) and position by-pass (x_h) together")
    ks = base["k_s"]
    kt = truth.get("k_t", ks)
    kc = truth.get("k_c", ks)
    fr = truth.get("force_ratio", 1.0)
    return np.array([
        kt, kc, truth.get("play", 0.0),
        base["c1_rebound"], base["v_knee_rebound"], base["c2_rebound"],
        base["c1_compression"], base["v_knee_compression"], base["c2_compression"],
        truth.get("f_c", 0.0), V_S, truth.get("f_gas", 0.0), truth.get("k_gas", 0.0),
        1.0 if "t_open" in truth else 0.0, truth.get("t_open", 0.0), fr,
        1.0 if "x_h" in truth else 0.0, truth.get("x_h", 1.0), fr,
        truth.get("kappa", 0.0),
        thermal["C_th"], thermal["G_th"], thermal["T_amb"],
    ], dtype=np.float64)


def simulate_test(test: dict, base: dict, truth: dict, thermal: dict,
                  T0: float, substeps: int | None = None) -> dict:
    """Noise-free run of one test.  Returns sample times, true displacement,
    the force the load cell reports (mass and delay included, no offset or
    noise), the oil temperature, and the end temperature."""
    fs = test["fs"]
    m = substeps if substeps is not None else int(math.ceil(1.0 / (fs * H_TARGET)))
    h = 1.0 / (fs * m)
    dur = 2 * T_REST + test["cycles"] / test["frequency"]
    nsamp = int(math.ceil(dur * fs)) + 1
    ts = np.arange(nsamp) / fs
    # The fine grid is shifted so that every delayed sample instant t_k - delay
    # is a grid point: no interpolation of the force across kinks.
    delay = float(truth.get("delay", 0.0))
    kshift = int(math.floor(delay * fs + 1e-9))
    frac = delay - kshift / fs                    # in [0, 1/fs)
    nfine = (nsamp - 1) * m + 1
    tf = -frac + np.arange(nfine) * h
    xa, _va, aa = _drive(tf, test["amplitude"], test["frequency"], test["cycles"], T_REST)
    p = _params(base, truth, thermal)
    F, xp, vp, T, S = _integrate(xa, h, p, T0, T_REST + frac)
    fcell = F + truth.get("mass", 0.0) * aa
    # sample k sees fine index (k - kshift) * m; before the grid: at rest
    idx = (np.arange(nsamp) - kshift) * m
    fmeas = np.where(idx >= 0, fcell[np.clip(idx, 0, nfine - 1)], fcell[0])
    x_true, _v, _a = _drive(ts, test["amplitude"], test["frequency"], test["cycles"], T_REST)
    tq = np.interp(ts, tf, T)
    return {
        "t": ts, "x": x_true, "force": fmeas, "T": tq,
        "x_p": np.interp(ts, tf, xp), "v_p": np.interp(ts, tf, vp), "s": np.interp(ts, tf, S),
        "T_end": float(T[-1]), "h": h,
        "power": float(np.mean((F[1:] * np.diff(xa)) / h)),
    }


# --------------------------------------------------------------------------
# campaigns

last_base: dict = {}
last_nuisance: dict = {}


def _nuisance(rng: np.random.Generator) -> dict:
    return {
        "zero_offset": float(rng.choice([-1.0, 1.0]) * rng.uniform(150.0, 400.0)),
        "C_th": float(rng.uniform(2.5e3, 3.5e3)),
        "G_th": float(rng.uniform(5.0, 10.0)),
        "T_amb": float(273.15 + rng.uniform(19.5, 20.5)),
    }


def _fmt(col: np.ndarray, dec: int) -> list[str]:
    return np.char.replace(np.char.mod(f"%.{dec}f", col), ".", ",").tolist()


def _write_csv(path: Path, t, x_mm, f_n, temp_c) -> None:
    cols = [_fmt(t, 7), _fmt(x_mm, 3), _fmt(f_n, 2), _fmt(temp_c, 2)]
    lines = [";".join(r) for r in zip(*cols)]
    text = "time [s];displacement [mm];force [N];temperature [°C]\n" + "\n".join(lines) + "\n"
    path.write_text(text, encoding="utf-8")


def write_campaign_with_base(folder: Path, truth: dict, seed: int,
                             base: dict | None = None) -> tuple[Path, dict]:
    """Write one file per test of PROGRAMME into ``folder``; return
    (folder, base).  The base is drawn from the seed's rng when not given."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    if base is None:
        base = draw_base(rng)
    base = dict(base)
    nz = _nuisance(rng)
    T = nz["T_amb"]
    zfile = 0.0
    records = []
    for i, test in enumerate(PROGRAMME, 1):
        r = simulate_test(test, base, truth, nz, T)
        T = nz["T_amb"] + (r["T_end"] - nz["T_amb"]) * math.exp(-PAUSE * nz["G_th"] / nz["C_th"])
        zfile += rng.normal(0.0, 8.0)
        drift = rng.normal(0.0, 4.0)
        t = r["t"]
        peak = float(np.max(np.abs(r["force"])))
        sig = max(0.003 * peak, 3.0)
        f = r["force"] + nz["zero_offset"] + zfile + drift * t / t[-1] + rng.normal(0.0, sig, t.size)
        f = np.round(f / F_LSB) * F_LSB
        x = np.round((r["x"] + rng.normal(0.0, 2e-6, t.size)) / X_LSB) * X_LSB
        temp = np.round((r["T"] - 273.15 + rng.normal(0.0, 0.03, t.size)) / T_LSB) * T_LSB
        name = _file_name(i, test)
        _write_csv(folder / name, t, x * 1e3, f, temp)
        records.append({"file": name, "peak_force": peak, "noise_sigma": sig,
                        "T_start": float(r["T"][0]), "T_end": r["T_end"],
                        "power": r["power"]})
    last_base.clear()
    last_base.update(base)
    last_nuisance.clear()
    last_nuisance.update(nz)
    last_nuisance["files"] = records
    return folder, base


def write_campaign(folder: Path, truth: dict, seed: int, base: dict | None = None) -> Path:
    """Write a campaign; the base used is left in ``last_base``."""
    return write_campaign_with_base(folder, truth, seed, base)[0]


# --------------------------------------------------------------------------
# checks

_CHECK_BASE = {
    "k_s": 12e6, "c1_rebound": 300e3, "v_knee_rebound": 0.03, "c2_rebound": 20e3,
    "c1_compression": 220e3, "v_knee_compression": 0.04, "c2_compression": 30e3,
}
_CHECK_THERMAL = {"C_th": 3e3, "G_th": 8.0, "T_amb": 293.15}


def convergence_check(verbose: bool = False) -> float:
    """Max over tests and two effect sets of max|F_h - F_h/2| / max|F_h|."""
    truths = [
        {"t_open": 0.5, "force_ratio": 0.4, "play": 0.25e-3, "f_c": 400.0, "mass": 35.0,
         "delay": 0.005, "kappa": 0.01, "k_gas": 20e3, "k_t": 5e6, "k_c": 12e6},
        {"x_h": 0.035, "force_ratio": 0.4, "play": 0.2e-3, "f_c": 300.0, "kappa": 0.01},
    ]
    worst = 0.0
    for truth in truths:
        for test in PROGRAMME:
            m = int(math.ceil(1.0 / (test["fs"] * H_TARGET)))
            a = simulate_test(test, _CHECK_BASE, truth, _CHECK_THERMAL, 300.0, m)
            b = simulate_test(test, _CHECK_BASE, truth, _CHECK_THERMAL, 300.0, 2 * m)
            e = float(np.max(np.abs(a["force"] - b["force"])) / np.max(np.abs(a["force"])))
            if verbose:
                print(f"{test['purpose']:<22s} A={test['amplitude']*1e3:5.1f} mm "
                      f"f={test['frequency']:6.3f} Hz  rel diff {e:.2e}")
            worst = max(worst, e)
    return worst


def maxwell_check(verbose: bool = False) -> float:
    """Linear law (c1 = c2), series k_s, steady sine: force amplitude vs
    A k c w / sqrt(k^2 + (c w)^2).  Returns the max relative error."""
    worst = 0.0
    for ks, c, amp, f in [(10e6, 200e3, 1e-3, 10.0), (5e6, 150e3, 2e-3, 15.0),
                          (20e6, 400e3, 20e-3, 0.8), (8e6, 30e3, 5e-3, 5.0)]:
        base = {"k_s": ks, "c1_rebound": c, "v_knee_rebound": 0.03, "c2_rebound": c,
                "c1_compression": c, "v_knee_compression": 0.03, "c2_compression": c}
        test = {"amplitude": amp, "frequency": f, "cycles": 10, "fs": _fs_for(f)}
        r = simulate_test(test, base, {}, _CHECK_THERMAL, 293.15)
        w = 2 * math.pi * f
        # steady cycles 3..8 (after fade-in and the Maxwell transient)
        t0 = T_REST + 3.0 / f
        t1 = T_REST + 8.0 / f
        sel = (r["t"] >= t0) & (r["t"] < t1)
        tt = r["t"][sel] - T_REST
        ff = r["force"][sel]
        mat = np.column_stack([np.sin(w * tt), np.cos(w * tt), np.ones_like(tt)])
        a_s, a_c, _c0 = np.linalg.lstsq(mat, ff, rcond=None)[0]
        amp_num = math.hypot(a_s, a_c)
        amp_th = amp * ks * c * w / math.sqrt(ks**2 + (c * w) ** 2)
        e = abs(amp_num / amp_th - 1.0)
        if verbose:
            print(f"k={ks:.1e} c={c:.1e} A={amp*1e3:.1f} mm f={f} Hz: "
                  f"{amp_num:.2f} N vs {amp_th:.2f} N, rel err {e:.2e}")
        worst = max(worst, e)
    return worst


if __name__ == "__main__":  # pragma: no cover
    print(programme_table())
    print("maxwell", maxwell_check(True))
    print("convergence", convergence_check(True))
