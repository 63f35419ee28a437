"""``dampfit demo``: the main job, end to end, on data made here and now with a fixed seed.

1. plan the ``yaw-damper-full`` programme (every effect of the catalogue exposed);
2. run it on the virtual bench on a frequency-selective (iFSD-type) yaw damper, with DAQ noise,
   a load-cell offset and a thermal mass, recording a CAN log with the shipped bench DBC
   (force frames 2 ms late);
3. ingest the log (decode, align, split into tests, condition);
4. fit the standard ``maxwell`` model, then the ``ifsd`` model, and compare;
5. write the damper card (JSON) and the HTML report.

Diagnosis (finding the by-pass without being told) and the simulator exports (.dpr, FMU) come
with their issues; until then the demo fits the by-pass model by name and says so.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from models._io import OutputExistsError, atomic_write

TRUTH = {"k_s": 9e6, "c1_rebound": 260e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
         "c1_compression": 240e3, "v_knee_compression": 0.033, "c2_compression": 19e3,
         "t_open": 0.45, "force_ratio": 0.38}


def run_demo(out: Path, force: bool = False) -> int:
    from bench import export, presets, virtual
    from bench.ingest import IngestOptions, ingest
    from bench.readers.canlog import CanOptions

    from .cli import card_from_fit, fit_document
    from .identify import identify
    from .report import write_fit_report

    t_start = time.perf_counter()
    out = Path(out)
    outputs = [out / "bench.blf", out / "bench.blf.json", out / "maxwell_card.json",
               out / "ifsd_card.json", out / "summary.json", out / "report"]
    for p in outputs:
        if p.exists() and not force:
            raise OutputExistsError(f"{p}: exists already; use --force to overwrite it")
    out.mkdir(parents=True, exist_ok=True)

    def step(msg):
        print(f"[{time.perf_counter() - t_start:5.1f} s] {msg}", flush=True)

    plan = presets.preset("yaw-damper-full")
    step(f"plan {plan.name}: {len(plan.tests)} tests, {plan.duration / 60:.1f} min of bench time")
    run = virtual.run_plan(plan, "ifsd", TRUTH, virtual.DAQ(seed=2026),
                           virtual.BenchTerms(offset=180.0))
    counts = export.write_can_log(run.t, run.x, run.force, run.temperature, outputs[0],
                                  export.CanSettings(force_latency=0.002), force_overwrite=True)
    atomic_write(outputs[1], json.dumps({
        "format": "dampfit CAN log", "log": outputs[0].name, "dbc": export.BENCH_DBC.name,
        "frames": counts, "tests": [export.test_record(t) for t in run.campaign.tests]},
        indent=2, default=float) + "\n", force=True)
    step(f"virtual bench (a damper whose valve you are not told about): CAN log "
         f"{outputs[0]} with {sum(counts.values())} frames")
    camp = ingest([outputs[0]], IngestOptions(can=CanOptions(dbc=str(export.BENCH_DBC),
                                                             shifts={"force": 0.002})))
    step(f"ingested {len(camp)} tests from the log (DBC {export.BENCH_DBC.name}, force latency "
         "2 ms removed)")
    fits = {}
    for name in ("maxwell", "ifsd"):
        t0 = time.perf_counter()
        res = identify(camp, name, progress=False)
        doc = fit_document(res, camp, time.perf_counter() - t0)
        fits[name] = (res, doc)
        card_from_fit(res, doc, [str(outputs[0])]).save(
            outputs[2] if name == "maxwell" else outputs[3], force=True)
        step(f"fitted {name}: NRMSE {100 * res.metrics['nrmse']:.2f} % in {doc['elapsed_s']:.1f} s")
    res_i, doc_i = fits["ifsd"]
    write_fit_report(res_i, doc_i, outputs[5], force=True)
    worst = sorted(fits["maxwell"][0].per_test, key=lambda p: -p["nrmse"])[:3]
    summary = {
        "kind": "dampfit demo", "plan": plan.name, "can_log": str(outputs[0]),
        "tests": len(camp), "truth_hidden_from_the_fit": TRUTH,
        "maxwell": {"nrmse": fits["maxwell"][1]["metrics"]["nrmse"],
                    "worst_tests": [(p["name"], p["nrmse"]) for p in worst]},
        "ifsd": {"nrmse": doc_i["metrics"]["nrmse"], "params": doc_i["params"]},
        "elapsed_s": time.perf_counter() - t_start,
    }
    atomic_write(outputs[4], json.dumps(summary, indent=2, default=float) + "\n", force=True)
    print()
    print(f"{'model':<10} {'NRMSE':>8}   worst tests")
    print(f"{'maxwell':<10} {100 * summary['maxwell']['nrmse']:7.2f} %   "
          + ", ".join(f"{n} {100 * e:.1f} %" for n, e in summary["maxwell"]["worst_tests"]))
    print(f"{'ifsd':<10} {100 * summary['ifsd']['nrmse']:7.2f} %   t_open = "
          f"{res_i.values['t_open']:.3f} s (truth {TRUTH['t_open']}), force_ratio = "
          f"{res_i.values['force_ratio']:.3f} (truth {TRUTH['force_ratio']})")
    print("\nThe standard Maxwell model misses the long slow strokes, where the by-pass opens; "
          "the FSD model explains them.\n(Automatic diagnosis of the cause and the .dpr/FMU "
          "exports are being built: this demo names the by-pass model.)")
    print(f"\noutputs in {out}: bench.blf (+ .json), maxwell_card.json, ifsd_card.json, "
          f"report/report.html, summary.json  ({summary['elapsed_s']:.0f} s)")
    return 0

