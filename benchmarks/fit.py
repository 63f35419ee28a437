"""Fit speed: ``maxwell`` and ``ifsd`` on the yaw-damper-full virtual campaign, against a
straightforward reference in the same run.

Reference: scipy ``least_squares`` (trust-region reflective, 2-point finite differences, bounds,
x_scale="jac") over the damper parameters plus one explicit load-cell offset per test, around a
plain single-threaded compiled simulation (``models.simulate`` one test after the other), on
the same decimated data, the same per-test weights and the same starting values.

Timed: dampfit's ``fitting.identify.identify`` (data prepared, starts from the data, fit,
metrics) and the reference, both after a warm-up of the JIT; plus the whole ``dampfit fit``
command (a subprocess: imports, reading 17 CSV files, conditioning, fit, JSON) side by side
with the whole reference script (``reference_fit_script.py``: pandas reading, the same fit with
scipy) on the same folder.

    python benchmarks/fit.py
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from dampfit import models
from dampfit.bench import writers, presets, virtual
from dampfit.bench.condition import condition_records
from dampfit.bench.record import RawRecord
from dampfit.fitting.identify import identify, prepare, starting_values

TRUTH = {"k_s": 8e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
         "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3}


def reference_fit(model_name: str, camp, h_max: float) -> dict:
    model = models.get_model(model_name)
    tests = prepare(camp, 100)
    start = {**model.defaults(), **starting_values(model, tests)}
    names = [p.name for p in model.params if p.vary]
    lo = [model.params[n].min for n in names] + [-1e5] * len(tests)
    hi = [model.params[n].max for n in names] + [1e5] * len(tests)
    x0 = [float(np.clip(start[n], model.params[n].min, model.params[n].max)) for n in names]
    x0 += [0.0] * len(tests)
    fixed = {p.name: p.value for p in model.params if not p.vary}

    def resid(x):
        vals = {**fixed, **dict(zip(names, x[:len(names)]))}
        out = []
        for ft, off in zip(tests, x[len(names):]):
            s = models.simulate(model, vals, ft.t, ft.x, h_max=h_max)
            out.append((s[ft.mask] + off - ft.force[ft.mask]) * ft.weight)
        return np.concatenate(out)

    t0 = time.perf_counter()
    r = least_squares(resid, x0, bounds=(lo, hi), method="trf", jac="2-point", x_scale="jac",
                      max_nfev=1000)
    el = time.perf_counter() - t0
    vals = dict(zip(names, r.x[:len(names)]))
    return {"seconds": el, "nfev": int(r.nfev), "cost": float(2 * r.cost),
            "values": vals, "success": bool(r.success)}


FLOOR = ("import numpy as np, pandas, scipy.optimize; from dampfit import models; "
         "m = models.get_model('maxwell'); "
         "t = np.linspace(0.0, 1.0, 200); "
         "models.simulate(m, m.defaults(), t, 0.01 * np.sin(6.0 * t))")


def main() -> None:
    plan = presets.preset("yaw-damper-full")
    out = {"benchmark": "fit", "cpus": os.cpu_count(), "campaign": plan.name,
           "tests": len(plan.tests), "models": {}}
    tmp = Path(tempfile.mkdtemp(prefix="dampfit-fit-bench-"))
    for name, extra in (("maxwell", {}), ("ifsd", {"t_open": 0.45, "force_ratio": 0.4})):
        truth = {**TRUTH, **extra}
        run = virtual.run_plan(plan, name, truth, virtual.DAQ(seed=2),
                               virtual.BenchTerms(offset=150.0))
        rec = RawRecord("virtual", run.t, {"displacement": run.x, "force": run.force,
                                           "temperature": run.temperature})
        camp = condition_records([rec])
        identify(camp, name, progress=False)  # warm-up (JIT caches, thread pool)
        t0 = time.perf_counter()
        res = identify(camp, name, progress=False)
        el = time.perf_counter() - t0
        rec_out = {"dampfit_seconds": el, "dampfit_nfev": res.nfev, "nrmse": res.metrics["nrmse"],
                   "method": res.method,
                   "max_rel_error_vs_truth": max(abs(res.values[k] / v - 1) for k, v in truth.items())}
        if name == "maxwell":
            ref = reference_fit(name, camp, res.h_max)
            rec_out["reference"] = {k: v for k, v in ref.items() if k != "values"}
            rec_out["reference"]["max_rel_error_vs_truth"] = max(
                abs(ref["values"][k] / v - 1) for k, v in truth.items())
            rec_out["speedup_vs_reference"] = ref["seconds"] / el
            folder = writers.write_campaign(run.campaign, tmp / "campaign", force=True)
            t0 = time.perf_counter()
            p = subprocess.run([sys.executable, "-m", "dampfit", "fit", str(folder), "--model",
                                "maxwell", "--json", str(tmp / "fit.json"), "--force", "--quiet"],
                               capture_output=True, text=True)
            rec_out["whole_command_seconds"] = time.perf_counter() - t0
            rec_out["whole_command_ok"] = p.returncode == 0
            # the whole reference script on the same folder (start-up, reading, fit)
            t0 = time.perf_counter()
            q = subprocess.run([sys.executable, str(Path(__file__).with_name(
                "reference_fit_script.py")), str(folder)], capture_output=True, text=True)
            rec_out["reference_script_seconds"] = time.perf_counter() - t0
            if q.returncode == 0:
                got = json.loads(q.stdout)["params"]
                rec_out["reference_script_max_rel_error_vs_truth"] = max(
                    abs(got[k] / v - 1) for k, v in truth.items())
            rec_out["whole_command_over_reference_script"] = (
                rec_out["whole_command_seconds"] / rec_out["reference_script_seconds"])
            # what any program around the same compiled simulation pays before its first fit
            # step: the interpreter, the imports the reference needs too (numpy, pandas,
            # scipy.optimize, numba) and the first call of the simulation (numba's target
            # initialisation and the cached kernel).  A whole command cannot take less.
            floors = []
            for _ in range(3):
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-c", FLOOR], check=True)
                floors.append(time.perf_counter() - t0)
            rec_out["shared_floor_seconds"] = min(floors)
            rec_out["shared_floor_over_reference_script"] = (
                min(floors) / rec_out["reference_script_seconds"])
        out["models"][name] = rec_out
    out["targets"] = {"maxwell_speedup_vs_reference": 2.0, "ifsd_seconds": 10.0,
                      "whole_command_over_reference_script": 0.5}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
