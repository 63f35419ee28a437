"""Make the shipped demo data (run once; the outputs are committed):

    python datasets/demo/make_demo_data.py [--out datasets/demo] [--force]

1. the ``yaw-damper-full`` programme as a plan file (``yaw-damper-full.toml``);
2. that programme run on the virtual bench on a frequency-selective (iFSD-type) yaw damper,
   seed 2026, with DAQ noise and quantisation, a 180 N load-cell offset and a thermal mass,
   recorded as a CAN log with the shipped DBC (``datasets/bench.dbc``; force frames 2 ms late):
   ``yaw-damper-full.blf``;
3. ``truth.json``: the damper behind the log.  `dampfit demo` never shows it to the diagnosis;
   it only prints it after the diagnosis, to compare.

The demo therefore does not depend on randomness at run time.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

TRUTH_MODEL = "ifsd"
TRUTH = {"k_s": 9e6, "c1_rebound": 260e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
         "c1_compression": 240e3, "v_knee_compression": 0.033, "c2_compression": 19e3,
         "t_open": 0.45, "force_ratio": 0.38}
SEED = 2026
OFFSET_N = 180.0
FORCE_LATENCY_S = 0.002


def make(out: Path, force: bool = False) -> dict:
    from dampfit.bench import writers, presets, virtual
    from dampfit.bench.planfile import save_plan

    out.mkdir(parents=True, exist_ok=True)
    plan = presets.preset("yaw-damper-full")
    save_plan(plan, out / "yaw-damper-full.toml", force=force)
    run = virtual.run_plan(plan, TRUTH_MODEL, TRUTH, virtual.DAQ(seed=SEED),
                           virtual.BenchTerms(offset=OFFSET_N))
    counts = writers.write_can_log(run,
                                  out / "yaw-damper-full.blf",
                                  writers.CanSettings(force_latency=FORCE_LATENCY_S),
                                  force_overwrite=force)
    truth = {"model": TRUTH_MODEL, "params": TRUTH, "seed": SEED, "load_cell_offset_n": OFFSET_N,
             "force_latency_s": FORCE_LATENCY_S, "dbc": "datasets/bench.dbc",
             "frames": counts, "tests": [writers.test_record(t) for t in run.campaign.tests],
             "made_by": "datasets/demo/make_demo_data.py"}
    from dampfit.common.output import atomic_write

    atomic_write(out / "truth.json", json.dumps(truth, indent=1, default=float) + "\n",
                 force=force)
    return truth


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent))
    ap.add_argument("--force", action="store_true")
    a = ap.parse_args()
    t = make(Path(a.out), a.force)
    print(f"wrote {a.out}: {sum(t['frames'].values())} CAN frames, {len(t['tests'])} tests")
