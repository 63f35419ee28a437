"""Wall time of a full diagnosis of the yaw-damper-full virtual campaign (an iFSD-type damper
with a hidden by-pass, and a plain Maxwell damper for the no-finding case), as JSON.

    python benchmarks/diagnose.py
"""
from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench import presets, virtual  # noqa: E402
from bench.condition import condition_records  # noqa: E402
from bench.record import RawRecord  # noqa: E402
from fitting.diagnose import diagnose, diagnosis_document  # noqa: E402

BASE = {"k_s": 8e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
        "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3}


def main() -> None:
    plan = presets.preset("yaw-damper-full")
    out = {"benchmark": "diagnose", "cpus": os.cpu_count(), "campaign": plan.name, "cases": {}}
    for label, model, extra in (("hidden fsd_bypass", "ifsd", {"t_open": 0.45,
                                                              "force_ratio": 0.4}),
                                ("nothing hidden", "maxwell", {})):
        r = virtual.run_plan(plan, model, {**BASE, **extra}, virtual.DAQ(seed=7),
                             virtual.BenchTerms(offset=150.0))
        camp = condition_records([RawRecord("v", r.t, {"displacement": r.x, "force": r.force,
                                                       "temperature": r.temperature})])
        t0 = time.perf_counter()
        d = diagnosis_document(diagnose(camp, progress=False))
        out["cases"][label] = {"seconds": time.perf_counter() - t0,
                               "findings": [f["effect"] for f in d["findings"]],
                               "base_nrmse": d["base_metrics"]["nrmse"],
                               "final_nrmse": d["final_metrics"]["nrmse"]}
    out["target_seconds"] = 60.0
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
