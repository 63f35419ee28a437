"""Batch speed: dampers per minute of ``dampfit batch`` (ingest, fit, card, acceptance per
damper) on a generated lot of 50 dampers (en13802-routine, 2 % scatter), in this process
without Dask (the reference), and on a local Dask cluster of 1 and 2 workers.  Counted as a
user waits: the whole run_batch, cluster start-up included.

    python benchmarks/batch.py [N]
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from dampfit.bench.virtual import make_lot
from dampfit.acceptance.fleet import run_batch

NOMINAL = {"k_s": 10e6, "c1_rebound": 250e3, "v_knee_rebound": 0.03, "c2_rebound": 20e3,
           "c1_compression": 250e3, "v_knee_compression": 0.03, "c2_compression": 20e3}
SPEC = """name = "benchmark lot"
[[point]]
velocity_mms = 30
stroke_mm = 25
rebound_kn = 7.5
compression_kn = 7.5
tolerance_pct = 12
[[point]]
velocity_mms = 300
stroke_mm = 25
rebound_kn = 12.9
compression_kn = 12.9
tolerance_pct = 12
"""


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    tmp = Path(tempfile.mkdtemp(prefix="dampfit-batch-bench-"))
    t0 = time.perf_counter()
    make_lot(tmp / "lot", n, "maxwell", NOMINAL, scatter_pct=2.0, seed=7)
    gen = time.perf_counter() - t0
    spec = tmp / "spec.toml"
    spec.write_text(SPEC)
    out = {"benchmark": "batch", "cpus": os.cpu_count(), "dampers": n,
           "lot_generation_s": gen, "runs": {}}
    for label, workers in (("sequential, no Dask", 0), ("dask 1 worker", 1),
                           ("dask 2 workers", 2)):
        t0 = time.perf_counter()
        s = run_batch(tmp / "lot", spec, out=tmp / f"out{workers}", workers=workers,
                      progress=False)
        el = time.perf_counter() - t0
        out["runs"][label] = {"seconds": el, "dampers_per_minute": 60 * n / el,
                              "passed": s["passed"]}
    t0 = time.perf_counter()
    s = run_batch(tmp / "lot", spec, out=tmp / "out2", workers=2, progress=False)
    out["rerun_nothing_changed_s"] = time.perf_counter() - t0
    shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
