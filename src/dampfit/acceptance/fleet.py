"""A lot of dampers in one batch, on Dask: ingest, fit, card and acceptance per damper.

``ROOT`` holds one campaign per damper — a folder or a log file per serial number (its name).
Each damper is one task (:func:`process_damper`, a pure function of its inputs: it reads the
damper's files, which the workers must see, and returns its row, its card and its acceptance).
The client keeps no per-damper state: it submits a sliding window of tasks, and writes each
result as it arrives (the card, one JSON line of ``fleet.jsonl``); a damper whose task fails is
a row with its error, never the end of the batch.  A re-run skips the dampers whose input hash
(their files, the specification, the model, the tool version) is unchanged.  At the end
``fleet.parquet`` and ``fleet.csv`` (one row per damper) are written from ``fleet.jsonl``, with
the outliers (robust z-score of the fitted parameters) and the fleet report.

Local cluster by default (``workers`` processes, one thread each), an existing cluster with
``scheduler="tcp://host:8786"``; ``workers=0`` runs in this process without Dask (the reference
the tests compare the cluster's table with).

The local cluster runs in a process of its own (:class:`_ClusterProcess`), its output in
``OUT/dask.log``.  A worker that dies mid-batch is restarted by its nanny and its tasks go to
the others (the table is the one of a clean run); the batch reads the scheduler's events and
says so in one line.  What used to reach the terminal then were KeyError tracebacks of
multiprocessing's resource tracker: they come from the tracker itself being killed (it is the
first ``python -c "from multiprocessing..."`` process of the batch, so killing the workers by
name kills it too; a worker's death alone prints nothing).  The tracker is relaunched empty and
prints a traceback for every semaphore of the nannies' queues it is then asked to forget.  That
cannot be prevented from outside multiprocessing (the semaphores of a spawned process are
always registered); it is now part of the cluster's log, not of the batch's output.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from dampfit.common.overrides import Overridable
from dampfit.common.errors import InputError
from dampfit.common.output import atomic_write
from dampfit.common.progress import Progress

DATA_SUFFIXES = {".csv", ".txt", ".dat", ".tsv", ".blf", ".asc", ".mf4", ".xlsx"}
OUTLIER_Z = 3.5        # robust z-score (0.6745 (x - median) / MAD) beyond which a damper is
                       # an outlier of the fleet, raised so that a whole fleet of normal
                       # dampers has a 1 % chance of one false alarm over all its parameters
FALSE_ALARM = 0.01


class BatchError(InputError):
    """A batch that cannot start: the root folder, the specification or the output folder is unusable."""


def dampers(root: Path, exclude: Path | None = None) -> list[tuple[str, Path]]:
    """The dampers of a batch: every folder and every data file directly in ``root``.

    Hidden entries and the output folder ``exclude`` are skipped; a data file is one with a
    suffix of ``DATA_SUFFIXES``.

    Parameters
    ----------
    root : pathlib.Path
        The folder of campaigns, one per damper.
    exclude : pathlib.Path, optional
        A folder inside ``root`` to leave out (the batch's output).

    Returns
    -------
    list of (str, pathlib.Path)
        ``(serial, path)`` sorted by name; the serial is the folder's name or the file's stem.

    Raises
    ------
    BatchError
        ``root`` is not a folder, or holds no campaign.
    """
    root = Path(root)
    if not root.is_dir():
        raise BatchError(f"{root}: not a folder of damper campaigns")
    out = []
    for p in sorted(root.iterdir()):
        if p.name.startswith(".") or (exclude is not None and p.resolve() == exclude.resolve()):
            continue
        if p.is_dir() or p.suffix.lower() in DATA_SUFFIXES:
            out.append((p.stem if p.is_file() else p.name, p))
    if not out:
        raise BatchError(f"{root}: no damper campaign in it (folders or data files)")
    return out


def input_hash(path: Path, spec_text: str, model: str, version: str) -> str:
    """The hash of everything a damper's result depends on, for skipping it on a re-run.

    Parameters
    ----------
    path : pathlib.Path
        The damper's folder (every file in it, recursively) or log file (with its ``.json``
        sidecar when there is one).
    spec_text : str
        The specification file's text.
    model : str
        The model name.
    version : str
        The tool version.

    Returns
    -------
    str
        SHA-256 (hexadecimal) of the model, version, specification, and of each file's path
        (relative to the parent of ``path``) and bytes.
    """
    h = hashlib.sha256()
    h.update(f"{model}\0{version}\0{spec_text}\0".encode())
    if path.is_file():  # a log and its sidecar (the CAN log's manifest: DBC, plan)
        side = path.with_name(path.name + ".json")
        files = [path] + ([side] if side.is_file() else [])
    else:
        files = sorted(x for x in path.rglob("*") if x.is_file())
    for f in files:
        h.update(str(f.relative_to(path.parent)).encode() + b"\0")
        with open(f, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()


def process_damper(serial: str, path: str, spec_text: str, model: str, digest: str,
                   rig_text: str = "") -> dict:
    """One damper of a batch: ingest, fit, card and acceptance (one Dask task).

    A pure function of its inputs apart from reading the damper's files; it never raises: an
    error becomes a row with ``"verdict": "error"`` and the exception's type and message.

    Parameters
    ----------
    serial : str
        The damper's serial number.
    path : str
        Its campaign (folder or log file).
    spec_text : str
        The specification's TOML text (parsed here, so the task carries no objects).
    model : str
        The damper model to fit.
    digest : str
        Its :func:`input_hash`, stored in the row.
    rig_text : str
        The rig file's TOML text (:mod:`dampfit.bench.rig`), taken out of every test before
        the fit; empty: none.

    Returns
    -------
    dict
        ``row`` (serial, verdict, fitted parameters and their standard errors, measured forces
        [kN], mean temperature [degC], test date, warnings, hash, ``elapsed_s`` [s]), and, when
        it succeeded, ``card`` (the card's JSON document) and ``accept`` (the verdict of
        :func:`dampfit.acceptance.accept`).
    """
    import tempfile

    t0 = time.perf_counter()
    try:
        from dampfit.acceptance import accept, load_spec
        from dampfit.bench.ingest import ingest

        from dampfit.fitting.identify import identify

        with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as fh:
            fh.write(spec_text)
        try:
            spec = load_spec(fh.name)
        finally:
            Path(fh.name).unlink(missing_ok=True)
        opts = None
        if rig_text:
            from dampfit.bench.ingest import IngestOptions
            from dampfit.bench.rig import load_rig

            with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as fh:
                fh.write(rig_text)
            try:
                opts = IngestOptions(rig=load_rig(fh.name))
                opts.rig.source = "the batch's rig file"
            finally:
                Path(fh.name).unlink(missing_ok=True)
        camp = ingest([path], opts)
        res = identify(camp, model, progress=False)
        card = res.card([path])
        acc = accept(camp, spec, card)
        row = {"serial": serial, "verdict": acc.verdict, "error": None,
               "tests": len(camp), "nrmse": res.metrics["nrmse"],
               "converged": res.converged, "failed_checks": acc.failed}
        for name, v in res.values.items():
            if res.model.params[name].vary:
                row[name] = v
                row[f"{name}_stderr"] = res.stderr.get(name)
        for p in acc.points:
            row[f"{p['direction']}_{p['velocity_mms']:g}mms_kn"] = p["measured_kn"]
        temps = [float(np.mean(t.temperature)) for t in camp.tests if t.temperature is not None]
        row["temperature_c"] = float(np.mean(temps)) - 273.15 if temps else None
        row["test_date"] = _test_date(Path(path))
        row["warnings"] = "; ".join(list(camp.warnings) + list(res.warnings))
        out = {"row": row, "card": card.to_dict(), "accept": acc.to_dict()}
    except Exception as exc:  # recorded, never the end of the batch
        out = {"row": {"serial": serial, "verdict": "error",
                       "error": f"{type(exc).__name__}: {exc}", "warnings": ""}}
    out["row"]["hash"] = digest
    out["row"]["elapsed_s"] = time.perf_counter() - t0
    return out


def _test_date(path: Path) -> str | None:
    """The campaign's date: its manifest's, else the newest data file's modification time."""
    import datetime as _dt

    man = path / "manifest.json" if path.is_dir() else None
    if man is not None and man.is_file():
        try:
            meta = json.loads(man.read_text()).get("meta", {})
            for k in ("date", "start", "started"):
                if meta.get(k):
                    return str(meta[k])
        except ValueError:
            pass
    files = [path] if path.is_file() else [x for x in path.rglob("*") if x.is_file()]
    if not files:
        return None
    ts = max(f.stat().st_mtime for f in files)
    return _dt.datetime.fromtimestamp(ts, _dt.timezone.utc).isoformat(timespec="seconds")


def _previous(jsonl: Path) -> dict[str, dict]:
    rows = {}
    if jsonl.is_file():
        for line in jsonl.read_text(encoding="utf-8").splitlines():
            try:
                r = json.loads(line)
            except ValueError:
                continue  # a line cut by a killed run
            rows[r["serial"]] = r
    return rows


@dataclass(frozen=True)
class BatchOptions(Overridable):
    """How a batch runs (:func:`run_batch`).

    Attributes
    ----------
    model : str
        The damper model fitted to each damper.
    workers : int
        Worker processes of the local cluster; 0 runs in this process without Dask.
    scheduler : str or None
        Address of an existing Dask scheduler (``tcp://host:8786``) instead of a local cluster.
    progress : bool
        Show the progress line on stderr.
    window : int or None
        Tasks in flight at once; default four per worker.
    rig : str, pathlib.Path or None
        The rig file (``dampfit calibrate``) the lot was measured on: taken out of every
        damper's tests; part of each damper's input hash.
    store : str, pathlib.Path or None
        The history store (:mod:`dampfit.acceptance.history`): every damper processed is
        recorded there, after its parameters were compared with its last record there (the
        fleet table's ``drift`` and ``drifted``); None: no store.
    lot : str or None
        The lot's name in the store (default the root folder's name).
    """

    model: str = "maxwell"
    workers: int = 2
    scheduler: str | None = None
    progress: bool = True
    window: int | None = None
    rig: object = None
    store: object = None
    lot: str | None = None


@dataclass
class BatchSummary:
    """What a batch did (the summary of ``dampfit batch``).

    Attributes
    ----------
    dampers, processed, skipped, failed, passed : int
        Dampers in the lot, processed now, unchanged since the last run (skipped), ending in
        an error, passing the specification.
    outliers : list of str
        Serials outside the lot's scatter.
    drifted : list of str
        Serials whose parameters moved more than the lot's scatter since their last record in
        the history store (empty without a store).
    recorded : int
        Records written to the history store.
    where : str
        What ran it (this process, a local Dask cluster, a scheduler's address).
    out, report_path : str
        The output folder and the fleet report's page (``report`` in the JSON).
    lost_workers : list of dict
        Dask workers lost mid-batch, with the dampers they had.
    cluster_ended : bool
        The local cluster ended mid-batch.
    cluster_log : str or None
        Its log file.
    elapsed_s : float
        Time taken [s].
    """

    dampers: int
    processed: int
    skipped: int
    failed: int
    passed: int
    outliers: list
    where: str
    out: str
    report_path: str
    lost_workers: list
    cluster_ended: bool
    cluster_log: str | None
    elapsed_s: float
    drifted: list = field(default_factory=list)
    recorded: int = 0

    def to_dict(self) -> dict:
        """The summary as JSON.

        Returns
        -------
        dict
        """
        d = asdict(self)
        d["report"] = d.pop("report_path")
        return d

    def __getitem__(self, key: str):
        """The summary read by its JSON keys (``s["failed"]``)."""
        return self.report_path if key == "report" else getattr(self, key)

    @property
    def ok(self) -> bool:
        """Every damper passed (no failure, no error)."""
        return self.failed == 0 and self.passed == self.dampers

    def warnings(self) -> list[str]:
        """One line each for workers lost and a cluster that ended mid-batch: what happened,
        what it cost, where the details are.

        Returns
        -------
        list of str
        """
        out = []
        if self.lost_workers:
            n = len(self.lost_workers)
            moved = sorted({d for w in self.lost_workers for d in w["dampers"]})
            out.append(f"warning: {n} Dask worker{'s' if n > 1 else ''} lost mid-batch (killed "
                       f"or crashed): " + (f"{', '.join(moved)} ran again on the other workers"
                                           if moved else "no damper was running on it")
                       + (f"; the cluster's log: {self.cluster_log}" if self.cluster_log
                          else ""))
        if self.cluster_ended:
            out.append(f"warning: the local Dask cluster ended mid-batch (killed?): the dampers "
                       f"it had not finished are error rows; run the batch again to do them "
                       f"(its log: {self.cluster_log})")
        return out

    def report(self) -> str:
        """The summary line and what was written.

        Returns
        -------
        str
        """
        return (f"batch of {self.dampers} dampers on {self.where}: {self.processed} processed, "
                f"{self.skipped} unchanged (skipped); pass {self.passed}, failed "
                f"{self.dampers - self.passed - self.failed}, errors {self.failed}; outliers: "
                f"{', '.join(self.outliers) or 'none'}"
                + (f"; moved beyond the lot's scatter since their last record: "
                   f"{', '.join(self.drifted) or 'none'} ({self.recorded} recorded)"
                   if self.recorded else "")
                + f"; {self.elapsed_s:.1f} s\n"
                f"wrote {self.out}/fleet.parquet, fleet.csv, cards/, report/report.html")


def run_batch(root, spec_path, out=None, options: BatchOptions | None = None,
              **overrides) -> BatchSummary:
    """Run a whole batch (see the module docstring).

    Writes into ``out``: ``cards/<serial>.json`` and ``cards/<serial>.accept.json``,
    ``fleet.jsonl`` (one row per damper, as results arrive), ``fleet.parquet``, ``fleet.csv``
    and ``report/``; with the local cluster, ``dask.log``.

    Parameters
    ----------
    root : str or pathlib.Path
        The folder of damper campaigns (see :func:`dampers`).
    spec_path : str or pathlib.Path
        The specification file.
    out : str or pathlib.Path, optional
        The output folder; default ``root/batch``.
    options : BatchOptions, optional
        The model, the workers or a scheduler, progress, the window of tasks, the rig file.
    **overrides
        Its fields to change (``workers=0``, ``model="ifsd"``).

    Returns
    -------
    BatchSummary

    Raises
    ------
    SpecError
        The specification cannot be used (before any work).
    ModelError
        The model name is unknown.
    BatchError
        ``root`` holds no campaign, or the local cluster did not start.
    """
    o = BatchOptions.of(options, **overrides)
    model, workers, scheduler, progress, window, rig = (o.model, o.workers, o.scheduler,
                                                        o.progress, o.window, o.rig)
    from dampfit.acceptance.spec import load_spec
    from dampfit.models.card import dumps as card_dumps
    from dampfit.common.version import tool_version

    from dampfit import models

    t0 = time.perf_counter()
    root = Path(root)
    out = Path(out) if out is not None else root / "batch"
    spec = load_spec(spec_path)  # a bad spec fails here, before any work
    spec_text = Path(spec_path).read_text(encoding="utf-8")
    rig_text = _rig_text(rig)
    models.get_model(model)
    items = dampers(root, exclude=out)  # before anything is written
    out.mkdir(parents=True, exist_ok=True)
    (out / "cards").mkdir(exist_ok=True)
    version = tool_version()
    jsonl = out / "fleet.jsonl"
    prev = _previous(jsonl)
    todo, kept = _todo(items, prev, spec_text + rig_text, model, version, out)
    # the kept rows first, then each new result as it arrives
    with open(jsonl, "w", encoding="utf-8") as fh:
        for r in kept.values():
            fh.write(json.dumps(r, default=_plain) + "\n")
    prog = Progress("batch", total=len(todo), after_s=0.0, enabled=progress and bool(todo))
    counts = {"done": 0, "failed": 0}

    def write(result: dict) -> None:
        row = result["row"]
        if "card" in result:
            atomic_write(out / "cards" / f"{row['serial']}.json", card_dumps(result["card"]),
                         force=True)
            atomic_write(out / "cards" / f"{row['serial']}.accept.json",
                         json.dumps(result["accept"], indent=2, default=_plain) + "\n",
                         force=True)
        with open(jsonl, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(row, default=_plain) + "\n")
        counts["done"] += 1
        counts["failed"] += row["verdict"] == "error"
        prog.update(counts["done"], detail=f"{counts['failed']} failed")

    lost: list[dict] = []
    cluster_ended, helper = False, None
    if workers == 0 and scheduler is None:
        for serial, path, h in todo:
            write(process_damper(serial, path, spec_text, model, h, rig_text))
        where = "this process (no Dask)"
    elif todo:
        where, lost, cluster_ended, helper = _run_on_dask(
            todo, (spec_text, model, rig_text), write, workers, scheduler, window,
            out / "dask.log")
    else:
        where = "nothing to do"
    prog.done()
    rows = list(_previous(jsonl).values())
    serials = {s for s, _ in items}
    rows = sorted((r for r in rows if r["serial"] in serials), key=lambda r: r["serial"])
    try:
        table = fleet_table(rows)
        recorded = 0
        if o.store is not None:
            recorded = _history(table, dict(items), {s for s, _, _ in todo}, o, out, root)
        _write_tables(table, out)
        report = write_fleet_report(table, spec, out / "report")
    finally:
        if helper is not None:
            helper.close()
    return BatchSummary(
        dampers=len(items), processed=len(todo), skipped=len(kept),
        failed=sum(1 for r in rows if r["verdict"] == "error"),
        passed=sum(1 for r in rows if r["verdict"] == "pass"),
        outliers=[r["serial"] for r in table if r.get("outlier")], where=where, out=str(out),
        report_path=str(report), lost_workers=lost, cluster_ended=cluster_ended,
        cluster_log=None if helper is None else str(helper.log),
        elapsed_s=time.perf_counter() - t0,
        drifted=[r["serial"] for r in table if r.get("drifted")], recorded=recorded)


def _history(table: list[dict], paths: dict, processed: set, o: BatchOptions,
             out: Path, root: Path) -> int:
    """The batch against the history store: each damper's fitted parameters compared with its
    last record (:func:`dampfit.acceptance.history.drift_flags`: ``drift``, ``drifted`` in
    its row), then a record of every damper processed now (not the unchanged ones, already
    recorded) without error.  Returns the records written."""
    from dampfit import models
    from dampfit.acceptance.history import Store, drift_flags, record_of_row

    model = models.get_model(o.model)
    names = [n for n in fitted_columns(table) if n in model.params.names()]
    lot = o.lot or Path(root).resolve().name
    good = [r for r in table if r["verdict"] != "error"]
    with Store(o.store) as st:
        last = {r["serial"]: st.last(r["serial"]) for r in good if r["serial"] in processed}
        flags = drift_flags(good, {k: v for k, v in last.items() if v is not None}, names)
        for r in table:
            f = flags.get(r["serial"])
            r["drift"] = f["drift"] if f else ""
            r["drifted"] = bool(f and f["drifted"])
        n = 0
        for r in good:
            if r["serial"] not in processed:
                continue
            card = out / "cards" / f"{r['serial']}.json"
            st.add(record_of_row(r, model, paths[r["serial"]], lot=lot),
                   card=card.read_text(encoding="utf-8") if card.exists() else None)
            n += 1
    return n


def _rig_text(rig) -> str:
    """The rig file's text, checked (a bad rig file fails here, before any work); empty
    without one."""
    if rig is None:
        return ""
    from dampfit.bench.rig import load_rig

    load_rig(rig)
    return Path(rig).read_text(encoding="utf-8")


def _todo(items, prev: dict, inputs_text: str, model: str, version: str, out: Path):
    """The dampers to process and the rows kept: unchanged inputs give the same result and
    are skipped, a failed damper too (its error is its data's); a card deleted by hand is
    made again.  Returns (todo: [(serial, path, hash)], kept: {serial: row})."""
    todo, kept = [], {}
    for serial, path in items:
        h = input_hash(path, inputs_text, model, version)
        old = prev.get(serial)
        if old is not None and old.get("hash") == h and (
                old.get("verdict") == "error" or (out / "cards" / f"{serial}.json").is_file()):
            kept[serial] = old
        else:
            todo.append((serial, str(path), h))
    return todo, kept


def _run_on_dask(todo: list, task: tuple, write, workers: int, scheduler: str | None,
                 window: int | None, log: Path):
    """The batch's dampers on Dask (an existing scheduler, else a local cluster in a process
    of its own, :class:`_ClusterProcess`): ``window`` tasks in flight, each result written as
    it arrives; a task whose worker died is an error row without a hash.  ``task``: the
    arguments of :func:`process_damper` beside a damper's own (spec text, model, rig text).
    Returns (where it ran, the lost workers, whether our cluster's process ended, its
    helper or None)."""
    from dask.distributed import Client, as_completed

    lost: list[dict] = []
    cluster_ended, helper = False, None

    if scheduler:
        client = Client(scheduler)
        where = f"the Dask cluster at {scheduler}"
    else:
        helper = _ClusterProcess(workers, log)
        client = Client(helper.address)
        where = f"a local Dask cluster of {workers} worker(s)"
    t_start = time.time()
    key_serial: dict[str, str] = {}
    # our cluster's process ending is said below in one line, not by the client's log
    client_log = logging.getLogger("distributed.client")
    level = client_log.level
    if helper is not None:
        client_log.setLevel(logging.CRITICAL)
    try:
        n = window or 4 * max(len(client.scheduler_info().get("workers", {})), 1)
        pending = iter(todo)
        ac = as_completed()

        def submit(item) -> None:
            spec_text, model, rig_text = task
            fut = client.submit(process_damper, item[0], item[1], spec_text, model,
                                item[2], rig_text, pure=False)
            key_serial[fut.key] = item[0]
            ac.add(fut)

        for item in (next(pending, None) for _ in range(n)):
            if item is not None:
                submit(item)
        for fut in ac:
            try:
                result = fut.result()
            except Exception as exc:  # the task never ran to its end: its worker died
                # (KilledWorker, after the scheduler's allowed failures) or the cluster
                # went away; a row with the error, no hash: a re-run tries it again
                serial = key_serial[fut.key]
                result = {"row": {"serial": serial, "verdict": "error",
                                  "error": f"{type(exc).__name__}: "
                                           + " ".join(str(exc).split()), "warnings": "",
                                  "hash": None, "elapsed_s": None}}
            write(result)
            fut.release()
            nxt = next(pending, None)
            if nxt is not None:
                submit(nxt)
        cluster_ended = helper is not None and helper.proc.poll() is not None
        if not cluster_ended:
            lost = _lost_workers(client, t_start, key_serial)
    finally:
        client.close()
        if helper is not None:
            helper.stop()
        client_log.setLevel(level)
    return where, lost, cluster_ended, helper


class _ClusterProcess:
    """The local Dask cluster of a batch (scheduler, one nanny and one worker process per
    worker) in a process of its own, ``python -m dampfit.acceptance.fleet --cluster N``, whose output
    goes to ``log``: the cluster's own diagnostics (a worker that died and was restarted,
    multiprocessing's resource tracker relaunched after it was killed and the KeyError
    tracebacks it then prints for every semaphore it no longer knows) stay in the log, and the
    batch says what they mean in one line (:func:`_lost_workers`).  The process ends when its
    standard input closes: :meth:`close`, or this process ending in any way."""

    def __init__(self, workers: int, log: Path, timeout: float = 120.0):
        import subprocess
        import threading

        self.log = log
        with open(log, "wb") as fh:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "dampfit.acceptance.fleet", "--cluster", str(workers)],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=fh)
        got: list[bytes] = []
        reader = threading.Thread(target=lambda: got.append(self.proc.stdout.readline()),
                                  daemon=True)
        reader.start()
        reader.join(timeout)
        line = got[0].decode(errors="replace").strip() if got else ""
        if not line.startswith(("tcp://", "inproc://")):
            self.close()
            tail = log.read_text(errors="replace").strip().splitlines()[-1:] or ["no output"]
            raise BatchError(f"the local Dask cluster did not start ({tail[0]}; see {log})")
        self.address = line

    def stop(self) -> None:
        """Ask the cluster to close its workers and end (it takes about a second: the batch
        writes its tables meanwhile, then :meth:`close` waits)."""
        try:
            self.proc.stdin.close()
        except OSError:
            pass

    def close(self) -> None:
        import subprocess

        self.stop()
        try:
            self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.proc.stdout.close()


def _cluster_main(workers: int) -> None:
    """The body of :class:`_ClusterProcess`: start the cluster, print its address, hold it
    until standard input closes."""
    import os

    from dask.distributed import LocalCluster

    # one damper per worker process and one core each: its fit simulates on one thread (the
    # workers inherit this; two threads per worker would oversubscribe the cores)
    os.environ.setdefault("DAMPFIT_THREADS", "1")
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.WARNING) as cluster:
        sys.stdout.write(cluster.scheduler_address + "\n")
        sys.stdout.flush()
        sys.stdin.buffer.read()


def _lost_workers(client, since: float, key_serial: dict) -> list[dict]:
    """The workers the scheduler lost without being asked to (killed, crashed, out of
    memory) since ``since``: {worker, dampers} with the dampers it had been given (the
    scheduler gave them to another worker)."""
    out = []
    try:
        events = client.get_events("all")
    except Exception:  # an old or foreign scheduler: nothing to say
        return out
    for t, msg in events:
        if t < since or not isinstance(msg, dict) or msg.get("action") != "remove-worker" \
                or msg.get("expected"):
            continue
        out.append({"worker": msg.get("worker"),
                    "dampers": sorted({key_serial[k] for k in msg.get("processing-tasks") or ()
                                       if k in key_serial})})
    return out


def _plain(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON: {type(o).__name__}")


def fitted_columns(rows: list[dict]) -> list[str]:
    """The fitted-parameter columns of the fleet rows, in the order they first appear.

    Parameters
    ----------
    rows : list of dict
        The fleet rows.

    Returns
    -------
    list of str
        Every key that is not bookkeeping (serial, verdict, metrics, outlier and drift flags), not a
        standard error (``*_stderr``) and not a measured force (``*mms_kn``).
    """
    skip = {"serial", "verdict", "error", "tests", "nrmse", "converged", "failed_checks",
            "temperature_c", "test_date", "warnings", "hash", "elapsed_s", "outlier",
            "outlier_z", "outlier_params", "drift", "drifted"}
    cols = []
    for r in rows:
        for k in r:
            if k not in skip and not k.endswith("_stderr") and not k.endswith("mms_kn") \
                    and k not in cols:
                cols.append(k)
    return cols


def outlier_threshold(n: int, p: int) -> float:
    """The robust z-score beyond which a damper is an outlier of its fleet.

    It is 3.5 (Iglewicz and Hoaglin), or the two-sided normal quantile
    ``Phi^-1(1 - FALSE_ALARM / (2 n p))`` that keeps the chance of any false alarm among ``n``
    dampers and ``p`` parameters at ``FALSE_ALARM`` (1 %), whichever is larger.

    Parameters
    ----------
    n : int
        Dampers in the fleet.
    p : int
        Fitted parameters per damper.

    Returns
    -------
    float
        The threshold on ``|z|``.
    """
    from scipy.special import ndtri

    return max(OUTLIER_Z, float(ndtri(1.0 - 0.5 * FALSE_ALARM / max(n * p, 1))))


def fleet_table(rows: list[dict]) -> list[dict]:
    """Flag the outliers of a fleet, in place.

    For each fitted parameter ``x`` the robust z-score is ``z = 0.6745 (x - median) / MAD``
    over the dampers without error, the MAD scaled by ``n / (n - 0.8)`` for a small fleet; a
    damper with ``|z|`` beyond :func:`outlier_threshold` in any parameter is an outlier.
    Nothing is flagged in a fleet of fewer than 5 good dampers.

    Parameters
    ----------
    rows : list of dict
        The fleet rows.

    Returns
    -------
    list of dict
        The same rows, each with ``outlier`` (bool), ``outlier_z`` (the largest ``|z|``, signed,
        or ``None``) and ``outlier_params`` (the parameters beyond, space-separated).
    """
    cols = fitted_columns(rows)
    ok = [r for r in rows if r["verdict"] != "error"]
    for r in rows:
        r["outlier"] = False
        r["outlier_z"] = None
        r["outlier_params"] = ""
    if len(ok) >= 5:
        zc = outlier_threshold(len(ok), len(cols))
        for c in cols:
            x = np.array([r.get(c, np.nan) for r in ok], dtype=float)
            med = np.nanmedian(x)
            n = int(np.isfinite(x).sum())
            mad = np.nanmedian(np.abs(x - med)) * n / max(n - 0.8, 1.0)
            if not mad > 0:
                continue
            z = 0.6745 * (x - med) / mad
            for r, zi in zip(ok, z):
                if np.isfinite(zi) and abs(zi) > zc:
                    r["outlier"] = True
                    r["outlier_params"] = (r["outlier_params"] + " " + c).strip()
                    if r["outlier_z"] is None or abs(zi) > abs(r["outlier_z"]):
                        r["outlier_z"] = float(zi)
    return rows


def _write_tables(rows: list[dict], out: Path) -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    cols = {}
    for k in keys:
        vals = [r.get(k) for r in rows]
        if all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
               for v in vals):
            cols[k] = pa.array([None if v is None or (isinstance(v, float) and math.isnan(v))
                                else float(v) for v in vals], pa.float64())
        elif all(v is None or isinstance(v, bool) for v in vals):
            cols[k] = pa.array(vals, pa.bool_())
        else:
            cols[k] = pa.array([None if v is None else str(v) for v in vals], pa.string())
    table = pa.table(cols)
    for name, writer in (("fleet.parquet", pq.write_table), ("fleet.csv", pacsv.write_csv)):
        tmp = out / f".{name}.part"
        writer(table, str(tmp))
        tmp.replace(out / name)


def write_fleet_report(rows: list[dict], spec, folder: Path) -> Path:
    """Write the fleet's HTML report.

    Histograms of the fitted parameters (outliers marked), every damper's measured forces in
    the specification's tolerance bands, the outliers, the errors, and the Spearman rank
    correlation of each parameter with test temperature and test date (with 5 dampers or more).

    Parameters
    ----------
    rows : list of dict
        The rows of :func:`fleet_table`.
    spec : Spec
        The specification.
    folder : pathlib.Path
        The report folder (overwritten).

    Returns
    -------
    pathlib.Path
        The path of ``report.html``.
    """
    from dampfit.common import html as H
    from dampfit.common.figures import png, pyplot

    plt = pyplot()
    ok = [r for r in rows if r["verdict"] != "error"]
    cols = fitted_columns(rows)
    figs = {}
    if ok and cols:
        n = len(cols)
        fig, axs = plt.subplots(1, n, figsize=(3.2 * n, 3), squeeze=False)
        for ax, c in zip(axs[0], cols):
            x = np.array([r.get(c, np.nan) for r in ok], float)
            ax.hist(x[np.isfinite(x)], bins=min(20, max(5, len(x) // 3)))
            out_x = [r[c] for r in ok if r["outlier"] and c in r["outlier_params"].split()]
            for v in out_x:
                ax.axvline(v, color="tab:red")
            ax.set(title=c, xlabel="value (SI)")
        fig.tight_layout()
        figs["parameters.png"] = png(fig)
    fig, ax = plt.subplots(figsize=(8, 5))
    for pt in spec.points:
        for sgn, nom in ((1, pt.rebound), (-1, pt.compression)):
            if nom is None:
                continue
            tol = max(nom * pt.tolerance_pct / 100, pt.floor)
            v = sgn * pt.velocity * 1e3
            ax.plot([v, v], [sgn * (nom - tol) / 1e3, sgn * (nom + tol) / 1e3], color="tab:green",
                    lw=8, alpha=0.35, solid_capstyle="butt")
            key = f"{'rebound' if sgn > 0 else 'compression'}_{pt.velocity * 1e3:g}mms_kn"
            for r in ok:
                if r.get(key) is not None:
                    ax.plot(v, sgn * r[key], ".", color="tab:red" if r["verdict"] == "fail"
                            else "tab:blue", ms=5)
    ax.set(xlabel="peak velocity [mm/s] (compression negative)", ylabel="force [kN]",
           title="every damper against the tolerance bands (red: fails)")
    fig.tight_layout()
    figs["fleet_bands.png"] = png(fig)
    corr = []
    for c in cols:
        for against in ("temperature_c", "test_date"):
            pairs = [(r.get(c), r.get(against)) for r in ok if r.get(c) is not None
                     and r.get(against) is not None]
            if len(pairs) >= 5:
                x = np.array([p[0] for p in pairs], float)
                y = np.array([p[1] for p in pairs]) if against == "temperature_c" else \
                    np.array([np.datetime64(str(p[1])[:19]).astype("datetime64[s]").astype(float)
                              for p in pairs])
                rx, ry = np.argsort(np.argsort(x)), np.argsort(np.argsort(y))
                if np.std(rx) > 0 and np.std(ry) > 0:
                    corr.append((c, against, float(np.corrcoef(rx, ry)[0, 1])))
    outl = [r for r in rows if r["outlier"]]
    summary = (f"<p>pass {sum(r['verdict'] == 'pass' for r in rows)}, fail "
               f"{sum(r['verdict'] == 'fail' for r in rows)}, error "
               f"{sum(r['verdict'] == 'error' for r in rows)}; outliers (robust z-score of a "
               f"fitted parameter beyond {outlier_threshold(len(ok), len(cols)):.2f}): "
               + (", ".join(H.esc(f"{r['serial']} ({r['outlier_params']}, z = "
                                  f"{r['outlier_z']:+.1f})") for r in outl) or "none")
               + "</p>")
    if any("drifted" in r for r in rows):
        moved = [r for r in rows if r.get("drifted")]
        summary += ("<p>moved more than the lot's scatter since their last record in the "
                    "history store: " + ("; ".join(H.esc(f"{r['serial']}: {r['drift']}")
                                                    for r in moved) or "none") + "</p>")
    sections = [("", summary)]
    errs = [r for r in rows if r["verdict"] == "error"]
    if errs:
        sections.append(("errors", H.bullets(f"{r['serial']}: {r['error']}" for r in errs)))
    sections.append(("correlation with test temperature and date (Spearman)",
                     H.bullets(f"{c} against {a}: rho = {rho:+.2f}" for c, a, rho in corr)
                     if corr else "<p>no correlation computed (fewer than 5 dampers with it)</p>"))
    return H.write_report(folder, f"fleet: {len(rows)} dampers against {spec.name}", sections,
                          figs, force=True, figures_heading="parameters and bands")


if __name__ == "__main__":  # the local cluster of a batch (_ClusterProcess)
    if len(sys.argv) == 3 and sys.argv[1] == "--cluster":
        _cluster_main(int(sys.argv[2]))
    else:
        sys.exit("usage: python -m dampfit.acceptance.fleet --cluster WORKERS (started by run_batch)")
