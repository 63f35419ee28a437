"""The hidden pairs and triples of ``tests/fitting/test_diagnose_pairs`` and
``test_diagnose_triples`` on either independent bench, as JSON: per case the truth (sizes drawn
from the seed), what was found, each size's relative error, the final held-out NRMSE, the
diagnosis time, and whether the case passes the tests' rule (the effects named, nothing else,
sizes within 10 %, 15 % for a by-pass force ratio, held-out under 2 %).

    python benchmarks/diagnose_triples.py [--bench 1|2] [--seed N] [--pairs] [--triples]

Bench 1 is ``tests/fitting/independent.py`` (the base damper fixed); bench 2 is
``tests/fitting/independent2.py`` (written from the physics alone, the base damper drawn at
random, a lab's programme in German-locale files).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dampfit.bench.ingest import ingest
from dampfit.fitting.diagnosis import diagnose, diagnosis_document
from tests.fitting import independent as ind1
from tests.fitting import independent2 as ind2
from tests.fitting.test_diagnose_pairs import PAIRS
from tests.fitting.test_diagnose_triples import TRIPLES, check, draw


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", type=int, default=2, choices=(1, 2))
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--pairs", action="store_true")
    ap.add_argument("--triples", action="store_true")
    a = ap.parse_args()
    cases = []
    if a.pairs or not a.triples:
        cases += [tuple(e) for _, (_, e) in PAIRS.items()]
    if a.triples or not a.pairs:
        cases += [tuple(t) for t in TRIPLES]
    out = {"benchmark": "diagnose_triples", "bench": a.bench, "seed": a.seed,
           "cpus": os.cpu_count(), "load_average_1min": os.getloadavg()[0], "cases": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i, effects in enumerate(cases):
            rng = np.random.default_rng([a.seed, i])
            folder = Path(tmp) / str(i)
            if a.bench == 2:
                truth = ind2.draw_truth(rng, effects)
                ind2.write_campaign(folder, truth, seed=a.seed * 1000 + i)
            else:
                truth = draw(effects, rng)
                ind1.write_campaign(folder, truth, seed=a.seed * 1000 + i)
            t0 = time.perf_counter()
            d = diagnosis_document(diagnose(ingest([folder]), progress=False))
            el = time.perf_counter() - t0
            wrong = check(d, effects, truth)
            found = {f["effect"]: {k: round(v["value"] / truth[k] - 1.0, 4) for k, v in
                                   f["params"].items() if k in truth} for f in d["findings"]}
            out["cases"].append({"effects": effects, "truth": truth, "passes": not wrong,
                                 "wrong": wrong, "found_relative_error": found,
                                 "holdout_nrmse": d["final_metrics"]["holdout_nrmse"],
                                 "diagnose_s": round(el, 1)})
            print(f"{'+'.join(effects)}: {'ok' if not wrong else '; '.join(wrong)} "
                  f"({el:.0f} s)", file=sys.stderr, flush=True)
    out["passed"] = sum(c["passes"] for c in out["cases"])
    out["of"] = len(out["cases"])
    out["worst_s"] = max(c["diagnose_s"] for c in out["cases"])
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
