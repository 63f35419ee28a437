"""An independent damper test bench for the diagnosis tests.

Nothing here comes from ``bench.virtual``, ``bench.plan`` or the compiled kernel: the test
programme, the drive, the damper, the measurement chain and the files are written again, in
another way, so that the diagnosis is checked on data it was not built around.

* **Programme**: 15 tests of my own choosing (not a preset) from 0.08 to 15 Hz and 0.5 to
  45 mm, sampled at 400, 1000 or 2500 Hz by frequency, 3 to 6 cycles with a *linear*
  amplitude ramp over the first cycle and 0.5 s at rest before and after (the virtual bench
  ramps with a raised cosine), one 30-cycle hot run.
* **Damper**: series spring (tension/compression stiffness, free play as a dead zone) in
  series with the piston node, where the bilinear law (scaled by the valves and by the oil
  temperature), a dry friction ``f_c tanh(v / 1 mm/s)`` (the kernel uses an algebraic
  sigmoid) and a gas spring act.  The piston velocity at the end of each sub-step solves the
  trapezoidal (Crank-Nicolson) balance

      F_s(x(t1) - x_d0 - h (v0 + v1) / 2) = F_n(v1, x_d0 + h (v0 + v1) / 2)

  by safeguarded Newton on a monotone scalar function; sub-steps of at most 1 ms on the
  analytic drive (not on interpolated samples).  FSD by-pass: a reservoir that empties over
  ``t_open`` of stroke in one direction and refills when the speed changes sign; the
  by-pass opens when it is empty with a 30 ms first-order lag.  Position by-pass: a cubic
  smoothstep over 2 mm centred on ``x_h`` of the piston position.  Thermal fade: the law times
  ``1 - kappa (T - 293.15 K)``, T from a lumped thermal mass heated by the dissipated power
  (and written as the temperature channel).
* **Measurement**: what the load cell sees (the damper's force plus the moving mass times the
  analytic acceleration) delayed as a whole by interpolation on the fine grid (the channel
  delay), one load-cell offset per campaign plus a drift per file, Gaussian noise and
  quantisation, written as one CSV file per test in kN and mm.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

T_REF = 293.15
BASE = {"k_s": 8e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
        "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3}


@dataclass(frozen=True)
class Stroke:
    name: str
    amplitude: float   # m
    frequency: float   # Hz
    cycles: int        # including the ramp cycle
    rate: float        # Hz sampling


def programme() -> list[Stroke]:
    """Fifteen tests: a small-stroke ladder, large slow strokes, a constant-speed sweep, small
    fast cycles up to 15 Hz, strokes above and below a 30 mm by-pass, a hot run."""
    rows = [("small-0.5hz", 3e-3, 0.53, 3), ("small-2hz", 3e-3, 2.1, 4),
            ("small-4hz", 3e-3, 4.2, 5), ("small-6hz", 3e-3, 6.4, 5),
            ("large-0.08hz", 30e-3, 0.08, 3), ("large-0.3hz", 30e-3, 0.3, 3),
            ("large-0.8hz", 30e-3, 0.8, 4),
            ("speed25-0.4hz", 25e-3 / (2 * math.pi * 0.4), 0.4, 3),
            ("speed25-1.2hz", 25e-3 / (2 * math.pi * 1.2), 1.2, 4),
            ("speed25-2.5hz", 25e-3 / (2 * math.pi * 2.5), 2.5, 5),
            ("fast-8hz", 1.2e-3, 8.0, 6), ("fast-15hz", 0.6e-3, 15.0, 6),
            ("stroke-45mm", 45e-3, 0.12, 3), ("stroke-20mm", 20e-3, 0.25, 3),
            ("hot-run", 20e-3, 1.2, 30)]
    out = []
    for name, a, f, n in rows:
        rate = 400.0 if f < 1.0 else (1000.0 if f <= 5.0 else 2500.0)
        out.append(Stroke(name, a, f, n, rate))
    return out


def drive(s: Stroke, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x, v, a of a sine whose amplitude grows linearly over the first cycle, 0.5 s at rest
    before and after."""
    w = 2 * math.pi * s.frequency
    T = 1.0 / s.frequency
    tau = t - 0.5
    on = (tau >= 0) & (tau <= s.cycles * T)
    g = np.clip(tau / T, 0.0, 1.0)          # amplitude envelope
    dg = np.where((tau > 0) & (tau < T), 1.0 / T, 0.0)
    sn, cs = np.sin(w * tau), np.cos(w * tau)
    x = np.where(on, s.amplitude * g * sn, 0.0)
    v = np.where(on, s.amplitude * (dg * sn + g * w * cs), 0.0)
    a = np.where(on, s.amplitude * (2 * dg * w * cs - g * w * w * sn), 0.0)
    return x, v, a


@njit(cache=True)
def _law(v, c1r, vkr, c2r, c1c, vkc, c2c):
    """Asymmetric bilinear law, its slope."""
    if v >= 0:
        return (c1r * v, c1r) if v <= vkr else (c1r * vkr + c2r * (v - vkr), c2r)
    return (c1c * v, c1c) if v >= -vkc else (-c1c * vkc + c2c * (v + vkc), c2c)


@njit(cache=True)
def _smoothstep(u):
    if u <= 0.0:
        return 0.0
    if u >= 1.0:
        return 1.0
    return u * u * (3.0 - 2.0 * u)


@njit(cache=True)
def _spring(u, kt, kc, play):
    """The series spring with its dead zone, force and slope (written again here, not the
    kernel's spring_eval: this bench imports nothing of the code it checks)."""
    if u > play:
        return kt * (u - play), kt
    if u < -play:
        return kc * (u + play), kc
    return 0.0, 0.0


@njit(cache=True)
def _integrate(xf, h, law, kt, kc, play, fc, veps, kgas, fgas, kappa, t_open, fsd_r, x_h,
               pos_r, tau_v, v_rev, temp0, heat_capacity, heat_transfer):
    """The sub-step loop of :func:`damper_force` (``t_open`` or ``x_h`` <= 0: no such valve);
    compiled so that a campaign takes a tenth of a second, not seconds (the arithmetic is
    the loop's, line by line)."""
    c1r, vkr, c2r, c1c, vkc, c2c = law[0], law[1], law[2], law[3], law[4], law[5]
    xd, v0, q, sv, dirn, temp = 0.0, 0.0, 0.0, 0.0, 0.0, temp0
    armed = False
    F = np.zeros(len(xf))
    T = np.full(len(xf), temp0)
    for i in range(1, len(xf)):
        x1 = xf[i]
        scale = 1.0 - kappa * (temp - T_REF)
        if t_open > 0:
            scale *= 1.0 - sv * (1.0 - fsd_r)
        if x_h > 0:
            scale *= 1.0 - _smoothstep((abs(xd) - x_h) / 2e-3 + 0.5) * (1.0 - pos_r)
        # G(v1) = F_s - F_n, decreasing in v1; Newton with a bracket
        lo, hi = -10.0, 10.0
        v1 = v0
        for _ in range(60):
            xm = xd + 0.5 * h * (v0 + v1)
            fs, ks = _spring(x1 - xm, kt, kc, play)
            fl, cl = _law(v1, c1r, vkr, c2r, c1c, vkc, c2c)
            th = math.tanh(v1 / veps)
            fn = scale * fl + fc * th + fgas + kgas * xm
            dn = scale * cl + fc * (1.0 - th * th) / veps + kgas * 0.5 * h
            G = fs - fn
            dG = -ks * 0.5 * h - dn
            if G > 0:
                lo = v1
            else:
                hi = v1
            step = -G / dG
            w = v1 + step
            if not (lo < w < hi):
                w = 0.5 * (lo + hi)
            if abs(w - v1) < 1e-13 + 1e-10 * abs(v1):
                v1 = w
                break
            v1 = w
        xd_new = xd + 0.5 * h * (v0 + v1)
        F[i] = _spring(x1 - xd_new, kt, kc, play)[0]
        # valves and heat, from what happened over the sub-step
        if t_open > 0:
            # the reservoir refills when the speed changes sign (seed 000): the first stroke
            # from rest once past v_rev; then when the speed reaches zero (or crosses it,
            # before the stroke has passed v_rev: noise at rest)
            if dirn == 0.0:
                if abs(v1) > v_rev:
                    dirn, q, armed = (1.0 if v1 > 0 else -1.0), 0.0, True
            elif dirn * v1 < -1e-6 or (armed and dirn * v1 <= 1e-6):  # (round-off at rest)
                dirn, q, armed = -dirn, 0.0, abs(v1) > v_rev
            else:
                q += h / t_open
                armed = armed or dirn * v1 > v_rev
            target = 1.0 if q >= 1.0 else 0.0
            sv = target + (sv - target) * math.exp(-h / tau_v)
        # the temperature channel is written in every test
        power = (scale * _law(0.5 * (v0 + v1), c1r, vkr, c2r, c1c, vkc, c2c)[0]) * 0.5 * (v0 + v1)
        temp += h * (power - heat_transfer * (temp - temp0)) / heat_capacity
        T[i] = temp
        xd, v0 = xd_new, v1
    return F, T


def damper_force(s: Stroke, p: dict, h_max: float = 1e-3, temp0: float = T_REF,
                 heat_capacity: float = 2500.0, heat_transfer: float = 2.0):
    """Simulate the damper (see the module docstring) on the samples of test ``s``.
    Returns (t, x, F at the sample times, temperature [K] at the sample times, and the fine
    grid's t and F for a channel delay)."""
    n = int(round((s.cycles / s.frequency + 1.0) * s.rate)) + 1
    t = np.arange(n) / s.rate
    sub = max(1, int(math.ceil((1.0 / s.rate) / h_max)))
    tf = np.arange((n - 1) * sub + 1) / (s.rate * sub)
    xf, _, _ = drive(s, tf)
    h = 1.0 / (s.rate * sub)
    t_open = p.get("t_open")
    x_h = p.get("x_h")
    law = np.array([p["c1_rebound"], p["v_knee_rebound"], p["c2_rebound"],
                    p["c1_compression"], p["v_knee_compression"], p["c2_compression"]])
    F, T = _integrate(xf, h, law, p.get("k_t", p["k_s"]), p.get("k_c", p["k_s"]),
                      p.get("play", 0.0), p.get("f_c", 0.0), 1e-3, p.get("k_gas", 0.0),
                      p.get("f_gas", 0.0), p.get("kappa", 0.0), t_open or 0.0,
                      p.get("force_ratio", 1.0) if t_open else 1.0,
                      x_h if x_h is not None else 0.0,
                      p.get("force_ratio", 1.0) if x_h is not None else 1.0,
                      0.03, 1e-3, temp0, heat_capacity, heat_transfer)
    return t, F[::sub], T[::sub], tf, F


def measure(s: Stroke, p: dict, rng: np.random.Generator, offset: float,
            h_max: float = 1e-3, temp0: float = T_REF) -> dict:
    """The recorded channels of test ``s``: displacement [m], force [N], temperature [K]
    (the oil at ``temp0`` when the test starts)."""
    t, F, T, tf, Ff = damper_force(s, p, h_max=h_max, temp0=temp0)
    x, _, a = drive(s, t)
    mass, delay = p.get("mass", 0.0), p.get("delay", 0.0)
    if delay:
        # the channel delays what the load cell sees: the damper's force and the moving
        # mass's together (the mass sits between the load cell and the damper)
        seen = Ff + mass * drive(s, tf)[2]
        F = np.interp(t - delay, tf, seen, left=seen[0])
    else:
        F = F + mass * a
    peak = float(np.max(np.abs(F)))
    F = F + offset + rng.normal(0.0, 0.003 * peak, len(t))
    F = np.round(F / 2.0) * 2.0                        # 2 N quantum
    xm = x + rng.normal(0.0, 2e-6, len(t))
    xm = np.round(xm / 1e-6) * 1e-6                    # 1 um quantum
    Tm = T + rng.normal(0.0, 0.05, len(t))
    return {"t": t, "x": xm, "force": F, "temperature": Tm}


def write_campaign(folder: Path, truth: dict, seed: int, h_max: float = 1e-3,
                   tests: list[Stroke] | None = None, temp0: float = T_REF) -> Path:
    """One CSV per test in ``folder`` (time [s], displacement [mm], force [kN], temperature
    [degC]); the load-cell offset is drawn once, with a small drift per file; each test starts
    with the oil at ``temp0`` [K]."""
    rng = np.random.default_rng(seed)
    p = {**BASE, **truth}
    offset = float(rng.uniform(-300.0, 300.0))
    folder.mkdir(parents=True, exist_ok=True)
    for i, s in enumerate(tests or programme()):
        m = measure(s, p, rng, offset + float(rng.normal(0.0, 5.0)), h_max=h_max, temp0=temp0)
        rows = np.column_stack([m["t"], 1e3 * m["x"], 1e-3 * m["force"],
                                m["temperature"] - 273.15])
        path = folder / f"{i + 1:02d}_{s.name}.csv"
        with open(path, "w") as fh:
            fh.write("time [s],displacement [mm],force [kN],temperature [degC]\n")
            np.savetxt(fh, rows, delimiter=",", fmt=["%.5f", "%.4f", "%.5f", "%.2f"])
    return folder
