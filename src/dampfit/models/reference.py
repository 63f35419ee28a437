r"""Plain, obviously-correct reference implementations (numpy/scipy, no numba).

They exist to check the compiled kernel and to measure its speed-up (benchmarks/simulate.py);
they are not used for work.

``maxwell_reference``: the massless Maxwell model written as an ODE for the piston position,

    x_d' = f_d^{-1}( k_s (x(t) - x_d) ),

with the exact inverse of the bilinear law, integrated by scipy's stiff ``Radau`` solver with
tight tolerances on the linearly interpolated drive.

``ifsd_reference``: a pure-Python loop, backward Euler with many sub-steps per sample and
``scipy.optimize.brentq`` for the implicit equation; the FSD valve follows the same rules as the
kernel (reservoir time since the last reversal, first-order opening).

``spencer_sine_reference``: Spencer's modified Bouc-Wen MR damper under a sine stroke, its two
states (y, z) written in time as in the paper and integrated by ``Radau`` (the kernel works
in w = x - y by TR-BDF2 instead).  ``spencer_input_reference``: the same with its control
input, its first-order filter a third state and alpha, c0, c1 affine in it (the paper's form).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from dampfit.models import laws


def bilinear_inverse(f, c1r, vkr, c2r, c1c, vkc, c2c):
    """Velocity at which the bilinear law gives force f (exact inverse)."""
    fr = c1r * vkr
    fc = -c1c * vkc
    if f >= 0.0:
        return f / c1r if f <= fr else vkr + (f - fr) / c2r
    return f / c1c if f >= fc else -vkc + (f - fc) / c2c


def _law_args(params):
    return (params["c1_rebound"], params["v_knee_rebound"], params["c2_rebound"],
            params["c1_compression"], params["v_knee_compression"], params["c2_compression"])


def maxwell_reference(params, t, x, rtol=1e-9, atol=1e-13):
    """Force of the bilinear Maxwell model by solve_ivp(Radau) (see module docstring)."""
    k = params["k_s"]
    args = _law_args(params)

    def rhs(tt, y):
        xi = np.interp(tt, t, x)
        return [bilinear_inverse(k * (xi - y[0]), *args)]

    sol = solve_ivp(rhs, (t[0], t[-1]), [x[0]], method="Radau", t_eval=t, rtol=rtol, atol=atol,
                    max_step=float(np.min(np.diff(t))))
    return k * (x - sol.y[0])


def ifsd_reference(params, t, x, substeps=8, v_reverse=1e-3):
    """Force of the ``ifsd`` model by backward Euler + brentq in pure Python."""
    k = params["k_s"]
    args = _law_args(params)
    t_open, ratio = params["t_open"], params["force_ratio"]
    tau = params.get("tau_valve", 0.03)
    xd, v, q, s, d = x[0], 0.0, 0.0, 0.0, 0.0
    out = np.empty(len(t))
    out[0] = 0.0
    for n in range(1, len(t)):
        h = (t[n] - t[n - 1]) / substeps
        for i in range(1, substeps + 1):
            xa = x[n - 1] + (x[n] - x[n - 1]) * i / substeps
            target = 1.0 if q >= 1.0 else 0.0
            s = target + (s - target) * np.exp(-h / tau)
            scale = 1.0 - s * (1.0 - ratio)

            def resid(vv, scale=scale, xa=xa, xd=xd, h=h):  # bound now (used in this step)
                return scale * laws.bilinear(vv, *args) - k * (xa - (xd + h * vv))

            lo, hi = -1.0, 1.0
            while resid(lo) > 0:
                lo *= 2
            while resid(hi) < 0:
                hi *= 2
            v = brentq(resid, lo, hi, xtol=1e-14)
            xd = xd + h * v
            # the speed changes direction: from rest past v_reverse, an armed stroke (|d| = 1,
            # its speed past v_reverse) when the speed reaches zero, one not yet armed
            # (|d| = 0.5) when it crosses zero
            sg = 0.0 if d == 0.0 else (1.0 if d > 0.0 else -1.0)
            if d == 0.0:
                rev = abs(v) > v_reverse
                nd = (1.0 if v > 0 else -1.0) if rev else 0.0
            elif (abs(d) == 1.0 and sg * v <= 1e-3 * v_reverse) or \
                    (abs(d) == 0.5 and sg * v < -1e-3 * v_reverse):
                rev, nd = True, (-sg if abs(v) > v_reverse else -0.5 * sg)
            else:
                rev, nd = False, (sg if sg * v > v_reverse else d)
            if rev:
                q, d = 0.0, nd
            elif d != 0.0:
                q, d = q + h / t_open, nd
        out[n] = k * (x[n] - xd)
    return out


def spencer_sine_reference(p, t, amplitude=0.01, frequency=1.0, rtol=1e-11, atol=1e-14,
                           max_step=1e-3):
    """Force [N] of Spencer's model for x = amplitude sin(2 pi frequency t) at the times t
    [s] (starting at rest, x = y = z = 0 at t = 0): F = c1 y' + k1 x,
    (c0 + c1) y' = alpha z + c0 x' + k0 (x - y), z' = -gamma |w'| z |z|^(n-1)
    - beta w' |z|^n + A w' with w = x - y and beta = beta_ratio_sp gamma; solve_ivp(Radau)
    with a dense solution (the parameter names of the ``spencer`` model, SI)."""
    om = 2 * np.pi * frequency
    X = amplitude
    al, c0, k0, c1 = p["alpha_sp"], p["c0_sp"], p["k0_sp"], p["c1_sp"]
    A, g, n = p["a_sp"], p["gamma_sp"], p["n_sp"]
    b = p["beta_ratio_sp"] * g

    def rhs(tt, s):
        y, z = s
        x, v = X * np.sin(om * tt), X * om * np.cos(om * tt)
        yd = (al * z + c0 * v + k0 * (x - y)) / (c0 + c1)
        wd = v - yd
        return [yd, -g * abs(wd) * z * abs(z) ** (n - 1) - b * wd * abs(z) ** n + A * wd]

    t = np.asarray(t, dtype=float)
    sol = solve_ivp(rhs, (0.0, float(t[-1])), [0.0, 0.0], method="Radau", dense_output=True,
                    rtol=rtol, atol=atol, max_step=max_step)
    y, z = sol.sol(t)
    x, v = X * np.sin(om * t), X * om * np.cos(om * t)
    return c1 * (al * z + c0 * v + k0 * (x - y)) / (c0 + c1) + p["k1"] * x


def spencer_input_reference(p, t, amplitude, frequency, command, rtol=1e-10, atol=1e-13,
                            max_step=2e-4):
    """Force [N] of Spencer's model with its control input for x = amplitude sin(2 pi
    frequency t) and the commanded input ``command(t)`` (A or V; starting at rest, x = y = z = 0
    and u = command(0) at t = 0): alpha, c0 and c1 affine in the filtered input u,
    u' = -eta (u - v) (eta = ``eta_sp``; 0: u = v), the rest as
    :func:`spencer_sine_reference`; solve_ivp(Radau) with a dense solution, the state
    (y, z, u).  A coefficient below 0 (c1 below 1 N s/m) is held there, as in the kernel."""
    om = 2 * np.pi * frequency
    X = amplitude
    k0, A, g, n = p["k0_sp"], p["a_sp"], p["gamma_sp"], p["n_sp"]
    b = p["beta_ratio_sp"] * g
    eta = p.get("eta_sp", 0.0)

    def coef(u):
        return (max(p["alpha_sp"] + p.get("alpha_b_sp", 0.0) * u, 0.0),
                max(p["c0_sp"] + p.get("c0_b_sp", 0.0) * u, 0.0),
                max(p["c1_sp"] + p.get("c1_b_sp", 0.0) * u, 1.0))

    def parts(tt, y, z, u):
        x, v = X * np.sin(om * tt), X * om * np.cos(om * tt)
        al, c0, c1 = coef(u if eta > 0 else command(tt))
        yd = (al * z + c0 * v + k0 * (x - y)) / (c0 + c1)
        return x, v, yd, c1

    def rhs(tt, s):
        y, z, u = s
        _, v, yd, _ = parts(tt, y, z, u)
        wd = v - yd
        return [yd, -g * abs(wd) * z * abs(z) ** (n - 1) - b * wd * abs(z) ** n + A * wd,
                -eta * (u - command(tt)) if eta > 0 else 0.0]

    t = np.asarray(t, dtype=float)
    sol = solve_ivp(rhs, (0.0, float(t[-1])), [0.0, 0.0, float(command(0.0))], method="Radau",
                    dense_output=True, rtol=rtol, atol=atol, max_step=max_step)
    out = np.empty_like(t)
    for i, (tt, (y, z, u)) in enumerate(zip(t, sol.sol(t).T)):
        x, _, yd, c1 = parts(tt, y, z, u)
        out[i] = c1 * yd + p["k1"] * x
    return out

