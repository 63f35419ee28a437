"""The commands of the acceptance desk: ``accept`` (one damper against a specification),
``batch`` (a lot of dampers on Dask) and ``compare`` (one damper before and after).
``register(subparsers)`` adds them to the ``dampfit``
program (:mod:`dampfit.cli.main`)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from dampfit.cli.bench import add_ingest_flags, data_paths, ingest_options
from dampfit.cli.util import (UserError, add_history_flags, check_history_flags, emit_json,
                              keep_record, say)
from dampfit.common.output import refuse_existing
from dampfit.common.notes import said_once


def cmd_accept(args) -> int:
    """``dampfit accept``: one damper's bench data against a specification.

    Reads the data (the ingestion flags) and the specification, and the card of ``--card`` if
    given; prints the verdict table (:func:`dampfit.acceptance.report_text`) and the reading's
    warnings unless ``--json -``, writes the document to ``--json`` and the report to
    ``--report DIR``.  Outputs that exist are refused before any work unless ``--force``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0 when the damper passes, 1 when it fails; bad input raises a user error
        (exit 2 through :func:`dampfit.cli.main.main`).
    """
    from dampfit.acceptance import accept, load_spec, write_report
    from dampfit.bench.ingest import ingest

    refuse_existing(args.json, args.report and Path(args.report) / "report.html",
                    force=args.force)
    keep = check_history_flags(args)
    spec = load_spec(args.spec)
    card = None
    if args.card:
        from dampfit.models.card import load_card

        card = load_card(args.card)
    camp = ingest(args.data, ingest_options(args))
    doc = accept(camp, spec, card)
    doc.warnings = list(camp.warnings)
    if args.json != "-":
        print(doc.report())
        for w in said_once(camp.warnings):
            print(f"warning: {w}")
    emit_json(doc.to_dict(), args.json, args.force)
    if args.report:
        say(args, f"wrote report {write_report(doc, camp, args.report, force=args.force)}")
    if keep:
        from dampfit.acceptance.history import record_of_acceptance
        from dampfit.models.card import dumps

        rec = record_of_acceptance(args.serial, doc, data_paths(args, camp), card, lot=args.lot)
        keep_record(args, rec, None if card is None else dumps(card.to_dict()), "verdict")
    return 0 if doc.verdict == "pass" else 1


def cmd_batch(args) -> int:
    """``dampfit batch``: a lot of dampers ingested, fitted, carded and accepted on Dask.

    Runs :func:`dampfit.acceptance.fleet.run_batch` into ``--out`` (default ``ROOT/batch``:
    ``fleet.parquet``, ``fleet.csv``, ``fleet.jsonl``, ``cards/``, ``report/``); prints one
    summary line (dampers, processed, unchanged, pass, failed, errors, outliers, time) and what
    was written, and on stderr one warning line for workers lost or a cluster that ended
    mid-batch.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0 when every damper passed, 1 when one failed or had an error; bad input
        (root, specification, ``--workers`` below 0) raises a user error (exit 2).
    """
    from dampfit.acceptance.fleet import run_batch

    if args.workers < 0:
        raise UserError(f"--workers {args.workers}: expected 0 (no Dask) or more")
    if args.lot and not args.store:
        raise UserError("--lot: give the history --store too")
    s = run_batch(args.root, args.spec, out=args.out, model=args.model, workers=args.workers,
                  scheduler=args.scheduler, progress=not args.quiet, rig=args.rig,
                  store=args.store, lot=args.lot)
    for w in s.warnings():
        print(w, file=sys.stderr)
    print(s.report())
    return 0 if s.ok else 1


def cmd_compare(args) -> int:
    """``dampfit compare``: one damper characterised twice (before and after an endurance run,
    at overhaul), campaigns or cards.

    Compares the characteristic at the rated velocities (``--spec``'s points, ``--velocities``
    or the EN 13802-style ladder), the series stiffness, the friction and the energy per cycle
    of the shared tests, each change with the two sides' combined uncertainty
    (:mod:`dampfit.acceptance.compare`); prints the table, writes ``--json`` and ``--report``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        0, or 1 when a change exceeds ``--tolerance``; bad input raises a user error (exit 2).
    """
    from dampfit.acceptance.compare import compare, read_sides, write_report
    from dampfit.cli.util import parse_floats

    refuse_existing(args.json, args.report and Path(args.report) / "report.html",
                    force=args.force)
    if args.tolerance is not None and not args.tolerance > 0:
        raise UserError(f"--tolerance {args.tolerance:g}: expected a change in % above 0")
    velocities, where = None, None
    if args.velocities:
        velocities = [v * 1e-3 for v in parse_floats(args.velocities, "--velocities")]
        if any(not v > 0 for v in velocities):
            raise UserError("--velocities: expected peak velocities in mm/s above 0")
        where = "--velocities"
    if args.spec:
        from dampfit.acceptance.spec import load_spec

        spec = load_spec(args.spec)
        velocities = sorted({pt.velocity for pt in spec.points})
        where = f"the points of {args.spec}"
    args.data = [args.before, args.after]   # what the shared reading flags read
    opts = ingest_options(args)
    if args.fade is not None and not 0.0 <= args.fade < 10.0:
        raise UserError(f"--fade {args.fade:g}: expected a loss of damping in %/K, 0 to 10")
    before, after = read_sides(args.before, args.after, args.model, opts,
                               reference_c=args.reference_temperature,
                               fade=None if args.fade is None else args.fade / 100.0,
                               correct=not args.no_temperature_correction)
    cmp = compare(before, after, velocities, args.tolerance, where)
    if args.diagnose:
        from dampfit.acceptance.compare import diagnosed_changes

        cmp.diagnosis = diagnosed_changes(before, after, args.time_budget, args.tolerance)
    if args.json != "-":
        print(cmp.report())
    undecided = [c.label() for c in cmp.changes if c.verdict == "undecided"]
    if undecided:
        print(f"warning: {len(undecided)} change(s) the two characterisations cannot place "
              f"against the tolerance (their uncertainty spans it): {'; '.join(undecided)}",
              file=sys.stderr)
    emit_json(cmp.to_dict(), args.json, args.force)
    if args.report:
        say(args, f"wrote report {write_report(cmp, args.report, force=args.force)}")
    return 1 if cmp.exceeded else 0


def cmd_history(args) -> int:
    """``dampfit history SERIAL``: a damper's records in time order (or a lot's with ``--lot``),
    as a table, ``--json`` and a ``--plot`` of the key parameters against date.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        0; 1 when the store holds no record of it; bad input raises a user error (exit 2).
    """
    from dampfit.acceptance.history import (DEFAULT_STORE, Store, history_json,
                                            history_text, lot_drift)

    refuse_existing(args.json, args.plot, force=args.force)
    if (args.serial is None) == (args.lot is None):
        raise UserError("history: give a SERIAL or --lot LOT")
    store = args.store or DEFAULT_STORE
    if "://" not in store and not Path(store).exists():
        raise UserError(f"{store}: no such history store (dampfit fit --serial S --store FILE "
                        "makes one)")
    with Store(store) as st:
        recs = st.history(args.serial, args.lot)
    drift = lot_drift(recs, args.lot) if args.lot and recs else None
    if args.json != "-":
        print(f"{len(recs)} record(s) of " + (f"damper {args.serial}" if args.serial else
                                              f"lot {args.lot}") + f" in {store}")
        print(history_text(recs))
        if drift is not None:
            print(drift.report())
    if args.json:
        from dampfit.common.output import atomic_write

        text = history_json(recs) + "\n"
        if drift is not None:
            doc = json.loads(text)
            doc["drift"] = drift.to_dict()
            text = json.dumps(doc, indent=2) + "\n"
        if args.json == "-":
            sys.stdout.write(text)
        else:
            atomic_write(args.json, text, force=args.force)
    if args.plot and recs:
        _history_plot(recs, args.plot, args.force)
        say(args, f"wrote plot {args.plot}")
    return 0 if recs else 1


def _history_plot(recs, path, force: bool) -> None:
    """The key parameters against date, one panel each, with their standard errors."""
    import datetime as _dt

    from dampfit.common.figures import png, pyplot
    from dampfit.common.output import atomic_write

    plt = pyplot()
    names = list(recs[0].params)[:6]
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 1.8 * len(names) + 0.6), sharex=True,
                             squeeze=False)
    for ax, n in zip(axes[:, 0], names):
        pts = [(_dt.datetime.fromisoformat(r.time), r.params[n]["value"],
                r.params[n]["stderr"] or 0.0) for r in recs if n in r.params]
        ax.errorbar([p[0] for p in pts], [p[1] for p in pts], yerr=[p[2] for p in pts],
                    fmt="o-", ms=3, capsize=2)
        ax.set_ylabel(f"{n}\n[{recs[0].params[n]['unit'] or '-'}]", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("date")
    fig.tight_layout()
    atomic_write(path, png(fig), force=force)


def register(sub) -> None:
    """Add ``accept`` and ``batch`` to the ``dampfit`` subparsers ``sub``."""
    p = sub.add_parser("accept", help="accept a damper against a specification (pass/fail)")
    add_ingest_flags(p)
    p.add_argument("--spec", required=True, metavar="SPEC.toml", help="the specification")
    p.add_argument("--card", metavar="CARD.json",
                   help="a damper card: gives the points no test covers (marked simulated) "
                        "and is checked against the spec's card limits")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--report", metavar="DIR", help="F-v plot with the tolerance band (HTML)")
    add_history_flags(p, "the verdict")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_accept)
    p = sub.add_parser("batch", help="a lot of dampers: ingest, fit, card and acceptance each, "
                       "on Dask")
    p.add_argument("root", help="folder with one campaign (folder or log file) per damper")
    p.add_argument("--spec", required=True, metavar="SPEC.toml", help="the specification")
    p.add_argument("--model", default="maxwell", help="model to fit (default maxwell)")
    p.add_argument("--rig", metavar="RIG.toml",
                   help="the rig's calibration (dampfit calibrate): taken out of every damper's "
                        "tests")
    p.add_argument("--out", metavar="DIR", help="output folder (default ROOT/batch)")
    p.add_argument("--workers", type=int, default=2,
                   help="local Dask worker processes (default 2; 0: in this process, no Dask)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask cluster, e.g. tcp://10.0.0.5:8786 (the workers must "
                        "see ROOT)")
    p.add_argument("--store", metavar="FILE.sqlite|URL", help="the history store (an SQLite "
                   "file or a PostgreSQL URL): every damper's "
                   "record, and a flag on a damper that moved more than the lot's scatter since "
                   "its last record there")
    p.add_argument("--lot", metavar="LOT", help="the lot's name in the store (default ROOT's "
                   "folder name)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=cmd_batch)
    p = sub.add_parser("compare", help="one damper before and after (endurance run, overhaul): "
                       "the characteristic, stiffness, friction and energy per cycle, each "
                       "change with its uncertainty")
    p.add_argument("before", metavar="BEFORE", help="campaign (folder or file) or card (.json)")
    p.add_argument("after", metavar="AFTER", help="campaign (folder or file) or card (.json)")
    add_ingest_flags(p, data=False)
    p.add_argument("--model", default="maxwell", help="model a campaign is fitted with "
                   "(default maxwell)")
    p.add_argument("--spec", metavar="SPEC.toml", help="the rated velocities from the "
                   "specification's points")
    p.add_argument("--velocities", metavar="MM_S,...", help="rated velocities [mm/s] (default "
                   "the EN 13802-style ladder 10-300 mm/s within the speeds both sides tested)")
    p.add_argument("--tolerance", type=float, metavar="PCT", help="the change allowed [%%]: "
                   "exit 1 when one exceeds it beyond its uncertainty")
    p.add_argument("--reference-temperature", type=float, metavar="DEGC", help="refer both "
                   "campaigns to this oil temperature through the thermal fade (default: the "
                   "mean of the two when their logged temperatures differ by more than 2 K)")
    p.add_argument("--fade", type=float, metavar="PCT_PER_K", help="the damper's loss of "
                   "damping per kelvin [%%/K] for the correction, where a campaign's tests span "
                   "too little temperature to measure it")
    p.add_argument("--no-temperature-correction", action="store_true",
                   help="compare as measured (the temperatures are still said)")
    p.add_argument("--diagnose", action="store_true", help="also what changed in physical "
                   "terms: each campaign diagnosed, both fitted with one model, each effect's "
                   "size before and after")
    p.add_argument("--time-budget", type=float, default=25.0, metavar="S",
                   help="seconds of effect search per diagnosis with --diagnose (default 25)")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--report", metavar="DIR", help="HTML report: the table and before/after "
                   "F-v curves and loops over each other")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument("--quiet", action="store_true", help="no progress or file messages")
    p.set_defaults(func=cmd_compare)
    p = sub.add_parser("history", help="a damper's records in time order (its fits kept with "
                       "--serial), or a lot's")
    p.add_argument("serial", nargs="?", metavar="SERIAL")
    p.add_argument("--lot", metavar="LOT", help="the lot's records instead of one damper's")
    p.add_argument("--store", metavar="FILE.sqlite|URL", help="the history store: an SQLite "
                   "file (default dampfit-history.sqlite here) or a PostgreSQL URL")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--plot", metavar="PNG", help="the key parameters against date")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument("--quiet", action="store_true", help="no file messages")
    p.set_defaults(func=cmd_history)
