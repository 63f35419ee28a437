"""The commands of identification and diagnosis: ``demo``, ``fit``, ``fit-table``, ``diagnose``.

``register(subparsers)`` adds them to the ``dampfit`` program (:mod:`dampfit.cli.main`); the
results print and serialise themselves (``FitResult.report/to_dict/card``,
``Diagnosis.report/to_dict``)."""
from __future__ import annotations

from pathlib import Path

from dampfit import models  # lazy (models/__init__.py): nothing heavy is loaded until a command needs it
from dampfit.common.notes import Note
from dampfit.cli.bench import add_ingest_flags, data_paths, ingest_options
from dampfit.common.output import refuse_existing
from dampfit.cli.util import (UserError, add_history_flags, check_history_flags, emit_json,
                              keep_record, say)


def _with_data_warnings(doc: dict, camp) -> dict:
    """The result's JSON with the campaign's warnings (the data's) before its own, their
    kinds beside them in ``warning_kinds`` where the document has that list."""
    from dampfit.common.notes import kind_of

    doc["warnings"] = list(camp.warnings) + doc["warnings"]
    if "warning_kinds" in doc:
        doc["warning_kinds"] = [kind_of(w) for w in camp.warnings] + doc["warning_kinds"]
    return doc


def cmd_demo(args) -> int:
    """``dampfit demo``: the main job end to end on the shipped data.

    See :func:`dampfit.cli.demo.run_demo` for what it prints and writes.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``out``, ``force``, ``fresh``).

    Returns
    -------
    int
        Exit code 0 when the diagnosis found the effect, 1 otherwise; an existing output without
        ``--force`` raises a user error (exit 2).
    """
    from dampfit.cli.demo import run_demo

    return run_demo(Path(args.out), force=args.force, fresh=args.fresh)


def cmd_fit(args) -> int:
    """``dampfit fit``: identify a damper model from bench data (lmfit).

    Reads the data (the ingestion flags), fits ``--model`` and prints the fit report unless
    ``--json -``; writes ``--json``, the damper card ``--card`` and the HTML ``--report``;
    ``--conf-interval`` adds lmfit's profile intervals.  ``--by-control`` fits per operating
    point and each parameter against the control input (table, ``--plot``, ``--card`` with a
    control section).  Existing outputs are refused before any work unless ``--force``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0 when the fit (every operating point's) converged, 1 when not; bad input
        raises a user error (exit 2).
    """
    import time as _time

    from dampfit.bench.ingest import ingest
    from dampfit.fitting.identify import identify

    t0 = _time.perf_counter()
    refuse_existing(args.card, args.json, args.report and Path(args.report) / "report.html",
                    getattr(args, "plot", None), force=args.force)
    model = models.get_model(args.model)  # an unknown model fails before any reading
    keep = check_history_flags(args)
    if getattr(args, "plot", None) and not getattr(args, "by_control", False):
        raise UserError("--plot draws the parameters against the control input: it goes with "
                        "--by-control")
    camp = ingest(args.data, ingest_options(args))
    if getattr(args, "by_control", False):
        return _fit_by_control(args, camp, model, t0)
    if model.name == "spencer_input":
        return _fit_joint(args, camp, t0)
    res = identify(camp, model, points_per_cycle=args.points_per_cycle, offsets=args.offsets,
                   progress=not args.quiet)
    ci = {}
    if args.conf_interval:
        try:
            ci = res.conf_interval()
        except Exception as exc:  # lmfit raises plain errors when a profile cannot be traced
            res.warnings.append(Note("fit.singular",
                                     f"confidence intervals could not be computed: {exc}"))
    doc = res.to_dict(camp.warnings, _time.perf_counter() - t0)
    for name, d in ci.items():
        if name in doc["params"]:
            doc["params"][name]["conf_interval"] = d
    if ci:
        doc["conf_interval_note"] = ("lmfit profile intervals from the raw chi-square: unlike "
                                     "stderr they are not inflated for the residual's "
                                     "autocorrelation")
    if args.json != "-":
        print(res.report(doc))
    emit_json(doc, args.json, args.force)
    if args.card:
        res.card(data_paths(args, camp), doc).save(args.card, force=args.force)
        say(args, f"wrote card {args.card}")
    if args.report:
        from dampfit.fitting.report import write_fit_report

        p = write_fit_report(res, doc, args.report, force=args.force)
        say(args, f"wrote report {p}")
    if keep:
        _record(args, res, camp, doc, "fit")
    return 0 if res.converged else 1


def _record(args, res, camp, doc, command: str) -> None:
    """``--serial`` / ``--store``: the fit (of ``fit``, or the final model of ``diagnose``)
    kept in the damper's history (:mod:`dampfit.acceptance.history`)."""
    from dampfit.acceptance.history import record_of_fit
    from dampfit.models.card import dumps

    paths = data_paths(args, camp)
    rec = record_of_fit(args.serial, res, paths, command, lot=args.lot)
    keep_record(args, rec, dumps(res.card(paths, doc).to_dict()),
                "fit" if command == "fit" else "diagnosis's final fit")


def _fit_joint(args, camp, t0) -> int:
    """``dampfit fit --model spencer_input``: Spencer's model as the paper identifies it, per
    operating point first, then every test at once with alpha, c0 and c1 affine in the input
    (:func:`dampfit.fitting.bycontrol.fit_joint`)."""
    import time as _time

    from dampfit.fitting.bycontrol import fit_joint
    from dampfit.models.control import QUANTITY_UNIT

    if args.conf_interval:
        raise UserError("--conf-interval is not offered for the joint fit (its profile would "
                        "refit every operating point per step)")
    jf = fit_joint(camp, points_per_cycle=args.points_per_cycle, offsets=args.offsets,
                   progress=not args.quiet)
    res = jf.result
    doc = res.to_dict(camp.warnings, _time.perf_counter() - t0)
    doc["joint"] = jf.to_dict()
    if args.json != "-":
        print(res.report(doc))
        unit = QUANTITY_UNIT[jf.quantity]
        for a, d in doc["joint"]["affine"].items():
            print(f"  {a} = {d['at_zero']:.5g} + {d['slope']:.5g} u  [{d['unit']}]")
        for g in jf.groups:
            print(f"  at {g['input']:.4g} {unit}: NRMSE {100 * g['nrmse']:.2f} % jointly, "
                  f"{100 * g['nrmse_per_point']:.2f} % fitted there alone")
    emit_json(doc, args.json, args.force)
    if args.card:
        card = res.card(data_paths(args, camp), doc)
        card.provenance["control_input"] = {"quantity": jf.quantity,
                                            "unit": QUANTITY_UNIT[jf.quantity]}
        card.save(args.card, force=args.force)
        say(args, f"wrote card {args.card} (its input: the {jf.quantity})")
    if args.report:
        from dampfit.fitting.report import write_fit_report

        p = write_fit_report(res, doc, args.report, force=args.force)
        say(args, f"wrote report {p}")
    return 0 if res.converged else 1


def _fit_by_control(args, camp, model, t0) -> int:
    """``dampfit fit --by-control``: per operating point, then each parameter against the
    control input (:mod:`dampfit.fitting.bycontrol`)."""
    import time as _time

    from dampfit.fitting.bycontrol import fit_by_control

    if args.report or args.conf_interval:
        raise UserError("--by-control writes its table, JSON, --plot and --card; --report and "
                        "--conf-interval are for a single fit")
    kind, _, order = args.control_law.partition("-")
    cf = fit_by_control(camp, model, order=int(order or 1), law=kind,
                        points_per_cycle=args.points_per_cycle, offsets=args.offsets,
                        progress=not args.quiet)
    doc = _with_data_warnings(cf.to_dict(), camp)
    doc["elapsed_s"] = _time.perf_counter() - t0
    if args.json != "-":
        print(cf.report(doc))
    emit_json(doc, args.json, args.force)
    if args.plot:
        cf.plot(args.plot, force=args.force)
        say(args, f"wrote plot {args.plot}")
    if args.card:
        cf.card(data_paths(args, camp)).save(args.card, force=args.force)
        say(args, f"wrote card {args.card} (with its control section)")
    return 0 if all(g.result.converged for g in cf.groups) else 1


def cmd_fit_table(args) -> int:
    """``dampfit fit-table``: fit a dashpot law to a peak force-velocity table.

    Prints the law's parameters and, per point, velocity [mm/s], force and fitted force [N] and
    error [%], unless ``--json -``; writes ``--json``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``table``, ``law``, ``symmetric``, ``json``, ``force``).

    Returns
    -------
    int
        Exit code 0; a table that cannot be read raises a user error (exit 2).
    """
    from dampfit.fitting.table import fit_table, read_table

    ch = read_table(args.table)
    res = fit_table(ch, args.law, args.symmetric)
    if args.json != "-":
        kind = "symmetric" if args.symmetric else "asymmetric"
        print(f"{kind} {args.law} law fitted to {args.table}: max |error| "
              f"{res['max_abs_error_pct']:.2f} %, RMS {res['rms_error_pct']:.2f} %")
        for k, v in res["params"].items():
            print(f"  {k:<20} {v['value']:>12.6g} {v['unit']}")
        print(f"  {'side':<12} {'v [mm/s]':>8} {'F [N]':>9} {'fit [N]':>9} {'error':>8}")
        for q in res["points"]:
            print(f"  {q['side']:<12} {q['velocity_mms']:8.4g} {q['force_n']:9.1f} "
                  f"{q['fitted_n']:9.1f} {q['error_pct']:+7.2f}%")
    emit_json(res, args.json, args.force)
    return 0


def cmd_diagnose(args) -> int:
    """``dampfit diagnose``: what the base model gets wrong, which effect explains it, the gain.

    Reads the data (two cycles kept per test for the held-out checks), runs the diagnosis from
    ``--base`` and prints its report unless ``--json -``; writes ``--json``, the final model's
    card ``--card`` and the HTML ``--report``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0; bad input (a model, ``--accuracy`` outside [0, 100) %, a
        ``--time-budget`` not positive) raises a user error (exit 2).
    """
    import time as _time

    from dampfit.bench.ingest import ingest
    from dampfit.fitting.diagnosis import diagnose

    refuse_existing(args.card, args.json, args.report and Path(args.report) / "report.html",
                    force=args.force)
    models.get_model(args.base)
    keep = check_history_flags(args)
    t0 = _time.perf_counter()
    opts = ingest_options(args)
    # held-out data within a test needs two cycles: a settle cycle is evaluated rather than
    # leave one (said in the test's conditioning)
    opts.condition.keep_cycles = 2
    camp = ingest(args.data, opts)
    if not 0.0 <= args.accuracy < 100.0:
        raise UserError(f"--accuracy {args.accuracy}: expected a percentage in [0, 100)")
    if args.time_budget is not None and not args.time_budget > 0:
        raise UserError(f"--time-budget {args.time_budget}: expected seconds > 0")
    d = diagnose(camp, base=args.base, max_effects=args.max_effects, folds=args.folds,
                 accuracy=args.accuracy / 100.0, progress=not args.quiet,
                 time_budget=args.time_budget, beam=args.beam)
    doc = _with_data_warnings(d.to_dict(), camp)
    doc["elapsed_s"] = _time.perf_counter() - t0
    if args.json != "-":
        print(d.report(doc))
    emit_json(doc, args.json, args.force)
    if args.card:
        fit_doc = d.final_fit.to_dict(camp.warnings, doc["elapsed_s"])
        d.final_fit.card(data_paths(args, camp), fit_doc).save(args.card, force=args.force)
        say(args, f"wrote card {args.card}")
    if args.report:
        from dampfit.fitting.report import write_diagnosis_report

        p = write_diagnosis_report(d, doc, Path(args.report), force=args.force)
        say(args, f"wrote report {p}")
    if keep:
        _record(args, d.final_fit, camp, d.final_fit.to_dict(camp.warnings, doc["elapsed_s"]),
                "diagnose")
    return 0


def register(sub) -> None:
    """Add ``demo``, ``fit``, ``fit-table`` and ``diagnose`` to the ``dampfit`` subparsers ``sub``."""
    p = sub.add_parser("demo", help="run the main job on shipped data")
    p.add_argument("--out", default="dampfit-demo", help="output folder (default dampfit-demo)")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument("--fresh", action="store_true",
                   help="run the virtual bench again (src/dampfit/datasets/demo/make_demo_data.py) instead "
                        "of reading the shipped CAN log")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("fit", help="identify a model from bench data (lmfit)")
    add_ingest_flags(p)
    p.add_argument("--model", default="maxwell", help="model to fit (default maxwell)")
    p.add_argument("--offsets", choices=["per_test", "shared", "none"], default="per_test",
                   help="load-cell offset per test (default), one shared, or none")
    p.add_argument("--points-per-cycle", type=int, default=100, help="decimation for the fit")
    p.add_argument("--card", metavar="CARD.json", help="write the damper card")
    add_history_flags(p, "the fit")
    p.add_argument("--report", metavar="DIR", help="write the HTML report and PNGs")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--conf-interval", action="store_true",
                   help="also lmfit's profile confidence intervals (1 and 2 sigma; slow)")
    p.add_argument("--by-control", action="store_true",
                   help="a device with a control input (MR damper): fit the model per operating "
                        "point (tests grouped by their current or voltage), then each "
                        "parameter against the input; e.g. --model bingham")
    p.add_argument("--control-law", default="polynomial-1",
                   choices=["polynomial-0", "polynomial-1", "polynomial-2", "table"],
                   help="with --by-control: each parameter against the input as a polynomial "
                        "of order 0-2 (default 1) or a table")
    p.add_argument("--plot", metavar="FILE.png",
                   help="with --by-control: each parameter against the input")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser("fit-table", help="fit a dashpot law to a peak force-velocity table")
    p.add_argument("table", help="CSV (any delimiter and decimal separator, units in the "
                                 "header): velocity and rebound/compression peak forces "
                                 "(Zug/Druck, extension/bump too), or signed velocity and "
                                 "one force column")
    p.add_argument("--law", default="bilinear", help="linear, bilinear or power_law")
    p.add_argument("--symmetric", action="store_true", help="same law in both directions")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_fit_table)

    p = sub.add_parser("diagnose", help="what the model gets wrong, why, and the gain")
    add_ingest_flags(p)
    p.add_argument("--base", default="maxwell", help="base model (default maxwell)")
    p.add_argument("--max-effects", type=int, default=3)
    p.add_argument("--folds", type=int, default=3, help="held-out folds over the tests")
    p.add_argument("--time-budget", type=float, metavar="S",
                   help="stop the search for effects after S seconds, saying which candidates "
                        "were not tried (the findings so far stand)")
    p.add_argument("--accuracy", type=float, default=0.5, metavar="PERCENT",
                   help="force accuracy of the bench: once the held-out NRMSE is below it no "
                        "further effect is added (default 0.5 %%)")
    p.add_argument("--beam", action="store_true",
                   help="carry a second partial model from the first step whose runner-up "
                        "also passes, the better held out kept (about twice the time)")
    p.add_argument("--card", metavar="CARD.json", help="card of the final model")
    add_history_flags(p, "the final model's fit")
    p.add_argument("--report", metavar="DIR")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_diagnose)

