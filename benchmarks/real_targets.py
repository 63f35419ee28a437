"""The real files against issue 37's targets, as JSON (one line per case, then a summary):
``dampfit diagnose`` run as a user runs it (a subprocess, start-up included, no flags) on

- the shared Labcontrol MR damper, its whole folder (50 files at five voltages): every
  voltage's held-out NRMSE against 6 %, the command against 120 s;
- each BRFD friction-damper file (one band tension and frequency each): held-out against 8 %;
- each FSAE dyno file: held-out, against the figures docs/diagnosis.md gives;

and every single diagnosis against 60 s.

    python benchmarks/real_targets.py [labcontrol] [brfd] [fsae]
"""
from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT.parent / "shared" / "real-data"
TARGETS = {"labcontrol": 0.06, "brfd": 0.08, "diagnosis_s": 60.0, "campaign_s": 120.0}


def diagnose(paths) -> tuple[dict, float]:
    """The diagnosis document of ``dampfit diagnose PATHS --json -`` and its wall time [s]."""
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "dampfit", "diagnose", *map(str, paths),
                        "--json", "-", "--quiet"], capture_output=True, text=True)
    el = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise SystemExit(f"dampfit diagnose {paths}: exit {r.returncode}\n{r.stderr[-2000:]}")
    return json.loads(r.stdout), el


def summary(d: dict) -> dict:
    """What a target is read from: findings, family, held-out NRMSE, what is unexplained."""
    dev = d.get("device") if isinstance(d.get("device"), dict) else {}
    return {"findings": [f["effect"] for f in d["findings"]],
            "family": dev.get("family"), "model": d["final_metrics"].get("model")
            or d.get("final_model"),
            "base_holdout": d["base_metrics"]["holdout_nrmse"],
            "final_holdout": d["final_metrics"]["holdout_nrmse"],
            "final_nrmse": d["final_metrics"]["nrmse"],
            "unexplained": d.get("unexplained")}


def main(what) -> None:
    what = set(what) or {"labcontrol", "brfd", "fsae"}
    out = {"benchmark": "real_targets", "targets": TARGETS, "cases": []}
    if "labcontrol" in what:
        d, el = diagnose([REAL / "labcontrol-mr"])
        groups = (d.get("control") or {}).get("groups") or []
        row = {"case": "labcontrol-mr (whole folder)", "s": round(el, 1), **summary(d),
               "per_input": [{"input": g.get("input"), "tests": len(g.get("tests", [])),
                              "holdout_nrmse": g.get("holdout_nrmse"), "nrmse": g.get("nrmse"),
                              "yield_force_n": g.get("yield_force_n")} for g in groups]}
        row["met"] = bool(groups) and all(
            g["holdout_nrmse"] is not None and g["holdout_nrmse"] <= TARGETS["labcontrol"]
            for g in row["per_input"]) and el <= TARGETS["campaign_s"]
        out["cases"].append(row)
        print(json.dumps(row), flush=True)
    for key, folder, target in (("brfd", "brfd-2022", TARGETS["brfd"]),
                                ("fsae", "fsae-dyno", None)):
        if key not in what:
            continue
        for f in sorted((REAL / folder).glob("*.csv")):
            d, el = diagnose([f])
            row = {"case": f"{folder}/{f.name}", "s": round(el, 1), **summary(d)}
            row["met"] = el <= TARGETS["diagnosis_s"] and (
                target is None or row["final_holdout"] <= target)
            out["cases"].append(row)
            print(json.dumps(row), flush=True)
    out["met"] = sum(c["met"] for c in out["cases"])
    out["of"] = len(out["cases"])
    print(json.dumps(out))   # the last line: everything, for benchmarks/run_all.py


if __name__ == "__main__":
    main(sys.argv[1:])
