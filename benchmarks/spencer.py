"""Spencer's MR model: the compiled kernel against a straightforward reference, scipy's Radau
on the same equations (rtol 1e-8), on a 30 s sine test (10 mm, 1 Hz) sampled as labs record
it (100 Hz, 1 kHz).  Prints JSON: seconds per test (best of 5, after the JIT), the reference's
seconds and the NRMSE between them; and a pre-yield branch 100 times stiffer (the kernel's
cost must not follow it).

    python benchmarks/spencer.py
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from dampfit import models

MR = {"alpha_sp": 6e4, "c0_sp": 2.5e3, "k0_sp": 4e3, "c1_sp": 3e4, "a_sp": 300.0,
      "gamma_sp": 3.6e6, "beta_ratio_sp": 1.0, "n_sp": 2.0, "k1": 500.0}
STIFF = {**MR, "alpha_sp": 6e6, "gamma_sp": 3.6e10}


def radau(p, t, X=0.01, f=1.0):
    """The reference: (y, z) by solve_ivp Radau, F = c1 y' + k1 x."""
    om = 2 * np.pi * f
    al, c0, k0, c1 = p["alpha_sp"], p["c0_sp"], p["k0_sp"], p["c1_sp"]
    A, g, n, b = p["a_sp"], p["gamma_sp"], p["n_sp"], p["beta_ratio_sp"] * p["gamma_sp"]

    def rhs(tt, s):
        y, z = s
        x, v = X * np.sin(om * tt), X * om * np.cos(om * tt)
        yd = (al * z + c0 * v + k0 * (x - y)) / (c0 + c1)
        wd = v - yd
        return [yd, -g * abs(wd) * z * abs(z) ** (n - 1) - b * wd * abs(z) ** n + A * wd]

    sol = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], method="Radau", t_eval=t, rtol=1e-8,
                    atol=1e-12)
    y, z = sol.y
    x, v = X * np.sin(om * t), X * om * np.cos(om * t)
    return c1 * (al * z + c0 * v + k0 * (x - y)) / (c0 + c1) + p["k1"] * x


def best_of(fn, repeat=5):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    out = {"benchmark": "spencer", "test": "30 s sine, 10 mm, 1 Hz", "runs": []}
    for name, p in (("spencer", MR), ("spencer, pre-yield 100x stiffer", STIFF)):
        for fs in (100.0, 1000.0):
            t = np.arange(0, 30.0 + 0.5 / fs, 1.0 / fs)
            x = 0.01 * np.sin(2 * np.pi * t)
            models.simulate("spencer", p, t, x)
            el = best_of(lambda p=p, t=t, x=x: models.simulate("spencer", p, t, x))
            t0 = time.perf_counter()
            ref = radau(p, t)
            el_ref = time.perf_counter() - t0
            F = models.simulate("spencer", p, t, x)
            m = t > 1.0
            err = float(np.sqrt(np.mean((F[m] - ref[m]) ** 2) / np.mean(ref[m] ** 2)))
            out["runs"].append({"model": name, "sample_rate_hz": fs, "kernel_s": el,
                                "reference_s": el_ref, "speedup": el_ref / el,
                                "nrmse_vs_reference": err})
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
