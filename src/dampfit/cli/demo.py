"""``dampfit demo``: the main job, end to end, on the shipped data (offline, deterministic).

1. the ``yaw-damper-full`` programme (``datasets/demo/yaw-damper-full.toml``: 17 tests, every
   effect of the catalogue exposed), checked against the example rig;
2. its run on the virtual bench on an iFSD-type yaw damper whose valve the diagnosis is not told
   about, recorded as a CAN log with the shipped DBC (``datasets/demo/yaw-damper-full.blf``,
   made once by ``datasets/demo/make_demo_data.py``; ``--fresh`` runs the bench again instead);
3. ingest the log (decode, align the 500 Hz displacement and 1 kHz force frames, remove the
   known 2 ms force latency, split into tests, condition);
4. fit ``maxwell`` and diagnose: what the model gets wrong, which effect explains it (it must
   find the by-pass), the extended model and its gain on held-out tests;
5. export the damper card as JSON, Adams ``.dpr`` and FMI 2.0 FMU (when gcc is there), and write
   the HTML report.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from dampfit.datasets import path as _shipped  # package data (importlib.resources)
from dampfit.common.output import atomic_write, refuse_existing

DATA = _shipped("demo")
LOG = _shipped("demo", "yaw-damper-full.blf")
PLAN = _shipped("demo", "yaw-damper-full.toml")


def _outputs(out: Path) -> dict[str, Path]:
    return {"maxwell_card": out / "maxwell_card.json", "card": out / "final_card.json",
            "dpr": out / "final_card.dpr", "fmu": out / "final_card.fmu",
            "diagnosis": out / "diagnosis.json", "summary": out / "summary.json",
            "report": out / "report"}


def vehicle_lines(d, curve=(1500.0, 80.0, 30.0)):
    """What the diagnosis changed on the vehicle: the base and the final card on coach-003
    (:func:`dampfit.vehicle.study.cards_on_vehicle`).

    Parameters
    ----------
    d : Diagnosis
        The diagnosis (its ``base_fit`` and ``final_fit``).
    curve : tuple of float
        Radius [m], transition length [m] and speed [m/s] of the curve transition.

    Returns
    -------
    CardsOnVehicle
    """
    from dampfit import vehicle as rail
    from dampfit.models.card import damper_model
    from dampfit.vehicle.study import cards_on_vehicle

    dampers = []
    for label, fit in (("base maxwell card", d.base_fit), ("final card", d.final_fit)):
        model = damper_model(fit.model)
        dampers.append(rail.yaw_damper(model, {k: v for k, v in fit.values.items()
                                            if k in model.params}, label))
    return cards_on_vehicle("coach-003", dampers, curve)


def _print_summary(doc: dict, truth: dict, out: Path, exported: list, elapsed: float) -> None:
    """The demo's table: the base model and each finding, in-sample and held out, beside the
    hidden truth; what was wrong; where the outputs are."""
    print()
    print(f"{'':<26} {'NRMSE':>8} {'held-out':>9}")
    print(f"{'base model maxwell':<26} {100 * doc['base_metrics']['nrmse']:7.2f} % "
          f"{100 * doc['base_metrics']['holdout_nrmse']:8.2f} %")
    alike = doc["base_metrics"].get("holdout_nrmse_alike")
    if alike is not None:
        print(f"{'  refitted as every model':<26} {'':>9} {100 * alike:8.2f} %   (what the "
              "findings are judged against)")
    for f in doc["findings"]:
        pars = ", ".join(f"{k} = {v['value']:.3g} {v['unit']}" for k, v in f["params"].items())
        print(f"{'+ ' + f['effect']:<26} {100 * f['gain']['nrmse_after']:7.2f} % "
              f"{100 * f['gain']['holdout_nrmse_after']:8.2f} %   {pars}")
    tp = truth["params"]
    print(f"(the hidden truth: an {truth['model']} damper, t_open = {tp['t_open']} s, "
          f"force_ratio = {tp['force_ratio']})")
    print("\nwhat was wrong with the base model:")
    for w in doc["wrong"][:3]:
        print(f"  - {w['text']}")
    print(f"\noutputs in {out}: {', '.join(exported)}, maxwell_card.json, diagnosis.json, "
          f"report/report.html, summary.json  ({elapsed:.0f} s)")


def run_demo(out: Path, force: bool = False, fresh: bool = False) -> int:
    """Run the demo (the module docstring's five steps) into a folder.

    Prints a timed line per step, then the NRMSE table of the base model and each effect
    found, the hidden truth and what was wrong with the base model.  Writes
    ``maxwell_card.json``, ``final_card.json``, ``final_card.dpr``, ``final_card.fmu`` (when it
    can be built), ``diagnosis.json``, ``summary.json`` and ``report/``.

    Parameters
    ----------
    out : pathlib.Path
        The output folder (made if missing).
    force : bool
        Overwrite existing outputs (refused before any work otherwise).
    fresh : bool
        Run the virtual bench again instead of reading the shipped CAN log.

    Returns
    -------
    int
        Exit code 0 when the diagnosis found an effect, 1 when it found none.

    Raises
    ------
    OutputExistsError
        An output exists and ``force`` is false.
    NotADirectoryError
        ``out`` is a file.
    """
    from dampfit.bench import writers
    from dampfit.bench.ingest import IngestOptions, ingest
    from dampfit.bench.limits import RIGS, check_plan
    from dampfit.bench.planfile import load_plan
    from dampfit.bench.readers.canlog import CanOptions
    from dampfit.models.exporters import ExportError
    from dampfit.models.exporters import export as export_card

    from dampfit.fitting.diagnosis import diagnose
    from dampfit.fitting.report import write_diagnosis_report

    t_start = time.perf_counter()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out {out}: a file, not a folder")
    outs = _outputs(out)
    refuse_existing(*outs.values(), force=force)
    out.mkdir(parents=True, exist_ok=True)

    def step(msg):
        print(f"[{time.perf_counter() - t_start:5.1f} s] {msg}", flush=True)

    plan = load_plan(PLAN)
    rig = RIGS["mts-50kn"]
    over = [c for c in check_plan(plan, rig) if c.margin < 0]
    step(f"plan {PLAN.name}: {len(plan.tests)} tests, {plan.duration / 60:.1f} min of bench "
         f"time, " + (f"within the limits of rig {rig.name}" if not over else
                      f"{len(over)} limit(s) of rig {rig.name} exceeded"))
    log = LOG
    if fresh:
        import sys

        sys.path.insert(0, str(DATA))
        from make_demo_data import make  # the same script that made the shipped data

        make(out / "fresh", force=True)
        log = out / "fresh" / LOG.name
        step(f"virtual bench run again: {log}")
    step(f"CAN log {log.name} ({log.stat().st_size / 1e6:.1f} MB) from the virtual bench: an "
         "iFSD-type yaw damper whose valve the diagnosis is not told about")
    camp = ingest([log], IngestOptions(can=CanOptions(dbc=str(writers.BENCH_DBC),
                                                      shifts={"force": 0.002}),
                                       names=[{"name": t.name,
                                               "amplitude_mm": t.cycle.amplitude * 1e3,
                                               "frequency_hz": t.cycle.frequency}
                                              for t in plan.tests]))
    step(f"ingested {len(camp)} tests from the log (DBC {writers.BENCH_DBC.name}, force latency "
         "2 ms removed)")
    d = diagnose(camp, base="maxwell", progress=False)
    doc = d.to_dict()
    doc["warnings"] = list(camp.warnings) + doc["warnings"]
    step(f"diagnosed: base maxwell NRMSE {100 * doc['base_metrics']['nrmse']:.2f} %, "
         + (f"found {', '.join(f['effect'] for f in doc['findings'])}" if doc["findings"]
            else "no effect found"))
    d.base_fit.card([str(log)], d.base_fit.to_dict(camp.warnings, 0.0)).save(
        outs["maxwell_card"], force=True)
    card = d.final_fit.card([str(log)], d.final_fit.to_dict(camp.warnings, 0.0))
    card.save(outs["card"], force=True)
    export_card(card, "dpr", outs["dpr"], force=True)
    exported = ["final_card.json", "final_card.dpr"]
    try:
        export_card(card, "fmu", outs["fmu"], force=True)
        exported.append("final_card.fmu")
    except ExportError as exc:
        print(f"  FMU not written: {exc}")
    step(f"exported the card: {', '.join(exported)}")
    veh = vehicle_lines(d)
    step(veh.report())
    write_diagnosis_report(d, doc, outs["report"], force=True)
    atomic_write(outs["diagnosis"], json.dumps(doc, indent=2, default=float) + "\n", force=True)
    truth = json.loads((DATA / "truth.json").read_text())
    summary = {"kind": "dampfit demo", "plan": plan.name, "can_log": str(log),
               "tests": len(camp), "base_nrmse": doc["base_metrics"]["nrmse"],
               "base_holdout_nrmse": doc["base_metrics"]["holdout_nrmse"],
               "found": [f["effect"] for f in doc["findings"]],
               "final_model": doc["final_model"], "final_nrmse": doc["final_metrics"]["nrmse"],
               "final_holdout_nrmse": doc["final_metrics"]["holdout_nrmse"],
               "exported": exported, "vehicle": veh.to_dict(),
               "truth_hidden_from_the_diagnosis": {"model": truth["model"],
                                                   "params": truth["params"]},
               "elapsed_s": time.perf_counter() - t_start}
    atomic_write(outs["summary"], json.dumps(summary, indent=2, default=float) + "\n",
                 force=True)
    _print_summary(doc, truth, out, exported, summary["elapsed_s"])
    return 0 if doc["findings"] else 1
