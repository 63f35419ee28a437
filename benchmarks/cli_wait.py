"""What a user waits for, whole commands with start-up: ``dampfit --help``, ``dampfit plan``
and ``dampfit fit`` of the 17-test yaw-damper campaign, each the best of N runs in a fresh
process, as JSON.  With ``--compare OTHER`` the same commands of another install (e.g. an
older checkout's ``.venv/bin/dampfit``) run interleaved with this one's, so a change in the
machine's load hits both alike.

    python benchmarks/cli_wait.py [--repeat 5] [--compare /path/to/other/.venv/bin/dampfit]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    el = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr[-500:]}")
    return el


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--compare", metavar="DAMPFIT", help="another install's dampfit executable")
    args = ap.parse_args()
    here = str(Path(sys.executable).with_name("dampfit"))
    exes = {"this": here}
    if args.compare:
        exes["other"] = args.compare
    tmp = Path(tempfile.mkdtemp(prefix="dampfit-wait-"))
    camp = tmp / "campaign"
    subprocess.run([here, "bench", "yaw-damper-full", "--model", "maxwell", "--out", str(camp)],
                   check=True, capture_output=True)
    cmds = {"help": ["--help"], "plan": ["plan", "crh380b-4hz"],
            "fit": ["fit", str(camp), "--model", "maxwell", "--quiet", "--force",
                    "--json", str(tmp / "fit.json")]}
    for exe in exes.values():  # warm the file cache and numba's on-disk cache once
        wall([exe, *cmds["fit"]])
    best = {k: {c: float("inf") for c in cmds} for k in exes}
    for _ in range(args.repeat):
        for c, a in cmds.items():
            for k, exe in exes.items():
                best[k][c] = min(best[k][c], wall([exe, *a]))
    out = {"benchmark": "cli_wait", "cpus": os.cpu_count(), "load_avg": os.getloadavg(),
           "repeat": args.repeat, "executables": exes,
           "seconds": {k: {c: round(v, 3) for c, v in d.items()} for k, d in best.items()}}
    if "other" in exes:
        out["this_over_other"] = {c: round(best["this"][c] / best["other"][c], 3) for c in cmds}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
