"""Wall time of full diagnoses, as JSON: the yaw-damper-full virtual campaign with a hidden
by-pass, with nothing hidden, with a 15 ms channel delay and an 80 kg moving mass, the same
programme with 3-cycle slow tests, and a dry-friction device with 2 mm of play; the worst case
against the 60 s target.

    python benchmarks/diagnose.py
"""
from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from dampfit.bench import presets, virtual
from dampfit.bench.condition import condition_records
from dampfit.bench.record import RawRecord
from dampfit.fitting.diagnosis import diagnose, diagnosis_document

BASE = {"k_s": 8e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
        "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3}


def main() -> None:
    plan = presets.preset("yaw-damper-full")
    out = {"benchmark": "diagnose", "cpus": os.cpu_count(), "campaign": plan.name, "cases": {}}
    import dataclasses

    from tests.fitting.test_diagnose_other import friction_device_campaign

    short = dataclasses.replace(plan, tests=tuple(
        dataclasses.replace(t, cycles=2, ramp_cycles=1, settle_cycles=0)
        if t.cycle.frequency < 0.35 else t for t in plan.tests))
    cases = (("hidden fsd_bypass", plan, "ifsd", {"t_open": 0.45, "force_ratio": 0.4}),
             ("nothing hidden", plan, "maxwell", {}),
             ("15 ms channel delay", plan, "maxwell+channel_delay", {"delay": 0.015}),
             ("80 kg moving mass", plan, "maxwell+inertia", {"mass": 80.0}),
             ("3-cycle slow tests, hidden fsd_bypass", short, "ifsd",
              {"t_open": 0.45, "force_ratio": 0.4}),
             ("dry friction device with play", None, None, None))
    for label, pl, model, extra in cases:
        if pl is None:
            camp, _ = friction_device_campaign()
        else:
            r = virtual.run_plan(pl, model, {**BASE, **extra}, virtual.DAQ(seed=7),
                                 virtual.BenchTerms(offset=150.0))
            camp = condition_records([RawRecord("v", r.t, {"displacement": r.x,
                                                           "force": r.force,
                                                           "temperature": r.temperature})])
        t0 = time.perf_counter()
        d = diagnosis_document(diagnose(camp, progress=False))
        out["cases"][label] = {"seconds": time.perf_counter() - t0,
                               "findings": [f["effect"] for f in d["findings"]],
                               "base_nrmse": d["base_metrics"]["nrmse"],
                               "final_nrmse": d["final_metrics"]["nrmse"]}
    out["worst_seconds"] = max(c["seconds"] for c in out["cases"].values())
    out["worst_case"] = max(out["cases"], key=lambda k: out["cases"][k]["seconds"])
    out["target_seconds"] = 60.0
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
