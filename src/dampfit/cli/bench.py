"""The commands of the bench: ``plan``, ``bench``, ``ingest`` (and the ingestion flags that
``fit``, ``diagnose``, ``accept`` and ``batch`` share).

``register(subparsers)`` adds them to the ``dampfit`` program (:mod:`dampfit.cli.main`)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from dampfit.common.output import atomic_write, refuse_existing
from dampfit.common.notes import said_once
from dampfit.cli.util import (UserError, emit_json, model_or_card, parse_assign, parse_floats,
                            parse_params, say)


def _load_plan_arg(args):
    """A plan from a preset name, a plan file, or list flags."""
    from dampfit.bench import planfile, presets

    src = getattr(args, "plan", None)
    lists = [getattr(args, k, None) for k in ("amplitude", "frequency", "velocity")]
    spec = getattr(args, "spec", None)
    if sum(map(bool, (src, any(lists), spec))) > 1:
        raise UserError("give a preset/plan file, --amplitude/--frequency/--velocity, or --spec; "
                        "one of them")
    if spec:
        from dampfit.acceptance.spec import load_spec, plan_for

        plan = plan_for(load_spec(spec))
    elif src:
        if src in presets.PRESETS:
            plan = presets.preset(src)
        elif Path(src).suffix.lower() == ".toml" or Path(src).exists():
            plan = planfile.load_plan(src)
        else:
            raise UserError(f"{src!r} is neither a preset ({', '.join(presets.PRESETS)}) nor a "
                            "plan file")
    elif any(lists):
        a, f, v = (parse_floats(x, f"--{n}") if x else None
                   for x, n in zip(lists, ("amplitude", "frequency", "velocity")))
        kw = {}
        for k in ("cycles", "settle"):
            if getattr(args, k, None) is not None:
                kw[{"cycles": "cycles", "settle": "settle_cycles"}[k]] = getattr(args, k)
        if getattr(args, "ramp", None) is not None:
            kw["ramp_cycles"] = args.ramp
        if getattr(args, "mean", None) is not None:
            kw["mean"] = args.mean * 1e-3
        plan = presets.from_lists(a, f, v, **kw)
    else:
        raise UserError("which plan? give a preset (" + ", ".join(presets.PRESETS) +
                        "), a plan file, --amplitude/--frequency/--velocity lists, or --spec "
                        "SPEC.toml")
    changes = {}
    if getattr(args, "rate", None):
        changes["sample_rate"] = args.rate
    if getattr(args, "pause", None) is not None:
        changes["pause"] = args.pause
    if changes:

        from dampfit.bench.plan import Plan

        plan = Plan(**{**{k: getattr(plan, k) for k in ("name", "tests", "pause", "sample_rate",
                                                           "description", "source", "printed")},
                       **changes})
    return plan


def _rig_from_args(args):
    from dampfit.bench.limits import RIGS, Rig

    base = {}
    if args.rig:
        if args.rig not in RIGS:
            raise UserError(f"unknown rig {args.rig!r}; rigs: {', '.join(RIGS)}")
        base = {k: getattr(RIGS[args.rig], k) for k in RIGS[args.rig].__dataclass_fields__}
    for arg, key in (("stroke_mm", "stroke_mm"), ("max_velocity_mms", "velocity_mms"),
                     ("max_acceleration", "acceleration_ms2"), ("max_force_kn", "force_kn"),
                     ("max_flow_lpm", "flow_lpm"), ("piston_area_cm2", "piston_area_cm2"),
                     ("max_frequency_hz", "frequency_hz")):
        v = getattr(args, arg)
        if v is not None:
            base[key] = v
    if not base:
        return None
    base.setdefault("name", "rig")
    return Rig(**base)


def cmd_plan(args) -> int:
    """``dampfit plan``: a test programme, its table, its rig limits and its drive files.

    The plan comes from a preset, a plan file, ``--amplitude/--frequency/--velocity`` lists or
    ``--spec``; ``--list`` prints the presets instead.  Prints the table of tests (amplitude
    [mm], frequency [Hz], peak velocity [mm/s], cycles, time [s], peak force [kN] with
    ``--model``, ``--card`` or ``--peak-force-kn``) and the limit violations or the tightest
    margin on the rig (``--rig`` and the limit flags); writes ``--json``, ``--save`` (plan
    file), ``--drive`` (CSV), ``--profile`` and ``--segments``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0, or 1 when a test exceeds a rig limit; bad input raises a user error
        (exit 2).
    """
    from dampfit.bench import drive as drv
    from dampfit.bench import planfile
    from dampfit.bench.limits import PlanReview, model_peak_force
    from dampfit.bench.presets import PRESETS

    if args.list:
        for name, fn in PRESETS.items():
            p = fn()
            print(f"{name:<16} {len(p.tests):>3} tests {p.duration / 60:6.1f} min  "
                  f"{p.description} [{p.source}]")
        return 0
    plan = _load_plan_arg(args)
    rig = _rig_from_args(args)
    peak = None
    if args.model or args.card:
        peak = model_peak_force(*model_or_card(args, parse_params(args.param)))
    elif args.peak_force_kn is not None:
        peak = args.peak_force_kn * 1e3
    elif rig is not None and rig.force_kn is not None:
        print("note: no --model or --peak-force-kn given: the force limit is not checked")
    review = PlanReview.of(plan, rig, peak)
    if args.json != "-":
        print(review.report())
    emit_json(review.to_dict(), args.json, args.force)
    if args.save:
        planfile.save_plan(plan, args.save, force=args.force)
        say(args, f"wrote plan file {args.save}")
    if args.drive or args.profile or args.segments:
        d = drv.build_drive(plan)
        if args.drive:
            drv.write_drive_csv(d, args.drive, force=args.force)
            say(args, f"wrote drive {args.drive} ({len(d.t)} samples)")
        if args.profile:
            drv.write_drive_profile(d, args.profile, force=args.force)
            say(args, f"wrote profile {args.profile}")
        if args.segments:
            drv.write_segment_table(d, args.segments, force=args.force)
            say(args, f"wrote segment table {args.segments}")
    return 1 if review.violations else 0


def cmd_bench(args) -> int:
    """``dampfit bench``: run a plan on the virtual bench and record it.

    The damper (``--model`` or ``--card``, the truth) is simulated with the DAQ's noise and the
    bench terms (offset, moving mass, delay); the record is a campaign folder of CSV files in
    ``--dialect`` with its ``manifest.json``, or a CAN log (``.blf``, ``.asc``) with its
    ``.json`` manifest; ``--control`` runs the plan at each operating point of an MR card.
    Prints what was written, then the samples, the peak force [kN] and the temperature rise [K].

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0; bad input or an existing output without ``--force`` raises a user error
        (exit 2), before the simulation.
    """
    from dampfit.bench import virtual, writers

    plan = _load_plan_arg(args)
    params = parse_params(args.param)
    daq = virtual.DAQ(sample_rate=args.rate, force_noise=args.noise_force,
                      displacement_noise=args.noise_disp_um * 1e-6, seed=args.seed)
    terms = virtual.BenchTerms(moving_mass=args.moving_mass, offset=args.offset,
                               delay=args.delay_ms * 1e-3)
    out = Path(args.out)
    can_out = out.suffix.lower() in (".blf", ".asc")
    # refuse before the (possibly long) simulation, not after it
    targets = [out, out.with_name(out.name + ".json")] if can_out else [out]
    refuse_existing(*targets, force=args.force)
    model_arg, params = model_or_card(args, params)
    if getattr(args, "control", None):
        return _bench_control(args, plan, model_arg, params, daq, terms, out, can_out)
    run = virtual.run_plan(plan, model_arg, params, daq, terms)
    if can_out:
        settings = writers.CanSettings(force_latency=args.force_latency_ms * 1e-3)
        counts = writers.write_can_log(run, out, settings,
                                      force_overwrite=args.force)
        manifest = {"format": "dampfit CAN log", "log": out.name,
                    "dbc": str(writers.BENCH_DBC.name), "can": settings.__dict__,
                    "frames": counts, "meta": run.campaign.meta,
                    "tests": [writers.test_record(t) for t in run.campaign.tests]}
        atomic_write(targets[1], json.dumps(manifest, indent=2, default=float) + "\n",
                     force=args.force)
        print(f"wrote CAN log {out} ({sum(counts.values())} frames: "
              + ", ".join(f"{k} {v}" for k, v in counts.items()) + f") and {targets[1]}")
    else:
        cont = (run.t, run.x, run.force, run.temperature) if args.continuous else None
        writers.write_campaign(run.campaign, out, args.dialect, force=args.force, continuous=cont)
        print(f"wrote campaign {out}: {len(run.campaign)} tests in dialect {args.dialect!r}"
              + (" + continuous log" if cont else "") + " + manifest.json")
    dT = run.temperature_true[-1] - run.temperature_true[0]
    print(f"plan {plan.name} on model {run.truth['model']}: {len(run.t)} samples "
          f"({run.t[-1]:.1f} s), peak force {np.abs(run.force_true).max() / 1e3:.2f} kN, "
          f"temperature rise {dT:.1f} K")
    return 0


def control_inputs(text: str) -> tuple[list[float], str]:
    """Parse the operating points of ``--control`` (``"0,0.5,1A"`` or ``"0A,500mA,1A"``).

    A value without a unit takes the last value's, which must have one.

    Parameters
    ----------
    text : str
        The flag's value.

    Returns
    -------
    tuple
        ``(values, quantity)``: the values in A or V and ``"current"`` or ``"voltage"``.

    Raises
    ------
    UserError
        No value, no unit on the last value, a value that cannot be read, or currents and
        voltages mixed.
    """
    from dampfit.models.control import parse_input

    parts = [p.strip() for p in str(text).split(",") if p.strip()]
    if not parts:
        raise UserError("--control: expected operating points, e.g. 0,0.5,1A")
    unit = next((u for u in ("mA", "mV", "A", "V") if parts[-1].endswith(u)), None)
    if unit is None:
        raise UserError(f"--control {text}: give the unit (A, mA, V, mV), e.g. 0,0.5,1A")
    vals, qs = [], set()
    for p in parts:
        try:
            v, q = parse_input(p if p[-1].isalpha() else p + unit)
        except ValueError as exc:
            raise UserError(f"--control {text}: {exc}") from None
        vals.append(v)
        qs.add(q)
    if len(qs) > 1:
        raise UserError(f"--control {text}: currents and voltages mixed")
    return vals, qs.pop()


def _bench_control(args, plan, model_arg, params, daq, terms, out, can_out) -> int:
    """``dampfit bench --card MR.json --control 0,0.5,1A``: the plan at each operating point
    of a card whose parameters follow a control input (a virtual MR damper)."""
    from dampfit.models.card import load_card

    from dampfit.bench import virtual, writers

    if can_out:
        raise UserError("--control writes a CSV campaign (a file per test and operating point, "
                        "the input in its name), not a CAN log")
    if not args.card:
        raise UserError("--control needs --card CARD.json with a control section (the laws "
                        "of the parameters against the input)")
    law = load_card(args.card).control_law()
    if law is None:
        raise UserError(f"{args.card}: the card has no control section: it has one operating "
                        "point (fit it with dampfit fit --by-control)")
    inputs, q = control_inputs(args.control)
    if q != law.quantity:
        raise UserError(f"--control {args.control}: the card's input is a {law.quantity} "
                        f"({law.unit})")
    run = virtual.run_control_plan(plan, model_arg, law, inputs, params, daq=daq, terms=terms)
    writers.write_campaign(run.campaign, out, args.dialect, force=args.force)
    print(f"wrote campaign {out}: {len(run.campaign)} tests at {len(inputs)} operating points "
          f"({', '.join(f'{u:.4g}' for u in inputs)} {law.unit}) in dialect {args.dialect!r} "
          "+ manifest.json")
    return 0


def ingest_options(args):
    """The :class:`~dampfit.bench.ingest.IngestOptions` of the shared ingestion flags.

    Used by ``ingest``, ``fit``, ``diagnose`` and ``accept``: reading (columns, units, flips,
    sample rate, column map, DBC, signals, latency shifts in ms), conditioning (ramps, settle
    cycles, sign fix, mid position in mm, mean, tolerances in %, control input) and test names
    from a plan.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the flags of :func:`add_ingest_flags`).

    Returns
    -------
    IngestOptions
        The options for :func:`dampfit.bench.ingest.ingest`.

    Raises
    ------
    UserError
        A shift that is not in milliseconds, an unknown channel in ``--column`` or ``--unit``,
        a tolerance outside (0, 50) %, or a ``--control`` value that cannot be read.
    InputError
        A column map, signal map or plan that cannot be read.
    """
    from dampfit.bench.condition import ConditionOptions
    from dampfit.bench.ingest import IngestOptions
    from dampfit.bench.readers.canlog import CanOptions, load_signal_map
    from dampfit.bench.readers.csvtext import Options as TextOptions

    signals = load_signal_map(args.signal_map) if args.signal_map else {}
    signals.update(parse_assign(args.signal, "--signal"))
    shifts = {}
    for k, v in parse_assign(args.shift, "--shift").items():
        try:
            shifts[k] = float(v.removesuffix("ms")) * 1e-3
        except ValueError:
            raise UserError(f"--shift {k}={v}: expected milliseconds, e.g. force=2.5") from None
    if args.column_map:  # a bad map is said once, up front, not once per file
        from dampfit.bench.readers.columns import load_column_map

        load_column_map(args.column_map)
    chans = {"time", "displacement", "force", "temperature", "velocity", "control", "current",
             "voltage"}
    for flag, d in (("--column", parse_assign(args.column, "--column")),
                    ("--unit", parse_assign(args.unit, "--unit"))):
        bad = set(d) - chans
        if bad:
            raise UserError(f"{flag}: unknown channel {sorted(bad)[0]!r}; channels: "
                            f"{', '.join(sorted(chans))}")
    return IngestOptions(
        text=TextOptions(columns=parse_assign(args.column, "--column"),
                         units=parse_assign(args.unit, "--unit"), flip=set(args.flip or []),
                         rate=args.sample_rate, column_map=args.column_map),
        can=CanOptions(dbc=args.dbc, signals=signals, shifts=shifts),
        condition=ConditionOptions(keep_ramps=args.keep_ramps, settle_cycles=args.settle_cycles,
                                   sign_fix=not args.no_sign_fix,
                                   mid=None if args.mid is None else args.mid * 1e-3,
                                   keep_mean=args.keep_mean,
                                   control=_control_flag(getattr(args, "control", None)),
                                   **_tolerances(args)),
        names=_plan_names(args.names_from) if getattr(args, "names_from", None) else None,
        strict=bool(getattr(args, "strict", False)),
        manifest=_manifest_flag(args), name_pattern=getattr(args, "name_pattern", None),
        rig=_rig_flag(args))


def _rig_flag(args):
    """The ``--rig`` calibration, read (a bad file: its error, naming it)."""
    path = getattr(args, "rig", None)
    if not path:
        return None
    from dampfit.bench.rig import load_rig

    return load_rig(path)


def data_paths(args, camp=None) -> list[str]:
    """What a card's provenance hashes: the data given, the test matrix, and (when only a
    matrix was given) the files its tests came from.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``data``, ``manifest``).
    camp : Campaign, optional
        The campaign read (its tests' source files).

    Returns
    -------
    list of str
    """
    out = [str(p) for p in (getattr(args, "data", None) or [])]
    man = getattr(args, "manifest", None)
    if man:
        out.append(str(man))
    if not getattr(args, "data", None) and camp is not None:
        for t in camp.tests:
            src = str(t.source).split("#")[0]
            if src not in out and Path(src).is_file():
                out.append(src)
    return out


def _manifest_flag(args):
    """--manifest FILE (read with the data: a bad one is a user error naming its line); no
    data and no manifest is a user error."""
    man = getattr(args, "manifest", None)
    if not getattr(args, "data", None) and not man:
        raise UserError("no data: give files or folders, or --manifest FILE")
    return man


def _tolerances(args) -> dict:
    """--cycle-tolerance / --amplitude-tolerance PCT (a steady group's half-cycles)."""
    out = {}
    for flag, key in (("cycle_tolerance", "tolerance"),
                      ("amplitude_tolerance", "amplitude_tolerance")):
        v = getattr(args, flag, None)
        if v is None:
            continue
        if not 0 < v < 50:
            raise UserError(f"--{flag.replace('_', '-')} {v:g}: expected a percentage in (0, 50)")
        out[key] = v / 100.0
    return out


def _control_flag(text):
    """--control 0.87V / 0.5A / 500mA: the tests' control input (checked now, one line)."""
    if text is None:
        return None
    from dampfit.bench.campaign import parse_control

    try:
        parse_control(text)
    except ValueError as exc:
        raise UserError(f"--control {text}: {exc}") from None
    return text


def _plan_names(ref: str) -> list[str]:
    from dampfit.bench.planfile import load_plan
    from dampfit.bench.presets import PRESETS, preset

    plan = preset(ref) if ref in PRESETS else load_plan(ref)
    return [{"name": t.name, "amplitude_mm": t.cycle.amplitude * 1e3,
             "frequency_hz": t.cycle.frequency} for t in plan.tests]


def add_ingest_flags(p, data: bool = True) -> None:
    """Add the ingestion flags to a subparser.

    The ``data`` arguments, the reading flags and the conditioning flags.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subparser (of ``ingest``, ``fit``, ``diagnose``, ``accept``, ``compare``).
    data : bool
        Add the ``data`` arguments too (``compare`` has its own two).
    """
    if data:
        p.add_argument("data", nargs="*", help="files or campaign folders (none: the files "
                       "--manifest lists)")
    g = p.add_argument_group("reading")
    g.add_argument("--manifest", metavar="FILE",
                   help="the campaign's test matrix: a CSV with a 'file' column and a row per "
                        "file (current [A], voltage [V], temperature [degC], serial, name, "
                        "preprocessing, any 'name [unit]'); a folder's tests.csv, test_matrix.csv or "
                        "*.manifest.csv is found without it")
    g.add_argument("--rig", metavar="RIG.toml",
                   help="the rig's calibration (dampfit calibrate): its stiffness, channel "
                        "delay and moving mass taken out of every test before anything reads "
                        "it")
    g.add_argument("--name-pattern", metavar="PATTERN",
                   help="how the lab names its files, e.g. 'MR_A{amplitude [mm]}"
                        "F{frequency [Hz]:p}I{current [A]:p}' (':p' a decimal mark; "
                        "{serial}, {name}, {*} anything)")
    g.add_argument("--column", action="append", metavar="CH=NAME|N",
                   help="column for a channel (time, displacement, force, temperature, "
                        "velocity; current or voltage: the control input of an MR damper) by "
                        "name or by 1-based position (files without a header row)")
    g.add_argument("--column-map", metavar="FILE",
                   help="saved column mapping (JSON, TOML or CSV: channel = column [, unit]); "
                        "FILE.columns.json|toml|csv beside a data file is found by itself")
    g.add_argument("--unit", action="append", metavar="CH=UNIT", help="unit of a channel")
    g.add_argument("--flip", action="append", metavar="CH", help="negate a channel")
    g.add_argument("--sample-rate", type=float, metavar="HZ", help="when there is no time column")
    g.add_argument("--dbc", help="DBC file for CAN logs")
    g.add_argument("--signal", action="append", metavar="CH=MSG.SIGNAL", help="CAN signal")
    g.add_argument("--signal-map", metavar="FILE", help="saved signal mapping (JSON or TOML)")
    g.add_argument("--shift", action="append", metavar="CH=MS",
                   help="subtract a known latency from a CAN stream [ms]")
    g.add_argument("--strict", action="store_true",
                   help="a file that yields no test is an error (default: a warning naming it; "
                        "exit 2 only when no test at all remains)")
    g.add_argument("--names-from", metavar="PLAN",
                   help="name the tests found in a continuous log after a plan (preset or "
                        "plan file), in the order they were run")
    g = p.add_argument_group("conditioning")
    g.add_argument("--keep-ramps", action="store_true", help="evaluate ramp cycles too")
    g.add_argument("--settle-cycles", type=int, default=1, help="steady cycles not evaluated")
    g.add_argument("--no-sign-fix", action="store_true", help="keep an inverted force sign")
    g.add_argument("--mid", type=float, metavar="MM", help="mid-stroke position in the raw data")
    g.add_argument("--keep-mean", action="store_true", help="no mean-position removal")
    g.add_argument("--cycle-tolerance", type=float, metavar="PCT",
                   help="half-cycles of a steady test may differ this much in duration "
                        "(default 8 %%; a stroke whose up and down halves differ, as a shaking "
                        "table's, needs more)")
    g.add_argument("--amplitude-tolerance", type=float, metavar="PCT",
                   help="... and in amplitude (default 3 %%; a drifting mid-position needs more)")
    g.add_argument("--control", metavar="VALUE",
                   help="the control input of every test read (coil current or command "
                        "voltage, e.g. 0.87V, 0.5A, 500mA) when the files have no such channel "
                        "(default: from the file name, e.g. mr_0.87V_..., when it says)")


def _kns(value) -> str:
    """N s/m as kN s/m for a table cell ('-' when not known)."""
    return "-" if value is None else f"{value / 1e3:.2f}"


def cmd_calibrate(args) -> int:
    """``dampfit calibrate``: the rig's stiffness, channel delay and moving mass from sine runs
    on a rigid dummy (or a reference spring), written as a rig file for ``--rig``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the reading flags, ``out``, ``reference_stiffness``,
        ``json``, ``force``).

    Returns
    -------
    int
        Exit code 0; runs that cannot calibrate (one frequency, a damper instead of a dummy, a
        clipped force) raise a user error naming the file (exit 2).
    """
    from dampfit.bench.ingest import ingest
    from dampfit.bench.rig import calibrate, rig_text, save_rig

    if getattr(args, "rig", None):
        raise UserError("--rig corrects a campaign for a calibration; calibrate makes one")
    refuse_existing(args.out, args.json if args.json != "-" else None, force=args.force)
    opts = ingest_options(args)
    # a dummy's loop has next to no work: its sign is no convention to fix
    opts.condition.sign_fix = False
    camp = ingest(args.data, opts)
    rig = calibrate(camp.tests, reference_stiffness=args.reference_stiffness)
    doc = rig.to_dict()
    if args.json != "-":
        freqs = ", ".join(f"{r['frequency_hz']:.4g}" for r in rig.runs)
        print(f"{len(rig.runs)} calibration run(s) at {freqs} Hz: {rig.describe()}")
        if rig.reference:
            print(f"  the reference spring {rig.reference['stiffness_n_per_m'] / 1e6:.4g} MN/m "
                  f"measured {rig.reference['measured_n_per_m'] / 1e6:.4g} MN/m in series "
                  "with the rig")
        print("  (a rigid dummy dissipates nothing: the phase of force over stroke is taken "
              "for the channel's delay)")
    emit_json(doc, args.json, args.force)
    if args.out:
        save_rig(rig, args.out, force=args.force)
        say(args, f"wrote rig file {args.out}")
    elif args.json != "-":
        print(rig_text(rig), end="")
    return 0


def cmd_ingest(args) -> int:
    """``dampfit ingest``: read bench files or CAN logs into a conditioned campaign.

    Prints one line per test (amplitude [mm], frequency [Hz], peak velocity [mm/s], mean
    position [mm], cycles, rebound and compression force [kN], c_eq [kN s/m], quality) and the
    warnings unless ``--json -``; writes ``--json`` (tests, warnings, F-v table, skipped files)
    and the conditioned campaign to ``--out``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0; unreadable input or no test found raises a user error (exit 2).
    """
    from dampfit.bench.ingest import ingest, summary_rows, write_conditioned

    opts = ingest_options(args)
    refuse_existing(args.out, force=args.force)
    camp = ingest(args.data, opts)
    rows = summary_rows(camp)
    human = args.json != "-"
    if human:
        print(f"{len(rows)} test(s) from {len({r['source'].split('#')[0] for r in rows})} file(s)")
        print(f"{'test':<26} {'A [mm]':>7} {'f [Hz]':>7} {'v [mm/s]':>8} {'mean':>6} {'cyc':>4} "
              f"{'F reb [kN]':>10} {'F com [kN]':>10} {'c_eq [kNs/m]':>12}  quality")
        for r in rows:
            fr = r["peak_force_rebound_n"]
            fc = r["peak_force_compression_n"]
            ctl = r.get("control")
            flags = ([f"at {ctl['value']:.4g} {ctl['unit']}"] if ctl else []) + (
                ["sign inverted" + (", corrected" if r["sign_corrected"] else "")]
                if r["sign_inverted"] else []) + r["quality"]
            print(f"{r['name'][:26]:<26} {r['amplitude_mm']:7.3f} {r['frequency_hz']:7.4g} "
                  f"{r['velocity_mms']:8.2f} {r['mean_position_mm']:6.2f} {r['cycles']:>4} "
                  f"{'-' if fr is None else f'{fr / 1e3:10.3f}':>10} "
                  f"{'-' if fc is None else f'{fc / 1e3:10.3f}':>10} "
                  f"{_kns(r['c_eq_ns_per_m']):>12}  {'; '.join(flags) or 'ok'}")
        for w in said_once(camp.warnings):
            print(f"warning: {w}")
    emit_json({"tests": rows, "warnings": camp.warnings, "fv_table": camp.meta.get("fv_table"),
               "skipped": camp.meta.get("skipped", [])},
              args.json, args.force)
    if args.out:
        write_conditioned(camp, args.out, force=args.force)
        say(args, f"wrote conditioned campaign {args.out}")
    return 0


# ---------------------------------------------------------------------------------------------
def plan_source(p) -> None:
    """Add the flags that give a plan to a subparser.

    A preset or plan file, or lists of amplitudes [mm], frequencies [Hz] or velocities [mm/s].

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subparser (of ``plan``, ``bench``).
    """
    p.add_argument("plan", nargs="?", help="preset name or plan file (.toml)")
    p.add_argument("--amplitude", metavar="MM,...", help="amplitudes [mm]")
    p.add_argument("--frequency", metavar="HZ,...", help="frequencies [Hz]")
    p.add_argument("--velocity", metavar="MM_S,...", help="peak velocities [mm/s]")
    p.add_argument("--cycles", type=int, help="evaluated cycles per test (lists)")
    p.add_argument("--ramp", type=float, help="ramp-in/out cycles (lists)")
    p.add_argument("--settle", type=int, help="settle cycles (lists)")
    p.add_argument("--mean", type=float, help="mean position [mm] (lists)")
    p.add_argument("--rate", type=float, help="sample rate [Hz]")
    p.add_argument("--pause", type=float, help="pause between tests [s]")


def register(sub) -> None:
    """Add ``plan``, ``bench`` and ``ingest`` to the ``dampfit`` subparsers ``sub``."""
    p = sub.add_parser("plan", help="plan a test programme: table, limits, drive files")
    plan_source(p)
    p.add_argument("--spec", metavar="SPEC.toml",
                   help="plan exactly the tests an acceptance specification needs")
    p.add_argument("--list", action="store_true", help="list the presets")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--save", metavar="PLAN.toml", help="write the plan file")
    p.add_argument("--drive", metavar="FILE.csv", help="write the drive signal (CSV)")
    p.add_argument("--profile", metavar="FILE.txt", help="write a tab-separated profile")
    p.add_argument("--segments", metavar="FILE.csv", help="write the per-test segment table")
    p.add_argument("--rig", help="rig preset with its limits (mts-50kn)")
    p.add_argument("--stroke-mm", type=float, help="stroke limit |x| [mm]")
    p.add_argument("--max-velocity-mms", type=float)
    p.add_argument("--max-acceleration", type=float, help="[m/s^2]")
    p.add_argument("--max-force-kn", type=float)
    p.add_argument("--max-flow-lpm", type=float)
    p.add_argument("--piston-area-cm2", type=float, help="actuator piston area (for the flow)")
    p.add_argument("--max-frequency-hz", type=float)
    p.add_argument("--model", help="predict the peak force of each test with this model")
    p.add_argument("--card", help="or with this damper card (JSON)")
    p.add_argument("--param", action="append", metavar="NAME=VALUE")
    p.add_argument("--peak-force-kn", type=float, help="or take this peak force for all tests")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("bench", help="run a plan on the virtual bench, record CSV or CAN")
    plan_source(p)
    p.add_argument("--model", help="damper model (the truth)")
    p.add_argument("--card", help="or a damper card (JSON) as the truth")
    p.add_argument("--param", action="append", metavar="NAME=VALUE")
    p.add_argument("--out", required=True, help="campaign folder, or FILE.blf / FILE.asc")
    p.add_argument("--dialect", default="plain", help="CSV dialect: plain, de, units-row, "
                   "abs-time, mts")
    p.add_argument("--continuous", action="store_true", help="also write one continuous log")
    p.add_argument("--noise-force", type=float, default=5.0, help="force noise rms [N]")
    p.add_argument("--noise-disp-um", type=float, default=2.0, help="displacement noise [um]")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--offset", type=float, default=0.0, help="load-cell offset [N]")
    p.add_argument("--moving-mass", type=float, default=0.0, help="mass seen by the cell [kg]")
    p.add_argument("--delay-ms", type=float, default=0.0, help="force channel delay [ms]")
    p.add_argument("--force-latency-ms", type=float, default=2.0, help="CAN force latency")
    p.add_argument("--control", metavar="VALUES",
                   help="a virtual MR damper: run the plan at each operating point (e.g. "
                        "0,0.5,1,1.5A) with the parameters of a --card that has a control "
                        "section; the input goes into each file's name")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("calibrate", help="the rig's stiffness, channel delay and moving mass "
                                         "from sine runs on a rigid dummy (a rig file for "
                                         "--rig)")
    add_ingest_flags(p)
    p.add_argument("--out", metavar="RIG.toml", help="write the rig file")
    p.add_argument("--reference-stiffness", type=float, metavar="N/m",
                   help="the runs are on a reference spring of this stiffness, not a dummy")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("ingest", help="read bench files or CAN logs into a conditioned campaign")
    add_ingest_flags(p)
    p.add_argument("--out", metavar="DIR", help="write the conditioned campaign")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_ingest)


