"""What a user waits for before anything happens: ``dampfit --help`` and ``dampfit plan``
against ``python -c "import numpy"`` (each the best of 5 runs in a fresh process), as JSON.

    python benchmarks/startup.py
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time


def best(cmd: list[str], n: int = 5) -> float:
    out = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=False)
        out = min(out, time.perf_counter() - t0)
    return out


def main() -> None:
    py = sys.executable
    cli = [py, "-m", "dampfit"]
    ref = best([py, "-c", "import numpy"])
    res = {"benchmark": "startup", "cpus": os.cpu_count(), "import_numpy_s": ref}
    for label, args in (("help", ["--help"]), ("plan", ["plan", "crh380b-4hz"]),
                        ("models", ["models"])):
        s = best(cli + args)
        res[f"{label}_s"] = s
        res[f"{label}_over_numpy"] = s / ref
    res["targets"] = {"help_over_numpy": 3.0, "plan_over_numpy": 3.0}
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
