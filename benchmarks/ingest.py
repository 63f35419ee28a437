"""Ingestion throughput and peak memory on large files.

Writes (once, into --workdir) a large bench CSV and a large Vector ASC log of the bench DBC's
frames, then ingests each in a fresh subprocess and reports rows/s or frames/s and the peak
resident memory of that process (ru_maxrss), as JSON.

The whole command ``dampfit ingest FILE.csv --json OUT`` is timed from outside (a subprocess:
interpreter start-up, imports, reading, conditioning, characteristics, JSON), best of
``--repeat``, beside ``pandas.read_csv`` of the same file (in a fresh process, the call alone,
best of ``--repeat``; and as a whole ``python -c "import pandas; pandas.read_csv(...)"``).
``csv_phases`` says where the command's time goes (imports, numba's first dispatch, reader,
conditioning, characteristics, quality checks).  ``csv_reference_command_s`` is a
straightforward script of the least an ingest does (pandas.read_csv, scipy's zero-phase
low-pass of displacement and force, np.gradient), as a whole process: the floor against which
the command's ratio to ``read_csv`` alone is to be read.

    python benchmarks/ingest.py [--csv-rows 2000000] [--can-gb 1.0] [--workdir /tmp/dampfit-bench]
                                [--repeat 3] [--csv-only]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))


def make_csv(path: Path, rows: int) -> None:
    if path.exists():
        return
    t = np.arange(rows) / 1000.0
    x = 25.0 * np.sin(2 * np.pi * 0.5 * t) * np.minimum(1, t / 2)
    f = 5000.0 * np.cos(2 * np.pi * 0.5 * t) * np.minimum(1, t / 2)
    with open(path, "w") as fh:
        fh.write("time_s,displacement_mm,force_n,temperature_c\n")
        chunk = 200_000
        for a in range(0, rows, chunk):
            b = min(rows, a + chunk)
            block = np.column_stack([t[a:b], x[a:b], f[a:b], np.full(b - a, 25.0)])
            np.savetxt(fh, block, fmt=["%.3f", "%.5f", "%.2f", "%.2f"], delimiter=",")


def make_asc(path: Path, gigabytes: float, traffic: int = 0) -> int:
    """A Vector ASC log with displacement (500 Hz) and force (1 kHz) frames of the bench DBC,
    written in blocks with numpy formatting (python-can's writer is too slow for 1 GB).
    ``traffic`` other frames (ids the DBC does not know) follow every force frame: the log of a
    vehicle bus where the damper signals are a small part."""
    target = int(gigabytes * 1e9)
    if path.exists() and path.stat().st_size >= 0.95 * target:
        return int(path.stat().st_size / 62)
    n_frames = 0

    def payload(raw: np.ndarray, counter: np.ndarray) -> list[str]:
        # 32-bit little-endian signal at bit 0, 4-bit counter at bit 56 (see datasets/bench.dbc)
        b = np.zeros((len(raw), 8), dtype=np.uint8)
        b[:, :4] = raw.astype("<i4").view(np.uint8).reshape(-1, 4)
        b[:, 7] = counter & 0xF
        return [" ".join(f"{v:02X}" for v in row) for row in b]

    with open(path, "w") as fh:
        fh.write("date Mon Mar 2 09:00:00.000 am 2026\nbase hex  timestamps absolute\n"
                 "internal events logged\nBegin Triggerblock Mon Mar 2 09:00:00.000 am 2026\n")
        k = 0
        block = 100_000  # force samples per block
        while fh.tell() < target:
            i = np.arange(k, k + block)
            ts = i / 1000.0
            x = np.round(25.0 * np.sin(2 * np.pi * 0.5 * ts) / 1e-4)
            f = np.round(5000.0 * np.cos(2 * np.pi * 0.5 * ts) / 1e-2)
            dp = payload(x[::2], i[::2] // 2)
            fp = payload(f, i)
            lines = []
            for j in range(block):
                if j % 2 == 0:
                    lines.append(f"{ts[j]:.6f} 1  110             Rx   d 8 {dp[j // 2]}")
                lines.append(f"{ts[j] + 0.002:.6f} 1  111             Rx   d 8 {fp[j]}")
                for q in range(traffic):
                    lines.append(f"{ts[j] + 0.0021 + q * 1e-5:.6f} 1  {0x300 + q:X}"
                                 f"             Rx   d 8 {fp[j]}")
            fh.write("\n".join(lines) + "\n")
            n_frames += len(lines)
            k += block
        fh.write("End TriggerBlock\n")
    return n_frames


CHILD = r"""
import json, resource, sys, time
t_start = time.perf_counter()
sys.path.insert(0, {root!r})
from dampfit.bench.ingest import IngestOptions, ingest
from dampfit.bench.readers.canlog import CanOptions, read_can
t0 = time.perf_counter()
kind, path, dbc = sys.argv[1], sys.argv[2], sys.argv[3]
if kind == "csv":
    camp = ingest([path])
    n = sum(len(t.t) for t in camp.tests)
    extra = {{"tests": len(camp), "frequency_hz": camp.tests[0].nominal.frequency,
              "cycles": camp.tests[0].meta["cycles"]}}
elif kind == "csv-reader":  # the reader alone (no conditioning)
    from dampfit.bench.readers.csvtext import read_text, _scan_lines
    import numpy as np
    import pandas
    t0 = time.perf_counter()
    # numba's first dispatch in a process loads its registries (~0.5 s, paid once by any
    # command, like an import): timed apart
    _scan_lines(np.zeros(1, np.uint8), np.zeros(256, np.bool_), -1)
    numba_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    n = len(read_text(path)[0].t)
    extra = {{"numba_first_dispatch_s": numba_first}}
elif kind == "phases":  # where the whole command's time goes, in one process
    import numpy as np
    from dampfit.bench.readers.csvtext import _scan_lines
    from dampfit.bench.readers.csvtext import read_text
    from dampfit.bench.condition import condition
    from dampfit.bench.characteristics import characteristics, fv_table
    from dampfit.bench.quality import assess
    from dampfit.bench.campaign import Campaign
    import dampfit.cli.main  # noqa: F401  (what the command imports besides)
    ph = {{"imports_s": time.perf_counter() - t_start}}
    t1 = time.perf_counter()
    _scan_lines(np.zeros(1, np.uint8), np.zeros(256, np.bool_), -1)
    ph["numba_first_dispatch_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    rec = read_text(path)[0]
    ph["read_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    tests, _ = condition(rec)
    ph["condition_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    camp = Campaign(tests)
    for t in camp.tests:
        t.meta["characteristics"] = characteristics(t)
    fv_table(camp)
    ph["characteristics_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    for t in camp.tests:
        assess(t)
    ph["quality_s"] = time.perf_counter() - t1
    n = len(rec.t)
    extra = ph
elif kind == "pandas":  # the reference: pandas' C parser on the same file, nothing else
    import pandas
    c0 = time.process_time()
    t0 = time.perf_counter()
    n = len(pandas.read_csv(path))
    extra = {{"cpu_seconds": time.process_time() - c0}}
else:
    rec, summ = read_can(path, CanOptions(dbc=dbc))
    n = summ.frames
    extra = {{"samples": len(rec.t)}}
el = time.perf_counter() - t0
print(json.dumps({{"seconds": el, "items": n, "peak_rss_mb":
                  resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, **extra}}))
"""


def wall(cmd: list[str], repeat: int) -> tuple[float, float]:
    """Best wall time of a whole command in a fresh process (start-up included), and the
    least CPU time (user + system) of the runs: on a shared machine the CPU time moves less
    with the other users' load than the wall time."""
    best, cpu = float("inf"), float("inf")
    for _ in range(repeat):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        el = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if out.returncode != 0:
            raise SystemExit(out.stderr)
        best = min(best, el)
        cpu = min(cpu, r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
    return best, cpu


def best_of(kind: str, path: Path, repeat: int) -> dict:
    runs = [measure(kind, path) for _ in range(repeat)]
    return min(runs, key=lambda r: r["seconds"])


def measure(kind: str, path: Path) -> dict:
    code = CHILD.format(root=str(ROOT / "src"))
    out = subprocess.run([sys.executable, "-c", code, kind, str(path),
                          str(ROOT / "src" / "dampfit" / "datasets" / "bench.dbc")],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(out.stderr)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    r["file_mb"] = path.stat().st_size / 1e6
    r["per_second"] = r["items"] / r["seconds"]
    return r


REFERENCE = """\
import numpy as np, pandas
from scipy.signal import butter, sosfiltfilt
df = pandas.read_csv({path!r})
t = df.iloc[:, 0].to_numpy()
fs = (len(t) - 1) / (t[-1] - t[0])
sos = butter(4, 20.0 / (fs / 2), output="sos")
x = sosfiltfilt(sos, df.iloc[:, 1].to_numpy())
f = sosfiltfilt(sos, df.iloc[:, 2].to_numpy())
v = np.gradient(x, t)
"""


IN_PROCESS = """
import json, sys, time
sys.path.insert(0, {src!r})
import pandas as pd
from dampfit.bench.ingest import ingest
ingest([{path!r}])
def best(f):
    out = []
    for _ in range({repeat}):
        t0 = time.perf_counter(); f(); out.append(time.perf_counter() - t0)
    return min(out)
print(json.dumps({{"read_csv_s": best(lambda: pd.read_csv({path!r})),
                  "ingest_s": best(lambda: ingest([{path!r}]))}}))
""".replace("{src!r}", repr(str(ROOT / "src")))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--csv-rows", type=int, default=2_000_000)
    ap.add_argument("--can-gb", type=float, default=1.0)
    ap.add_argument("--traffic-gb", type=float, default=1.0,
                    help="size of a second log where 9 of 10 frames are other bus traffic")
    ap.add_argument("--scaling", action="store_true",
                    help="also read 1/4 and 1/2 of --can-gb to show how memory scales")
    ap.add_argument("--workdir", default="/tmp/dampfit-bench")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs (timings)")
    ap.add_argument("--csv-only", action="store_true", help="only the CSV measurements")
    args = ap.parse_args()
    wd = Path(args.workdir)
    wd.mkdir(parents=True, exist_ok=True)
    res = {"benchmark": "ingest", "cpus": os.cpu_count()}
    csv = wd / f"bench_{args.csv_rows}.csv"
    t0 = time.perf_counter()
    make_csv(csv, args.csv_rows)
    res["csv_write_s"] = time.perf_counter() - t0
    r = measure("csv", csv)
    r["rows_per_s"] = r.pop("per_second")
    res["csv"] = r
    # the reader side by side with pandas.read_csv of the same file (imports excluded)
    rd, pd_ = best_of("csv-reader", csv, args.repeat), best_of("pandas", csv, args.repeat)
    res["csv_reader_s"] = rd["seconds"]
    res["csv_reader_numba_first_dispatch_s"] = rd["numba_first_dispatch_s"]
    res["csv_pandas_read_csv_s"] = pd_["seconds"]
    res["csv_reader_over_pandas"] = rd["seconds"] / pd_["seconds"]
    # the whole command, as a user runs it, against pandas.read_csv alone
    out = wd / "ingest.json"
    cmd = wall([sys.executable, "-m", "dampfit", "ingest", str(csv), "--json", str(out),
                "--force"], args.repeat)
    pd_cmd = wall([sys.executable, "-c", f"import pandas; pandas.read_csv({str(csv)!r})"],
                  args.repeat)
    # a straightforward reference of the least an ingest does: read, then low-pass the
    # displacement and the force (zero phase, 4th-order Butterworth, scipy) and differentiate
    # the displacement; nothing else (no turning points, cycles, characteristics, checks)
    ref = wall([sys.executable, "-c", REFERENCE.format(path=str(csv))], args.repeat)
    pd_cpu = min(measure("pandas", csv)["cpu_seconds"] for _ in range(args.repeat))
    res["csv_command_s"], res["csv_command_cpu_s"] = cmd
    res["csv_pandas_command_s"] = pd_cmd[0]
    res["csv_pandas_read_csv_cpu_s"] = pd_cpu
    res["csv_command_over_pandas_read_csv"] = cmd[0] / pd_["seconds"]
    res["csv_command_over_pandas_read_csv_cpu"] = cmd[1] / pd_cpu
    res["csv_command_over_pandas_command"] = cmd[0] / pd_cmd[0]
    res["csv_pandas_command_over_pandas_read_csv"] = pd_cmd[0] / pd_["seconds"]
    res["csv_reference_command_s"] = ref[0]
    res["csv_reference_command_over_pandas_read_csv"] = ref[0] / pd_["seconds"]
    # in one process, start-up and first dispatch not counted (issue 39, point 7): the file
    # read by pandas.read_csv, then ingested, each best of --repeat, after a warm-up ingest
    ip = json.loads(subprocess.run([sys.executable, "-c", IN_PROCESS.format(
        path=str(csv), repeat=args.repeat)], capture_output=True, text=True,
        check=True).stdout)
    res["csv_in_process"] = ip | {"ingest_over_read_csv": ip["ingest_s"] / ip["read_csv_s"]}
    ph = best_of("phases", csv, args.repeat)
    res["csv_phases"] = {k: v for k, v in ph.items() if k.endswith("_s") and k != "seconds"}
    # the floor of any command that reads bench data: interpreter start-up, imports, numba's
    # first dispatch (it loads numba's registries, and scipy.linalg with them)
    res["python_startup_s"] = wall([sys.executable, "-c", "pass"], args.repeat)[0]
    res["csv_fixed_cost_s"] = res["python_startup_s"] + ph["imports_s"] \
        + ph["numba_first_dispatch_s"]
    res["targets"] = {"csv_reader_over_pandas": 5.0, "csv_command_over_pandas_read_csv": 5.0,
                      "csv_in_process.ingest_over_read_csv": 5.0}
    if args.csv_only:
        print(json.dumps(res, indent=2))
        return
    asc = wd / f"bench_{args.can_gb:g}gb.asc"
    t0 = time.perf_counter()
    make_asc(asc, args.can_gb)
    res["asc_write_s"] = time.perf_counter() - t0
    r = measure("can", asc)
    r["frames_per_s"] = r.pop("per_second")
    res["can_asc"] = r
    if args.scaling:
        res["can_asc_scaling"] = []
        for frac in (0.25, 0.5):
            p = wd / f"bench_{args.can_gb * frac:g}gb.asc"
            make_asc(p, args.can_gb * frac)
            q = measure("can", p)
            q["frames_per_s"] = q.pop("per_second")
            res["can_asc_scaling"].append(q)
        res["can_asc_scaling"].append(r)
        # peak memory against decoded samples: the slope is the cost of one decoded sample
        xs = np.array([q["samples"] for q in res["can_asc_scaling"]], float)
        ys = np.array([q["peak_rss_mb"] for q in res["can_asc_scaling"]])
        slope, icpt = np.polyfit(xs, ys, 1)
        res["can_bytes_per_decoded_sample"] = slope * 1024 * 1024
        res["can_fixed_mb"] = icpt
    if args.traffic_gb > 0:
        p = wd / f"bench_{args.traffic_gb:g}gb_traffic.asc"
        make_asc(p, args.traffic_gb, traffic=9)
        r = measure("can", p)
        r["frames_per_s"] = r.pop("per_second")
        res["can_asc_bus_traffic"] = r
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
