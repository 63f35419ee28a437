"""Wall time of the diagnosis of the twelve hidden pairs of ``tests/fitting/test_diagnose_pairs``
(campaigns from the independent bench, ``tests/fitting/independent.py``), as JSON: per pair the
generation time, the diagnosis time, what was found against the truth; the worst case against
the 60 s target.

    python benchmarks/diagnose_pairs.py [NAME ...]
"""
from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from dampfit.bench.ingest import ingest
from dampfit.fitting.diagnosis import diagnose, diagnosis_document
from tests.fitting import independent as ind
from tests.fitting.test_diagnose_pairs import PAIRS


def main(names: list[str]) -> None:
    out = {"benchmark": "diagnose_pairs", "cpus": os.cpu_count(),
           "load_average_1min": os.getloadavg()[0], "target_s": 60.0, "cases": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for name in names or list(PAIRS):
            truth, _ = PAIRS[name]
            t0 = time.perf_counter()
            folder = ind.write_campaign(Path(tmp) / name, truth,
                                        seed=100 + list(PAIRS).index(name))
            t1 = time.perf_counter()
            d = diagnosis_document(diagnose(ingest([folder]), progress=False))
            t2 = time.perf_counter()
            out["cases"][name] = {
                "generate_s": round(t1 - t0, 2), "diagnose_s": round(t2 - t1, 2),
                "truth": truth,
                "found": {f["effect"]: {k: v["value"] for k, v in f["params"].items()}
                          for f in d["findings"]},
                "holdout_nrmse": d["final_metrics"]["holdout_nrmse"]}
            print(f"{name}: {t2 - t1:.1f} s", file=sys.stderr)
    worst = max(out["cases"].items(), key=lambda kv: kv[1]["diagnose_s"])
    out["worst"] = {"case": worst[0], "diagnose_s": worst[1]["diagnose_s"]}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
