"""Simulation throughput: compiled kernel vs plain numpy/scipy references.

Prints JSON: samples per second for ``maxwell`` and ``ifsd`` on a 10^6-sample drive at 1 kHz
(after JIT warm-up, best of 3), the per-call cost of ``Stepper.step()``, and the speed-up over
the references of ``models.reference`` (scipy Radau for maxwell, a pure-Python backward-Euler
loop for ifsd), timed on a shorter stretch of the same drive and scaled per sample.

    python benchmarks/simulate.py [--samples N]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from dampfit import models
from dampfit.models.reference import ifsd_reference, maxwell_reference

PARAMS = {"k_s": 9e6, "c1_rebound": 260e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
          "c1_compression": 240e3, "v_knee_compression": 0.033, "c2_compression": 19e3}
FSD = {"t_open": 0.4, "force_ratio": 0.35}


def drive(n: int, rate: float = 1000.0):
    """A yaw-damper-like drive: small fast cycles on top of large slow strokes."""
    t = np.arange(n) / rate
    x = 2.5e-3 * np.sin(2 * np.pi * 1.91 * t) + 0.02 * np.sin(2 * np.pi * 0.0637 * t)
    return t, x


def best_of(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--reference-samples", type=int, default=8_000)
    args = ap.parse_args()
    t, x = drive(args.samples)
    out = {"benchmark": "simulate", "samples": args.samples, "sample_rate_hz": 1000.0,
           "python": platform.python_version(), "machine": platform.machine(),
           "cpus": os.cpu_count(), "models": {}}
    nref = args.reference_samples
    for name, params, ref in [("maxwell", PARAMS, maxwell_reference),
                              ("ifsd", {**PARAMS, **FSD}, ifsd_reference)]:
        t0 = time.perf_counter()
        models.simulate(name, params, t[:1000], x[:1000])
        warm = time.perf_counter() - t0
        el = best_of(lambda name=name, params=params: models.simulate(name, params, t, x))
        # the reference once: timed and kept (it is the slow part of this script)
        t0 = time.perf_counter()
        ref_short = ref(params, t[:nref], x[:nref])
        el_ref = time.perf_counter() - t0
        fast_short = models.simulate(name, params, t[:nref], x[:nref])
        err = float(np.sqrt(np.mean((fast_short - ref_short) ** 2) / np.mean(ref_short ** 2)))
        per_sample = el / args.samples
        per_sample_ref = el_ref / nref
        out["models"][name] = {
            "samples_per_s": args.samples / el,
            "seconds": el,
            "first_call_s_incl_jit_or_cache_load": warm,
            "internal_step_s": models.internal_step(models.get_model(name).compile(params)),
            "reference": ref.__name__,
            "reference_samples_per_s": 1.0 / per_sample_ref,
            "speedup_vs_reference": per_sample_ref / per_sample,
            "nrmse_vs_reference": err,
        }
    # the cost must not depend on how stiff the damper is: a c2 of 100 N s/m (tau = 11 us)
    # and a series stiffness of 2e9 N/m (tau = 11 us) against the typical maxwell, and a
    # dry-friction device (a kN of friction, no viscous law to speak of)
    stiff = {"typical": ("maxwell", PARAMS),
             "c2_100": ("maxwell", {**PARAMS, "c2_rebound": 100.0, "c2_compression": 100.0}),
             "k_s_2e9": ("maxwell", {**PARAMS, "k_s": 2e9}),
             "friction_device": ("maxwell+friction", {**PARAMS, "c1_rebound": 50.0,
                                 "c2_rebound": 50.0, "c1_compression": 50.0,
                                 "c2_compression": 50.0, "f_c": 3000.0})}
    out["stiffness"] = {}
    for key, (name, params) in stiff.items():
        models.simulate(name, params, t[:1000], x[:1000])
        el = best_of(lambda name=name, params=params: models.simulate(name, params, t, x))
        out["stiffness"][key] = {"model": name, "samples_per_s": args.samples / el,
                                 "seconds": el}
    typ = out["stiffness"]["typical"]["seconds"]
    out["stiffness_worst_over_typical"] = max(v["seconds"] for v in out["stiffness"].values()) / typ
    # the FSD valve's sub-step only where it moves (kernel.FSD_SETTLED) against the valve's
    # sub-step in every interval (P_HSET = P_HINV, as before): a fit's evaluation of one test
    # at 100 points per cycle, 3 cycles, best of 20
    from dampfit.models import kernel as K
    from dampfit.models.simulation import Series, compiled, simulate_compiled

    out["ifsd_settled_valve"] = {}
    for f, amp in [(0.1, 0.04), (0.3, 0.03), (1.0, 0.01), (3.0, 0.003)]:
        tt = np.arange(0.0, 3.0 / f, 0.01 / f)
        ser = Series(tt, amp * np.sin(2 * np.pi * f * tt), None)
        row = {}
        for key, fixed in (("adaptive", False), ("fixed_step", True)):
            spec = compiled(models.get_model("ifsd"), {**PARAMS, **FSD})
            if fixed:
                spec.p[K.P_HSET] = spec.p[K.P_HINV]
            row[key + "_force"] = simulate_compiled(spec, ser)
            row[key + "_ms"] = 1e3 * best_of(lambda spec=spec, ser=ser: simulate_compiled(spec, ser),
                                             20)
        fa, ff = row.pop("adaptive_force"), row.pop("fixed_step_force")
        row["max_diff_over_peak"] = float(np.abs(fa - ff).max() / np.abs(ff).max())
        row["speedup"] = row["fixed_step_ms"] / row["adaptive_ms"]
        out["ifsd_settled_valve"][f"{f:g}Hz"] = row
    st = models.Stepper("maxwell", PARAMS)
    st.step(float(x[1]), 1e-3)
    nstep = 200_000
    xs = [float(v) for v in x[:nstep]]
    t0 = time.perf_counter()
    for xi in xs:
        st.step(xi, 1e-3)
    out["step_us_per_call"] = (time.perf_counter() - t0) / nstep * 1e6
    out["targets"] = {"maxwell_samples_per_s": 10e6, "ifsd_samples_per_s": 3e6,
                      "step_us_per_call": 5.0, "stiffness_worst_over_typical": 2.0}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
