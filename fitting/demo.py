"""``dampfit demo``: the main job, end to end, on data made here and now with a fixed seed.

1. plan the ``yaw-damper-full`` programme (every effect of the catalogue exposed);
2. run it on the virtual bench on a frequency-selective (iFSD-type) yaw damper, with DAQ noise,
   a load-cell offset and a thermal mass, recording a CAN log with the shipped bench DBC
   (force frames 2 ms late);
3. ingest the log (decode, align, split into tests, condition);
4. diagnose: fit the standard ``maxwell`` model, find what it gets wrong, name the cause (it
   must find the by-pass without being told), extend the model and measure the held-out gain;
5. write the damper cards (JSON) and the HTML report.

The simulator exports (.dpr, FMU) come with their issue.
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
    from .report import write_fit_report

    t_start = time.perf_counter()
    out = Path(out)
    outputs = [out / "bench.blf", out / "bench.blf.json", out / "maxwell_card.json",
               out / "final_card.json", out / "summary.json", out / "report"]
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
    from .diagnose import diagnose, diagnosis_document

    d = diagnose(camp, "maxwell", progress=False)
    doc = diagnosis_document(d)
    step(f"diagnosed: base maxwell NRMSE {100 * doc['base_metrics']['nrmse']:.2f} %, "
         + (f"found {', '.join(f['effect'] for f in doc['findings'])}" if doc["findings"]
            else "no effect found"))
    fit_doc = fit_document(d.base_fit, camp, 0.0)
    card_from_fit(d.base_fit, fit_doc, [str(outputs[0])]).save(outputs[2], force=True)
    fin_doc = fit_document(d.final_fit, camp, 0.0)
    card_from_fit(d.final_fit, fin_doc, [str(outputs[0])]).save(outputs[3], force=True)
    write_fit_report(d.final_fit, fin_doc, outputs[5], force=True)
    summary = {"kind": "dampfit demo", "plan": plan.name, "can_log": str(outputs[0]),
               "tests": len(camp), "truth_hidden_from_the_diagnosis": TRUTH,
               "diagnosis": doc, "elapsed_s": time.perf_counter() - t_start}
    atomic_write(outputs[4], json.dumps(summary, indent=2, default=float) + "\n", force=True)
    print()
    print(f"{'':<26} {'NRMSE':>8} {'held-out':>9}")
    print(f"{'base model maxwell':<26} {100 * doc['base_metrics']['nrmse']:7.2f} % "
          f"{100 * doc['base_metrics']['holdout_nrmse']:8.2f} %")
    for f in doc["findings"]:
        pars = ", ".join(f"{k} = {v['value']:.3g} {v['unit']}" for k, v in f["params"].items())
        print(f"{'+ ' + f['effect']:<26} {100 * f['gain']['nrmse_after']:7.2f} % "
              f"{100 * f['gain']['holdout_nrmse_after']:8.2f} %   {pars}")
    print(f"(the hidden truth: t_open = {TRUTH['t_open']} s, force_ratio = "
          f"{TRUTH['force_ratio']})")
    print("\nwhat was wrong with the base model:")
    for w in doc["wrong"][:3]:
        print(f"  - {w['text']}")
    print(f"\noutputs in {out}: bench.blf (+ .json), maxwell_card.json, final_card.json, "
          f"report/report.html, summary.json  ({summary['elapsed_s']:.0f} s)")
    print("(the simulator exports .dpr/FMU are being built)")
    return 0

