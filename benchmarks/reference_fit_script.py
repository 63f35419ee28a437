"""The straightforward reference for the whole ``dampfit fit`` command: a plain script a test
engineer would write.  It reads the campaign folder the virtual bench wrote (pandas, the
manifest's evaluated windows), decimates to 100 points per cycle, and fits the Maxwell model
with scipy ``least_squares`` (trust-region reflective, 2-point differences, x_scale="jac")
over the damper parameters plus one load-cell offset per test, around dampfit's compiled
simulation (one test after the other), from the same kind of starting values.  Prints JSON.

    python benchmarks/reference_fit_script.py CAMPAIGN_FOLDER
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

t_start = time.perf_counter()

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

from dampfit import models  # noqa: E402

NAMES = ["k_s", "c1_rebound", "v_knee_rebound", "c2_rebound", "c1_compression",
         "v_knee_compression", "c2_compression"]


def main(folder: Path) -> None:
    man = json.loads((folder / "manifest.json").read_text())
    tests = []
    for rec in man["tests"]:
        df = pd.read_csv(folder / rec["file"])
        t = df["time_s"].to_numpy()
        x = df["displacement_mm"].to_numpy() * 1e-3
        F = df["force_n"].to_numpy()
        a, b = rec["evaluated_s"]
        step = max(1, int(round(1.0 / (rec["frequency_hz"] * 100) / (t[1] - t[0]))))
        t, x, F = t[::step], x[::step], F[::step]
        mask = (t >= a) & (t <= b)
        w = 1.0 / (np.sqrt(np.mean(F[mask] ** 2)) * np.sqrt(mask.sum()))
        tests.append((t, x, F, mask, w, rec))
    # starting values: c from the peak force over the peak speed, k_s from the fastest test
    v = np.array([r["velocity_mms"] * 1e-3 for *_, r in tests])
    fpk = np.array([np.max(np.abs(F[m])) for _, _, F, m, _, _ in tests])
    slow = v < np.median(v)
    c1 = float(np.median(fpk[slow] / v[slow]))
    c2 = float(np.polyfit(v[~slow], fpk[~slow], 1)[0]) if (~slow).sum() > 1 else 0.1 * c1
    vk = float(np.median(fpk[slow]) / c1)
    x0 = [20e6, c1, vk, max(c2, 1e3), c1, vk, max(c2, 1e3)] + [0.0] * len(tests)
    model = models.get_model("maxwell")
    lo = [model.params[n].min for n in NAMES] + [-1e5] * len(tests)
    hi = [model.params[n].max for n in NAMES] + [1e5] * len(tests)
    x0 = [float(np.clip(x, a, b)) for x, a, b in zip(x0, lo, hi)]

    def resid(p):
        vals = dict(zip(NAMES, p[:len(NAMES)]))
        out = []
        for (t, x, F, m, w, _), off in zip(tests, p[len(NAMES):]):
            s = models.simulate(model, vals, t, x)
            out.append((s[m] + off - F[m]) * w)
        return np.concatenate(out)

    r = least_squares(resid, x0, bounds=(lo, hi), method="trf", jac="2-point", x_scale="jac",
                      max_nfev=1000)
    vals = dict(zip(NAMES, map(float, r.x[:len(NAMES)])))
    print(json.dumps({"params": vals, "nfev": int(r.nfev), "success": bool(r.success),
                      "cost": float(2 * r.cost), "seconds": time.perf_counter() - t_start}))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
