"""Run the benchmarks (each in its own process, as a user would), keep their results in one
JSON and write docs/benchmarks.md, the one page of dated figures (the README and the other
docs point there instead of quoting measurements that go stale).

    python benchmarks/run_all.py [--quick] [--accuracy] [--only NAME ...]
                                 [--out benchmarks/results.json] [--markdown docs/benchmarks.md]

The speed benchmarks run by default: ``--quick`` uses small ingestion files (200 000 CSV rows,
a 0.1 GB CAN log) so they take a few minutes; without it the 2 million row CSV and the 1 GB
CAN logs are measured (the first run writes them into /tmp/dampfit-bench).  ``--accuracy``
also runs the diagnosis on the shared real files (real_targets.py, about 15 minutes) and on
the independent simulator's pairs (diagnose_pairs.py).  ``--only`` runs the named ones alone;
the others keep their last results from the JSON, each with the date it was measured.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def run(script: str, *args: str) -> dict:
    t0 = time.perf_counter()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(HERE.parent)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    p = subprocess.run([sys.executable, str(HERE / script), *args], capture_output=True,
                       text=True, cwd=HERE.parent, env=env)   # the scripts import tests.*
    if p.returncode != 0:
        return {"error": p.stderr.strip().splitlines()[-1:] or ["failed"],
                "wall_s": time.perf_counter() - t0}
    try:   # one JSON document, or JSON lines of which the last holds everything
        doc = json.loads(p.stdout[p.stdout.index("{"):])
    except json.JSONDecodeError:
        doc = json.loads(p.stdout.strip().splitlines()[-1])
    doc["wall_s"] = time.perf_counter() - t0
    doc["measured"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    return doc


def table(res: dict) -> str:
    rows = []

    def add(what, value, unit, target=""):
        rows.append(f"| {what} | {value} | {unit} | {target} |")

    s = res.get("simulate", {})
    for m in ("maxwell", "ifsd"):
        r = s.get("models", {}).get(m)
        if r:
            add(f"simulate {m}", f"{r['samples_per_s'] / 1e6:.1f}", "M samples/s",
                f"{s['targets'][m + '_samples_per_s'] / 1e6:g} M/s; {r['speedup_vs_reference']:.0f}x "
                f"{r['reference']}")
    for k, r in s.get("stiffness", {}).items():
        add(f"simulate {r['model']}, {k.replace('_', ' ')}", f"{r['samples_per_s'] / 1e6:.1f}",
            "M samples/s", "cost independent of stiffness: within 2x of typical")
    st = res.get("startup", {})
    for k in ("help", "plan"):
        if f"{k}_s" in st:
            add(f"`dampfit {'--help' if k == 'help' else 'plan crh380b-4hz'}` (whole command)",
                f"{st[f'{k}_s']:.2f}", "s", f"3x `import numpy` ({st['import_numpy_s']:.2f} s): "
                f"{st[f'{k}_over_numpy']:.1f}x")
    if "step_us_per_call" in s:
        add("co-simulation step()", f"{s['step_us_per_call']:.2f}", "us/call", "5 us")
    f = res.get("fit", {}).get("models", {})
    if "maxwell" in f:
        add("fit maxwell (17 tests)", f"{f['maxwell']['dampfit_seconds']:.2f}", "s",
            f"{f['maxwell']['speedup_vs_reference']:.1f}x scipy least_squares reference")
        m = f["maxwell"]
        add("`dampfit fit` command, maxwell", f"{m['whole_command_seconds']:.2f}", "s",
            f"0.5x the reference script ({m['reference_script_seconds']:.2f} s): "
            f"{m['whole_command_over_reference_script']:.2f}x; the floor any script on these "
            f"libraries pays: {m.get('shared_floor_over_reference_script', float('nan')):.2f}x")
    if "ifsd" in f:
        add("fit ifsd (staged valve fit)", f"{f['ifsd']['dampfit_seconds']:.1f}", "s", "10 s")
    for label, c in res.get("diagnose", {}).get("cases", {}).items():
        add(f"diagnose, {label}", f"{c['seconds']:.1f}", "s",
            f"60 s; found {', '.join(c['findings']) or 'nothing'}")
    i = res.get("ingest", {})
    if "csv" in i:
        add(f"ingest CSV ({i['csv']['items'] / 1e6:.1f} M rows)",
            f"{i['csv']['rows_per_s'] / 1e3:.0f}", "k rows/s",
            f"peak {i['csv']['peak_rss_mb']:.0f} MB")
    if "csv_reader_over_pandas" in i:
        add("CSV reader alone vs `pandas.read_csv` of the same file",
            f"{i['csv_reader_over_pandas']:.1f}", "x", f"5x; {i['csv_reader_s']:.2f} s against "
            f"{i['csv_pandas_read_csv_s']:.2f} s")
    ip = i.get("csv_in_process")
    if ip:
        add("`ingest` of a CSV already read, in one process, vs `pandas.read_csv`",
            f"{ip['ingest_over_read_csv']:.1f}", "x", f"5x; {ip['ingest_s']:.2f} s against "
            f"{ip['read_csv_s']:.3f} s")
    if "can_asc" in i:
        c = i["can_asc"]
        add(f"ingest CAN ASC ({c['file_mb'] / 1e3:.2f} GB, {c['items'] / 1e6:.1f} M frames)",
            f"{c['frames_per_s'] / 1e3:.0f}", "k frames/s", f"peak {c['peak_rss_mb']:.0f} MB")
    if "can_asc_bus_traffic" in i:
        c = i["can_asc_bus_traffic"]
        add(f"ingest CAN ASC, 9 of 10 frames other traffic ({c['file_mb'] / 1e3:.2f} GB)",
            f"{c['frames_per_s'] / 1e3:.0f}", "k frames/s", f"peak {c['peak_rss_mb']:.0f} MB")
    e = res.get("export", {})
    for name, r in e.get("formats", {}).items():
        if "seconds" in r:
            add(f"export {name}", f"{r['seconds']:.2f}", "s", f"{r['bytes'] / 1e3:.0f} kB")
    if "fmu_run" in e:
        add("FMU run (FMPy, 1 kHz)", f"{e['fmu_run']['steps_per_s'] / 1e3:.0f}", "k steps/s",
            f"NRMSE vs simulate {100 * e['fmu_run']['nrmse_vs_simulate']:.3f} %")
    rd = res.get("ride", {})
    if "ride_map_5x5_s" in rd:
        add("ride map 5 x 5 (conicity x yaw damping, `vehicle --ride --report`)",
            f"{rd['ride_map_5x5_s']:.1f}", "s", f"60 s; one point {rd['ride_point_s']:.2f} s")
    dm = res.get("demo", {})
    if "first_run_s" in dm:
        add("`dampfit demo`, first run (empty numba cache)", f"{dm['first_run_s']:.0f}", "s",
            "under a minute")
        add("`dampfit demo`, later runs", " / ".join(f"{v:.0f}" for v in dm["later_runs_s"]),
            "s", "")
    head = ["| benchmark | value | unit | target / note |", "|---|---:|---|---|"]
    return "\n".join(head + rows)


SPEED = (("startup", "startup.py"), ("simulate", "simulate.py"), ("fit", "fit.py"),
         ("diagnose", "diagnose.py"), ("export", "export.py"), ("ingest", "ingest.py"),
         ("ride", "ride.py"), ("demo", "demo.py"))
ACCURACY = (("real_targets", "real_targets.py"), ("diagnose_pairs", "diagnose_pairs.py"))


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.2f} %"


def accuracy_tables(res: dict) -> list[str]:
    """The diagnosis on the shared real files and on the independent simulator's pairs, as
    markdown."""
    out = []
    rt = res.get("real_targets", {})
    if rt.get("cases"):
        out += ["", f"## The diagnosis on the shared real files (measured {rt['measured']})", "",
                "`python benchmarks/real_targets.py`: `dampfit diagnose` as a user runs it, "
                "start-up included, no flags; targets of issue 37 "
                f"(MR per voltage {_pct(rt['targets']['labcontrol'])}, BRFD "
                f"{_pct(rt['targets']['brfd'])}, one diagnosis "
                f"{rt['targets']['diagnosis_s']:g} s, a campaign "
                f"{rt['targets']['campaign_s']:g} s).", "",
                "| case | family / model | findings | held-out | met | time [s] |",
                "|---|---|---|---:|---|---:|"]
        for c in rt["cases"]:
            ho = _pct(c["final_holdout"])
            if c.get("per_input"):
                ho = ", ".join(f"{g['input']} {_pct(g['holdout_nrmse'])}"
                               for g in c["per_input"])
            out.append(f"| {c['case']} | {c.get('family') or '-'} / {c.get('model') or '-'} | "
                       f"{', '.join(c['findings']) or '-'} | {ho} | "
                       f"{'yes' if c['met'] else 'no'} | {c['s']:.1f} |")
        out.append(f"\n{rt['met']} of {rt['of']} cases meet their target.")
    dp = res.get("diagnose_pairs", {})
    if dp.get("cases"):
        out += ["", f"## Pairs of effects from the independent simulator (measured "
                f"{dp['measured']})", "",
                "`python benchmarks/diagnose_pairs.py`: each campaign written by "
                "tests/fitting/independent.py (not dampfit's bench), then diagnosed.", "",
                "| pair | hidden | found | held-out | time [s] |", "|---|---|---|---:|---:|"]
        for name, c in dp["cases"].items():
            out.append(f"| {name} | {', '.join(c['truth'])} | {', '.join(c['found']) or '-'} "
                       f"| {_pct(c['holdout_nrmse'])} | {c['diagnose_s']:.1f} |")
    return out


def markdown(res: dict) -> str:
    """docs/benchmarks.md: the speed table and the accuracy tables, each dated."""
    speed = [res[k].get("measured") for k, _ in SPEED if isinstance(res.get(k), dict)]
    dates = sorted(d for d in speed if d)
    when = (f"{dates[0]}" + (f" to {dates[-1]}" if dates[-1] != dates[0] else "")
            if dates else res.get("created", "?"))
    lines = ["# Benchmarks", "",
             "Written by `python benchmarks/run_all.py` (do not edit by hand; run it again).  "
             f"Machine: {res.get('cpus')} cores, {res.get('machine')}, Python "
             f"{res.get('python')}.  Figures move by about ±10 % from run to run, more when "
             "other work runs beside them.", "",
             f"## Speed (measured {when}{', quick run' if res.get('quick') else ''})", "",
             table(res)]
    notes = HERE / "notes.md"
    tail = ["", notes.read_text(encoding="utf-8").replace("# Notes on earlier", "## Notes on "
                                                           "earlier", 1)] if notes.exists() else []
    return "\n".join(lines + accuracy_tables(res) + tail).rstrip() + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--accuracy", action="store_true",
                    help="also the diagnosis on the real files and the simulator's pairs")
    ap.add_argument("--only", nargs="+", metavar="NAME",
                    help="run only these: " + ", ".join(k for k, _ in SPEED + ACCURACY))
    ap.add_argument("--out", default=str(HERE / "results.json"))
    ap.add_argument("--markdown", default=str(HERE.parent / "docs" / "benchmarks.md"))
    args = ap.parse_args()
    out = Path(args.out)
    res = json.loads(out.read_text()) if out.exists() else {}
    res.update({"created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                "python": platform.python_version(), "cpus": os.cpu_count(),
                "machine": platform.machine()})
    ingest_args = (["--csv-rows", "200000", "--can-gb", "0.1", "--traffic-gb", "0"]
                   if args.quick else [])
    todo = SPEED + (ACCURACY if args.accuracy else ())
    if args.only:
        todo = [(k, s) for k, s in SPEED + ACCURACY if k in args.only]
    for name, script in todo:
        print(f"running {script} ...", file=sys.stderr, flush=True)
        res[name] = run(script, *(ingest_args if name == "ingest" else []))
        if name == "ingest":
            res["quick"] = args.quick
    res["table"] = table(res)
    out.write_text(json.dumps(res, indent=2) + "\n")
    Path(args.markdown).write_text(markdown(res))
    print(res["table"])
    print(f"\n(written {args.out} and {args.markdown})")


if __name__ == "__main__":
    main()
