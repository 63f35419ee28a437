"""A check, not part of the package: what the leak-free judge (issue 37, point 5) changes on
the real files and on the independent benches.

The diagnosis judges every effect by its held-out NRMSE.  Until issue 37 an extended model's
folds started from its fit to *all* the cycles (held-out ones included) and the base was
measured "alike" from its own such fit: ``diagnose(..., leak_free=False)``.  The leak-free
judge (the default) fits every fold from that fold's training cycles only: the base's folds
from starting values read off them, every extended model's from its parent's fit in the same
fold plus the effect's own starts (its named starts, its catalogue starts on the parent's fold
values, the delays the parent fold's residual suggests, a play from the smallest training
stroke; several ranked by their first cost, the best two fitted).

Per case it prints both judges' findings, base held-out (cold; and alike for the old judge),
final held-out and time, as JSON.

Run: python docs/checks/leak_free_judge.py [brfd] [fsae] [labcontrol] [pairs]
"""
from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT))

from dampfit.bench.ingest import IngestOptions, ingest  # noqa: E402
from dampfit.fitting.diagnosis import diagnose, diagnosis_document  # noqa: E402

REAL = ROOT.parent / "shared" / "real-data"


def row(name, camp):
    out = {"case": name}
    for lf in (False, True):
        t0 = time.perf_counter()
        d = diagnosis_document(diagnose(camp, progress=False, leak_free=lf))
        out["leak_free" if lf else "old"] = {
            "findings": [f["effect"] for f in d["findings"]],
            "base_holdout": d["base_metrics"]["holdout_nrmse"],
            "base_holdout_alike": d["base_metrics"]["holdout_nrmse_alike"],
            "final_holdout": d["final_metrics"]["holdout_nrmse"],
            "family": d["device"]["family"] if isinstance(d["device"], dict) else None,
            "holdout_alike_warning": "diagnosis.holdout_alike" in d["warning_kinds"],
            "s": round(time.perf_counter() - t0, 1)}
    print(json.dumps(out), flush=True)


def main(what):
    what = set(what) or {"brfd", "fsae", "pairs"}
    if "brfd" in what:
        for f in ("1Hz22lbtension.csv", "0.5Hz22lbtension.csv", "1Hz35lbtension.csv"):
            opts = IngestOptions()
            opts.condition.keep_cycles = 2
            row(f, ingest([REAL / "brfd-2022" / f], opts))
    if "fsae" in what:
        for f in sorted((REAL / "fsae-dyno").glob("t2*.csv"))[:1]:
            row(f.name, ingest([f]))
    if "pairs" in what:
        from tests.fitting import independent as ind
        from tests.fitting.test_diagnose_pairs import PAIRS
        with tempfile.TemporaryDirectory() as tmp:
            for name, (truth, _) in PAIRS.items():
                folder = ind.write_campaign(Path(tmp) / name, truth,
                                            seed=100 + list(PAIRS).index(name))
                row(name, ingest([folder]))


if __name__ == "__main__":
    main(sys.argv[1:])
