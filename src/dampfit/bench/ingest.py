"""Ingestion: files or campaign folders in, one conditioned :class:`Campaign` out.

Readers are chosen from a registry by suffix (and, for ``.csv``, by a glance at the first line:
python-can's CSV log starts ``timestamp,arbitration_id``; for ``.mf4``, by its channels: CAN
bus frames go to the CAN reader, analog channels to the MDF reader).  The MATLAB, TDMS and
MDF readers import their libraries (scipy.io/h5py, npTDMS, asammdf) only when such a file is
read.  Adding a format is one module with a
``read(path, options) -> list[RawRecord]`` and one :func:`register_reader` call.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Callable

from dampfit.common.notes import Note
from dampfit.bench.campaign import Campaign, Test
from dampfit.bench.manifest import (FileFacts, Manifest, NamePattern, auto_manifest,
                                    is_manifest_name, read_manifest)
from dampfit.bench.characteristics import characteristics, fv_table
from dampfit.bench.condition import ConditionOptions, condition
from dampfit.bench.quality import assess
from dampfit.bench.readers.canlog import CAN_SUFFIXES, CanOptions, read_can
from dampfit.bench.readers.csvtext import Options as TextOptions
from dampfit.bench.readers.columns import is_column_map
from dampfit.bench.readers.csvtext import read_text
from dampfit.bench.record import IngestError, RawRecord

# samples of a campaign above which a test's characteristics and quality checks run side by
# side in two threads (below it a thread costs more than it saves)
PARALLEL_SAMPLES = 500_000


@dataclass
class IngestOptions:
    """Everything ``ingest`` needs besides the paths: one option set per stage.

    Parameters
    ----------
    text : TextOptions
        Delimited-text and table reading (columns, units, maps).
    can : CanOptions
        CAN log decoding (DBC, signals, latency shifts).
    condition : ConditionOptions
        Cutting records into tests and conditioning them.
    names : list of str, optional
        Test names in the order the tests were run (e.g. from the plan), for files that carry
        none.
    strict : bool
        A file that yields no test is an error, not a warning naming it.
    manifest : str, optional
        The campaign's test matrix (:func:`dampfit.bench.manifest.read_manifest`); a folder's
        ``tests.csv`` or single ``*.manifest.csv`` is found without it.
    name_pattern : str, optional
        The lab's file-name rule (:class:`dampfit.bench.manifest.NamePattern`).
    rig : Rig, optional
        The rig's calibration (:mod:`dampfit.bench.rig`): every test corrected for it before
        anything else reads it.
    """
    text: TextOptions = field(default_factory=TextOptions)
    can: CanOptions = field(default_factory=CanOptions)
    condition: ConditionOptions = field(default_factory=ConditionOptions)
    # test names in the order the tests were run (e.g. from the plan), for files that carry none
    names: list[str] | None = None
    # a file that yields no test is an error, not a warning naming it
    strict: bool = False
    # the campaign's test matrix (a CSV with a 'file' column: see dampfit.bench.manifest)
    manifest: str | None = None
    # the rig's calibration (dampfit.bench.rig.Rig): taken out of every test first
    rig: object = None
    # how the lab names its files ('MR_A{amplitude [mm]}I{current [A]:p}')
    name_pattern: str | None = None


Reader = Callable[[Path, IngestOptions], list[RawRecord]]
_READERS: list[tuple[str, tuple[str, ...], Reader, Callable[[Path], bool] | None]] = []


def register_reader(name: str, suffixes: tuple[str, ...], fn: Reader,
                    accepts: Callable[[Path], bool] | None = None) -> None:
    """Register a reader for file suffixes; ``accepts(path)`` may refine the choice."""
    _READERS.insert(0, (name, tuple(s.lower() for s in suffixes), fn, accepts))


def _is_can_csv(path: Path) -> bool:
    try:
        with open(path, "rb") as fh:
            head = fh.read(200).decode("utf-8", errors="replace").lower()
    except OSError:
        return False
    return head.startswith("timestamp,arbitration_id")


def _read_text(path: Path, opts: IngestOptions) -> list[RawRecord]:
    return read_text(path, opts.text)


def _read_can(path: Path, opts: IngestOptions) -> list[RawRecord]:
    can = opts.can
    if can.dbc is None and _sidecar(path).get("format") == "dampfit CAN log":
        # a log the virtual bench wrote: its signals are in the shipped bench DBC
        from dataclasses import replace

        from dampfit.bench.writers import BENCH_DBC

        can = replace(can, dbc=str(BENCH_DBC))
    rec, _ = read_can(path, can)
    return [rec]


def _sidecar(path: Path) -> dict:
    """The JSON that ``dampfit bench`` writes beside a CAN log (FILE.blf.json), or {}."""
    side = path.with_name(path.name + ".json")
    if not side.is_file():
        return {}
    try:
        doc = json.loads(side.read_text())
    except (ValueError, OSError):
        return {}
    return doc if isinstance(doc, dict) else {}


def _read_mat(path: Path, opts: IngestOptions) -> list[RawRecord]:
    from dampfit.bench.readers.matfile import read_mat  # scipy.io / h5py only when such a file is read

    return read_mat(path, opts.text)


def _read_tdms(path: Path, opts: IngestOptions) -> list[RawRecord]:
    from dampfit.bench.readers.tdms import read_tdms  # npTDMS only when such a file is read

    return read_tdms(path, opts.text)


def _read_mdf(path: Path, opts: IngestOptions) -> list[RawRecord]:
    from dampfit.bench.readers.mdf import read_mdf  # asammdf only when such a file is read

    return read_mdf(path, opts.text)


def _is_analog_mdf(path: Path) -> bool:
    """An MDF file for the analog reader, not a bus log of CAN frames (decided by content:
    ASAM bus-logging channels CAN_DataFrame and no analog displacement and force channel go
    to the CAN reader)."""
    from dampfit.bench.readers.mdf import holds_bus_frames

    return not holds_bus_frames(path)


register_reader("text", (".csv", ".txt", ".tsv", ".dat", ".prn", ""), _read_text)
register_reader("can", CAN_SUFFIXES, _read_can)
register_reader("can-csv", (".csv",), _read_can, _is_can_csv)
register_reader("mat", (".mat",), _read_mat)
register_reader("tdms", (".tdms",), _read_tdms)
register_reader("mdf", (".mf4", ".mdf", ".mf3"), _read_mdf, _is_analog_mdf)


def reader_for(path: Path) -> tuple[str, Reader]:
    """The registered reader for a file, chosen by suffix (and its ``accepts`` check).

    A file of an unknown suffix is read as delimited text.

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    tuple of (str, callable)
        The reader's name and function ``fn(path, options) -> list[RawRecord]``.

    Raises
    ------
    IngestError
        If no reader takes the file.
    """
    suf = path.suffix.lower()
    for name, sufs, fn, accepts in _READERS:
        if suf in sufs and (accepts is None or accepts(path)):
            return name, fn
    for name, _sufs, fn, _accepts in _READERS:  # unknown suffix: try as text
        if name == "text":
            return name, fn
    raise IngestError(f"{path}: no reader for this file type")


@dataclass
class Item:
    """One file to read: its test names and nominal record from a campaign manifest
    (``manifest.json`` of a conditioned campaign, a CAN log's sidecar) and what the lab logged
    of it (a test matrix's row, its name read with the lab's pattern)."""

    path: Path
    names: list | None = None
    nominal: dict | None = None
    facts: FileFacts | None = None
    # why the file is not read (a listed file missing, a value of its row unreadable)
    error: str | None = None


def _lab_matrix(opts: IngestOptions) -> tuple[Manifest | None, NamePattern | None]:
    man = read_manifest(opts.manifest) if opts.manifest else None
    pat = None
    if opts.name_pattern:
        try:
            pat = NamePattern.parse(opts.name_pattern)
        except ValueError as exc:
            raise IngestError(str(exc)) from None
    return man, pat


def _rows_of(man: Manifest) -> list[Item]:
    return [Item(f, facts=ff) for f, ff in man.rows]


def expand(paths: list[str | Path], options: IngestOptions | None = None
           ) -> tuple[list[Item], list[Note]]:
    """Files to read, with test names, nominal records and the lab's facts; and warnings.

    A folder is read whole, or as its ``manifest.json`` (a conditioned campaign) or its test
    matrix (``tests.csv``, one ``*.manifest.csv``, or ``--manifest`` when that lists files of
    the folder) lists it: then only the listed files, the others named in a warning.  The
    manifest given as a path is its files.  With a name pattern, a file whose name does not
    match it is not read (a warning names it).
    """
    opts = options or IngestOptions()
    man, pat = _lab_matrix(opts)
    warnings: list[Note] = []
    out: list[Item] = []
    man_path = man.path.resolve() if man is not None else None
    paths = list(paths) or ([man.path] if man is not None else [])
    if not paths:
        raise IngestError("no data: give files or folders, or --manifest FILE")
    for p in map(Path, paths):
        if man_path is not None and p.is_file() and p.resolve() == man_path:
            out += _rows_of(man)
        elif p.is_dir():
            mjson = p / "manifest.json"
            if mjson.is_file():
                try:
                    doc = json.loads(mjson.read_text())
                    tests = doc["tests"]
                except (ValueError, KeyError, TypeError) as exc:
                    raise IngestError(f"{mjson}: not a readable campaign manifest ({exc})") from None
                for rec in tests:
                    f = p / rec["file"]
                    # a listed file that is missing is skipped by ingest() with a warning
                    out.append(Item(f, [rec.get("name", f.stem)], rec))
                continue
            # a column map (FILE.columns.json) describes its neighbour, a test matrix its
            # folder: neither is data
            files = sorted(f for f in p.iterdir() if f.is_file() and not f.name.startswith(".")
                           and not is_column_map(f) and not is_manifest_name(f)
                           and (man_path is None or f.resolve() != man_path))
            folder_man = None
            if man is not None and any(f.parent.resolve() == p.resolve() for f, _ in man.rows):
                folder_man = man
            elif man is None and (auto := auto_manifest(p)) is not None:
                try:
                    folder_man = read_manifest(auto)
                except IngestError as exc:   # a file of that name that is no test matrix:
                    warnings.append(Note("ingest.manifest",   # data, perhaps
                                         f"{exc}; read as data, and {p} without a test matrix"))
                    files = sorted([*files, auto])
            if folder_man is not None:
                listed = [it for it in _rows_of(folder_man)
                          if it.path.parent.resolve() == p.resolve()]
                names = {it.path.resolve() for it in listed}
                unlisted = [f.name for f in files if f.resolve() not in names]
                if unlisted:
                    warnings.append(Note("ingest.manifest", f"{p}: {len(unlisted)} file(s) "
                                         f"not in the test matrix {folder_man.path.name}, not "
                                         "read: " + ", ".join(unlisted[:8])
                                         + (" ..." if len(unlisted) > 8 else "")))
                out += listed
                continue
            if not files:
                raise IngestError(f"{p}: an empty folder")
            out += [Item(f) for f in files]
        elif p.is_file():
            if man is None and is_manifest_name(p):   # tests.csv given as the data
                out += _rows_of(read_manifest(p))
                continue
            doc = _sidecar(p)  # dampfit bench writes FILE.blf.json
            names = None
            if doc.get("format") == "dampfit CAN log":
                try:
                    names = [{"name": t["name"], "amplitude_mm": t.get("amplitude_mm"),
                              "frequency_hz": t.get("frequency_hz")}
                             for t in doc.get("tests", [])]
                except (KeyError, TypeError, AttributeError):
                    names = None
            item = Item(p, names)
            if man is not None:
                item.facts = man.lookup(p)
                if item.facts is None:
                    warnings.append(Note("ingest.manifest", f"{p}: not in the test matrix "
                                         f"{man.path}: read without its facts"))
            out.append(item)
        else:
            raise IngestError(f"{p}: no such file or folder")
    for it in out:
        if it.facts is not None and it.facts.error:
            it.error = it.facts.error
        if pat is not None and it.error is None:
            named = pat.facts(it.path)
            if named is None:
                it.error = (f"its name does not match --name-pattern {pat.text!r} (a file of "
                            "another naming: not read)")
            elif named.error:
                it.error = named.error
            else:
                it.facts = named if it.facts is None else it.facts.over(named)
        if it.facts is not None:
            warnings += [Note("ingest.manifest", n) for n in it.facts.notes]
    return out, warnings


def assign_names(tests: list, entries: list, source: str) -> list[str]:
    """Name the tests found in a record after the tests that were run (a plan, a manifest, a
    CAN log's sidecar), in order.  Entries that carry their excitation (amplitude_mm,
    frequency_hz) are matched: each test takes the next entry whose frequency is within 3 %
    and amplitude within 10 %, so that a test lost to a damaged stretch of the log does not
    shift the names of all that follow; the entries skipped are named in a warning."""
    ents = [e if isinstance(e, dict) else {"name": e} for e in entries]
    matchable = all(e.get("frequency_hz") and e.get("amplitude_mm") for e in ents)
    out = []
    if not matchable:
        for t, e in zip(tests, ents):
            t.name = e["name"]
        if len(tests) != len(ents):
            out.append(f"{source}: {len(tests)} tests found, the plan names {len(ents)}: names "
                       "given in order, check them")
        return out
    j = 0
    missed = []
    for t in tests:
        f, a = t.nominal.frequency, t.nominal.amplitude * 1e3
        k = next((i for i in range(j, len(ents))
                  if abs(f / ents[i]["frequency_hz"] - 1) <= 0.03
                  and abs(a / ents[i]["amplitude_mm"] - 1) <= 0.10), None)
        if k is None:
            out.append(f"{source}: a test at {a:.3g} mm, {f:.4g} Hz matches no test of the plan "
                       f"after {ents[j - 1]['name'] if j else 'the start'}: named {t.name}")
            continue
        missed += [e["name"] for e in ents[j:k]]
        t.name = ents[k]["name"]
        j = k + 1
    missed += [e["name"] for e in ents[j:]]
    if missed:
        out.append(f"{source}: {len(missed)} planned test(s) not found in the record: "
                   + ", ".join(missed))
    return out


def _uniform_rate(rec: RawRecord) -> float:
    """The sample rate of a uniformly sampled record [Hz] (a lab's filter ran at it)."""
    import numpy as np

    dt = np.diff(rec.t)
    if len(dt) < 3:
        raise IngestError(f"{rec.source}: too few samples to undo the lab's preprocessing")
    h = float(np.median(dt))
    bad = np.abs(dt / h - 1.0) > 0.01
    if rec.cuts:
        bad[np.asarray(rec.cuts, dtype=int) - 1] = False   # dropouts removed by the reader
    if h <= 0 or bad.mean() > 0.001:
        raise IngestError(f"{rec.source}: the lab's preprocessing is undone at the file's "
                          "sample rate, but its samples are not evenly spaced "
                          f"({int(bad.sum())} intervals differ from {h:.6g} s by over 1 %)")
    return 1.0 / h


def _with_rig_preprocessing(facts: FileFacts | None, rig) -> FileFacts | None:
    """A file's facts with the rig file's preprocessing where the file declares none of its
    own (a test matrix's row wins)."""
    pre = getattr(rig, "preprocessing", "") if rig is not None else ""
    if not pre or (facts is not None and facts.preprocessing is not None):
        return facts
    from dataclasses import replace

    from dampfit.common.labfilter import LabFilter

    where = f"the rig file {rig.source or ''}".strip()
    lf = LabFilter.parse(pre)
    return FileFacts(where, preprocessing=lf) if facts is None else replace(
        facts, preprocessing=lf, where=f"{facts.where}; preprocessing from {where}")


def apply_facts(rec: RawRecord, facts: FileFacts) -> None:
    """What the lab logged of a file, brought into its record before conditioning.

    The lab's preprocessing is undone on the stroke (and a velocity channel): the
    displacement restored (:meth:`~dampfit.common.labfilter.LabFilter.restore`) drives the
    model, and the fit filters the simulated force alike (``rec.meta["lab_filter"]``); the
    measured force is left as it is.  A logged temperature becomes a constant channel when
    the file has none.  The facts themselves go to ``rec.meta["facts"]`` (the operating point
    is taken from them by :func:`dampfit.bench.condition.stated_control`).

    Raises
    ------
    IngestError
        When the preprocessing cannot be undone (an uneven sampling, a cut-off above
        half the sample rate).
    """
    import numpy as np

    rec.meta["facts"] = facts
    lf = facts.preprocessing
    if lf is not None and lf.active:
        fs = _uniform_rate(rec)
        try:
            lf.impulse(fs)
        except ValueError as exc:
            raise IngestError(f"{rec.source}: {facts.where}: {exc}") from None
        for ch in ("displacement", "velocity"):
            if ch in rec.channels:
                rec.channels[ch] = lf.restore(rec.channels[ch], fs)
        rec.meta["lab_filter"] = {"text": lf.text(), "fs_hz": fs}
        rec.notes.append(f"the lab's preprocessing ({facts.where}): {lf.describe(fs)}; the "
                         "stroke restored from it, the force left as measured and the "
                         "simulated force filtered alike in a fit")
    if facts.temperature_k is not None and "temperature" not in rec.channels:
        rec.channels["temperature"] = np.full(len(rec.t), facts.temperature_k)
        rec.columns["temperature"] = facts.where
        rec.notes.append(f"temperature {facts.temperature_k - 273.15:.4g} degC for the whole "
                         f"file ({facts.where})")


def _check_facts(t, facts: FileFacts) -> list[Note]:
    out = []
    if facts.frequency_hz and abs(t.nominal.frequency / facts.frequency_hz - 1) > 0.02:
        out.append(Note("ingest.names", f"{t.name}: measured frequency "
                        f"{t.nominal.frequency:.4g} Hz differs from the {facts.frequency_hz:.4g}"
                        f" Hz {facts.where} states"))
    if facts.amplitude_m and abs(t.nominal.amplitude / facts.amplitude_m - 1) > 0.10:
        out.append(Note("ingest.names", f"{t.name}: measured amplitude "
                        f"{t.nominal.amplitude * 1e3:.4g} mm differs from the "
                        f"{facts.amplitude_m * 1e3:.4g} mm {facts.where} states"))
    return out


def ingest(paths: list[str | Path], options: IngestOptions | None = None) -> Campaign:
    """Read, condition and assess: the campaign of every steady test in ``paths``.

    ``paths`` may be empty when ``options.manifest`` lists the files."""
    opts = options or IngestOptions()
    tests, warnings, skipped = [], [], []
    items, warnings = expand(paths, opts)

    def skip(source, reason):
        skipped.append({"file": str(source), "reason": reason})
        said = reason.removeprefix(f"{source}: ")   # the file named once
        warnings.append(Note("ingest.skipped", f"skipped {source}: {said}"))

    for it in items:
        path, names, nominal, facts = it.path, it.names, it.nominal, it.facts
        try:
            if it.error:
                raise IngestError(f"{path}: {it.error}")
            if not path.is_file():
                raise IngestError(f"{path}: listed in the campaign manifest"
                                  + (f" ({facts.where})" if facts else "") + ", but missing")
            _, fn = reader_for(path)
            records = fn(path, opts)
            facts = _with_rig_preprocessing(facts, opts.rig)
            if facts is not None:
                for rec in records:
                    apply_facts(rec, facts)
        except IngestError as exc:
            if opts.strict:
                raise
            skip(path, str(exc))
            continue
        for rec in records:
            entries = names or opts.names
            copts = ConditionOptions(**{**opts.condition.__dict__, "names": None})
            try:
                ts, ws = condition(rec, copts)
                if opts.rig is not None:
                    from dampfit.bench.rig import correct_test

                    ts = [correct_test(t, opts.rig) for t in ts]
            except IngestError as exc:
                if opts.strict:
                    raise
                skip(rec.source, str(exc))
                continue
            if entries:
                ws += assign_names(ts, entries, rec.source)
            elif facts is not None and facts.name:
                for k, t in enumerate(ts):
                    t.name = facts.name + (f"-{k + 1}" if len(ts) > 1 else "")
            warnings += ws
            # what the files were said to be: a conditioned campaign's manifest.json, a
            # test matrix or the lab's file names
            stated = facts
            if nominal is not None and "frequency_hz" in nominal:
                stated = FileFacts("the campaign's manifest.json",
                                   frequency_hz=nominal["frequency_hz"])
            for t in ts:
                if nominal is not None:
                    t.meta["manifest"] = nominal
                if stated is not None:
                    warnings += _check_facts(t, stated)
            tests += ts
    if not tests:
        if len(skipped) == 1:
            raise IngestError(skipped[0]["reason"])
        raise IngestError(f"no test in any of the {len(skipped)} inputs: "
                          + "; ".join(s["reason"] for s in skipped))
    names = [t.name for t in tests]
    for i, t in enumerate(tests):
        if names.count(t.name) > 1:
            t.name = f"{t.name}#{i + 1}"
    camp = Campaign(tests, warnings=warnings)
    camp.meta["skipped"] = skipped
    _characterise(camp.tests)
    camp.meta["fv_table"] = fv_table(camp)
    return camp


def _characterise(tests: list[Test]) -> None:
    """Each test's characteristics and quality checks (``meta``), the two of a test side by
    side in two threads (both are numpy and numba work that releases the interpreter; they
    read the test and write apart: ``meta["characteristics"]``, ``meta["quality_values"]``
    and ``quality``), tests in order."""
    if sum(len(t.t) for t in tests) < PARALLEL_SAMPLES:
        for t in tests:
            t.meta["characteristics"] = characteristics(t)
            t.meta["quality_values"] = assess(t)
        return
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=2) as pool:
        for t in tests:
            c = pool.submit(characteristics, t)
            t.meta["quality_values"] = assess(t)
            t.meta["characteristics"] = c.result()


def summary_rows(camp: Campaign) -> list[dict]:
    """The per-test JSON records of ``dampfit ingest``."""
    rows = []
    for t in camp.tests:
        n = t.nominal
        c = t.meta.get("characteristics", {})
        rows.append({
            "name": t.name, "source": t.source, "start_s": t.start_s,
            "end_s": t.start_s + t.duration,
            "evaluated_s": [t.start_s + t.evaluated[0], t.start_s + t.evaluated[1]]
            if t.evaluated else None,
            "amplitude_mm": n.amplitude * 1e3, "frequency_hz": n.frequency,
            "velocity_mms": n.velocity * 1e3, "mean_position_mm": n.mean * 1e3,
            "mid_stroke_mm": t.meta.get("mid_position", 0.0) * 1e3,
            "cycles": t.meta.get("cycles"),
            "peak_force_rebound_n": c.get("peak_force_rebound_n"),
            "peak_force_compression_n": c.get("peak_force_compression_n"),
            "max_force_n": c.get("max_force_n"), "min_force_n": c.get("min_force_n"),
            "energy_per_cycle_j": c.get("energy_per_cycle_j"),
            "c_eq_ns_per_m": c.get("c_eq_ns_per_m"),
            "k_storage_n_per_m": c.get("k_storage_n_per_m"),
            "k_loss_n_per_m": c.get("k_loss_n_per_m"),
            "loss_angle_deg": c.get("loss_angle_deg"),
            "sign_inverted": bool(t.meta.get("sign_inverted", False)),
            "sign_corrected": bool(t.meta.get("sign_corrected", False)),
            "quality": list(t.quality),
            "quality_values": t.meta.get("quality_values", {}),
            "conditioning": list(t.conditioning),
            "columns": t.meta.get("columns", {}),
            "control": None if t.control is None else t.control.as_dict(),
            "lab": t.meta.get("lab"),
        })
    return rows


def write_conditioned(camp: Campaign, folder, force: bool = False) -> Path:
    """The conditioned campaign: one CSV per test (time_s, displacement_mm, force_n,
    velocity_mms[, temperature_c][, current_a or voltage_v]) and manifest.json with the
    per-test summary, written all or nothing (a temporary folder renamed into place)."""
    import numpy as np

    from dampfit.common.output import atomic_folder

    folder = Path(folder)
    with atomic_folder(folder, force) as tmp:
        rows = summary_rows(camp)
        for i, (t, row) in enumerate(zip(camp.tests, rows)):
            name = f"{i + 1:02d}_{t.name.replace('/', '_').replace('#', '_')}.csv"
            cols = [t.t, t.x * 1e3, t.force,
                    (t.channels["velocity"] if "velocity" in t.channels
                     else np.gradient(t.x, t.t)) * 1e3]
            head = "time_s,displacement_mm,force_n,velocity_mms"
            if t.temperature is not None:
                cols.append(t.temperature - 273.15)
                head += ",temperature_c"
            if "control" in t.channels and t.control is not None:
                # read back as the control channel (current_a / voltage_v: name_unit)
                cols.append(t.channels["control"])
                head += ",current_a" if t.control.quantity == "current" else ",voltage_v"
            data = np.column_stack(cols)
            lines = [head]  # what the test is and where it came from: manifest.json
            lines += [",".join(f"{v:.9g}" for v in r) for r in data]
            (tmp / name).write_text("\n".join(lines) + "\n")
            row["file"] = name
        man = {"format": "dampfit conditioned campaign", "version": 1, "tests": rows,
               "warnings": camp.warnings, "fv_table": camp.meta.get("fv_table", []),
               "meta": {k: v for k, v in camp.meta.items() if k != "fv_table"}}
        (tmp / "manifest.json").write_text(json.dumps(man, indent=2, default=float) + "\n")
    return folder
