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

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from dampfit import models
from dampfit.models.reference import spencer_sine_reference
from simulate import best_of  # the benchmarks' own timing helper

MR = {"alpha_sp": 6e4, "c0_sp": 2.5e3, "k0_sp": 4e3, "c1_sp": 3e4, "a_sp": 300.0,
      "gamma_sp": 3.6e6, "beta_ratio_sp": 1.0, "n_sp": 2.0, "k1": 500.0}
STIFF = {**MR, "alpha_sp": 6e6, "gamma_sp": 3.6e10}


def main() -> None:
    out = {"benchmark": "spencer", "test": "30 s sine, 10 mm, 1 Hz", "runs": []}
    for name, p in (("spencer", MR), ("spencer, pre-yield 100x stiffer", STIFF)):
        for fs in (100.0, 1000.0):
            t = np.arange(0, 30.0 + 0.5 / fs, 1.0 / fs)
            x = 0.01 * np.sin(2 * np.pi * t)
            models.simulate("spencer", p, t, x)
            el = best_of(lambda p=p, t=t, x=x: models.simulate("spencer", p, t, x), 5)
            t0 = time.perf_counter()
            ref = spencer_sine_reference(p, t, rtol=1e-8, atol=1e-12, max_step=np.inf)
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
