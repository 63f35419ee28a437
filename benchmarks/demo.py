"""The README's first command as a user waits for it: ``dampfit demo`` run as a subprocess,
start-up included, first with an empty numba cache (what the first run after an install
costs: the kernel compiled into the cache), then twice with that cache (a later run).
Prints JSON.

    python benchmarks/demo.py
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _run(out: Path, env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "dampfit", "demo", "--out", str(out), "--force"],
                   check=True, capture_output=True, env=env)
    return time.perf_counter() - t0


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba-cache")}
        cold = _run(Path(tmp) / "cold", env)
        warm = [_run(Path(tmp) / f"warm{i}", env) for i in range(2)]
    print(json.dumps({"benchmark": "demo", "cpus": os.cpu_count(),
                      "first_run_s": cold, "later_runs_s": warm,
                      "targets": {"first_run_s": 60.0}}, indent=2))


if __name__ == "__main__":
    main()
