"""Export speed: every format for an iFSD card, the FMU's gcc build, and the FMU's run speed
(FMPy, 1 kHz communication steps over the yaw-damper-full drive) against `dampfit simulate`.

    python benchmarks/export.py
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

PARAMS = {"k_s": 9e6, "c1_rebound": 260e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
          "c1_compression": 240e3, "v_knee_compression": 0.033, "c2_compression": 19e3,
          "t_open": 0.45, "force_ratio": 0.38}


def main() -> None:
    from dampfit import models
    from dampfit.bench import presets
    from dampfit.bench.drive import build_drive
    from dampfit.models.card import Card
    from dampfit.models.exporters import EXPORTERS, export

    out = {"benchmark": "export", "cpus": os.cpu_count(), "card": "ifsd", "formats": {}}
    card = Card.from_values("ifsd", PARAMS)
    tmp = Path(tempfile.mkdtemp(prefix="dampfit-export-"))
    try:
        for name, e in EXPORTERS.items():
            if name == "fmu" and shutil.which("gcc") is None:
                out["formats"][name] = {"skipped": "no gcc"}
                continue
            t0 = time.perf_counter()
            p = export(card, name, tmp / f"card{e.suffix or '_tables'}")
            el = time.perf_counter() - t0
            size = (p.stat().st_size if p.is_file() else
                    sum(f.stat().st_size for f in p.iterdir()))
            out["formats"][name] = {"seconds": el, "bytes": size}
        if "seconds" in out["formats"].get("fmu", {}):
            import fmpy

            d = build_drive(presets.preset("yaw-damper-full"), sample_rate=1000.0)
            sig = np.zeros(len(d.t), dtype=[("time", float), ("x", float)])
            sig["time"], sig["x"] = d.t, d.x
            t0 = time.perf_counter()
            r = fmpy.simulate_fmu(str(tmp / "card.fmu"), start_time=d.t[0], stop_time=d.t[-1],
                                  output_interval=1e-3, input=sig, output=["F"])
            el = time.perf_counter() - t0
            model, values = card.build()
            ref = models.simulate(model, values, d.t, d.x)
            F = np.interp(d.t, r["time"], r["F"])
            out["fmu_run"] = {"steps": len(d.t) - 1, "seconds": el,
                              "steps_per_s": (len(d.t) - 1) / el,
                              "nrmse_vs_simulate": float(np.sqrt(np.mean((F - ref) ** 2)
                                                                 / np.mean(ref ** 2))),
                              "driver": "fmpy.simulate_fmu, input extrapolated over a step"}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
