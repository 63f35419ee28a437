"""An MR campaign made another way, read and diagnosed as a new user would, as JSON.

A virtual Spencer device (alpha, c0 and c1 affine in the coil current, as in Spencer et al.
1997) run at five currents (0-1 A), three amplitudes and two frequencies at 1 kHz; each
record written as another lab writes it: headerless ASCII (time, displacement in mm, force in
N), its own file names with no separators and 'p' for the decimal point (``MRd4f1p5i0p25.dat``:
4 mm, 1.5 Hz, 0.25 A), both channels through the lab's causal moving average of 25 samples,
and a ``tests.csv`` beside the files that says so.  Then ``dampfit diagnose`` in a subprocess
(start-up included), with the flags such a user gives (the name pattern, the columns, their
units), against issue 37's targets for such a campaign: held-out NRMSE per current within 8 %
(12 % at zero current) and the command within 60 s; and the control laws found against the
truth.

    python benchmarks/mr_newlab.py [--workdir DIR]
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from dampfit.bench.plan import Plan
from dampfit.bench.presets import from_lists
from dampfit.bench.virtual import DAQ, run_control_plan
from dampfit.models.control import ControlLaw, ParamLaw

TRUTH = ControlLaw("current", {"alpha_sp": ParamLaw("polynomial", [1.5e4, 7e4]),
                               "c0_sp": ParamLaw("polynomial", [1200.0, 2500.0]),
                               "c1_sp": ParamLaw("polynomial", [8e4, 4e4])})
BASE = {"k0_sp": 3e3, "a_sp": 300.0, "gamma_sp": 3.6e6, "beta_ratio_sp": 1.0, "n_sp": 2.0,
        "k1": 500.0}
CURRENTS = [0.0, 0.25, 0.5, 0.75, 1.0]
FS = 1000.0
SMOOTH = 25        # the lab's moving average [samples]: a fortieth of the 1.5 Hz period
PATTERN = "MRd{amplitude [mm]:p}f{frequency [Hz]:p}i{current [A]:p}"
TARGETS = {"holdout_per_current": 0.08, "holdout_at_zero_current": 0.12, "command_s": 60.0}


def write_campaign(folder: Path) -> int:
    """The lab's files and its tests.csv; the number of files."""
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    p = from_lists(amplitudes_mm=[4, 8, 12], frequencies_hz=[0.5, 1.5], name="lab")
    run = run_control_plan(Plan(p.name, p.tests, pause=1.0, sample_rate=FS), "spencer", TRUTH,
                           CURRENTS, params=BASE, daq=DAQ(force_noise=4.0, seed=11),
                           offsets=[60.0, 80.0, 70.0, 90.0, 75.0])
    # the lab's software, written apart from dampfit's LabFilter: a causal mean of the last
    # SMOOTH samples, started from rest (numpy's convolution, the first samples short of it)
    kernel = np.ones(SMOOTH) / SMOOTH

    def smooth(y):
        return np.convolve(y, kernel)[:len(y)]

    names = []
    for t in run.campaign.tests:
        name = (f"MRd{t.nominal.amplitude * 1e3:g}f{t.nominal.frequency:g}"
                f"i{t.control.value:g}").replace(".", "p") + ".dat"
        np.savetxt(folder / name, np.column_stack([t.t - t.t[0], smooth(t.x) * 1e3,
                                                   smooth(t.force)]), fmt="%.7e")
        names.append(name)
    (folder / "tests.csv").write_text("file,preprocessing\n" + "".join(
        f"{n},moving_average:{SMOOTH}\n" for n in names))
    return len(names)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workdir", default="/tmp/dampfit-bench/mr-newlab")
    args = ap.parse_args()
    data = Path(args.workdir) / "data"
    files = write_campaign(data)
    doc_path = Path(args.workdir) / "diagnosis.json"
    doc_path.unlink(missing_ok=True)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "dampfit", "diagnose", str(data), "--name-pattern",
                        PATTERN, "--column", "time=1", "--column", "displacement=2",
                        "--column", "force=3", "--unit", "time=s", "--unit", "displacement=mm",
                        "--unit", "force=N", "--json", str(doc_path), "--quiet"],
                       capture_output=True, text=True)
    el = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise SystemExit(f"dampfit diagnose: exit {r.returncode}\n{r.stderr[-2000:]}")
    d = json.loads(doc_path.read_text())
    groups = d["control"]["groups"] if d.get("control") else []
    laws = {k: [round(c, 4) for c in v["coefficients"]]
            for k, v in ((d["control"] or {}).get("control") or {}).get("params", {}).items()
            if k in TRUTH.laws}
    per = [{"current_a": g["input"], "holdout_nrmse": g["holdout_nrmse"],
            "yield_force_n": g["yield_force_n"]} for g in groups]
    met = (el <= TARGETS["command_s"] and len(per) == len(CURRENTS)
           and all(g["holdout_nrmse"] is not None and g["holdout_nrmse"] <= (
               TARGETS["holdout_at_zero_current"] if g["current_a"] == 0.0
               else TARGETS["holdout_per_current"]) for g in per))
    print(json.dumps({"benchmark": "mr_newlab", "files": files, "command_s": round(el, 1),
                      "family": d["device"]["family"], "model": d["final_model"],
                      "lab_preprocessing": [(x["preprocessing"], x["tests"])
                                            for x in d.get("lab_preprocessing", [])],
                      "per_current": per, "laws": laws,
                      "truth": {k: v.coefficients for k, v in TRUTH.laws.items()},
                      "targets": TARGETS, "met": met}, indent=2, default=str))


if __name__ == "__main__":
    main()
