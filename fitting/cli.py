"""The ``dampfit`` command: a thin layer over the library.

Exit codes: 0 ok, 1 ran but found problems, 2 bad input (a clear message, no traceback;
``--debug`` shows the traceback).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

import models  # lazy (models/__init__.py): nothing heavy is loaded until a command needs it
from bench.plan import PlanError
from bench.record import IngestError
from models._io import OutputExistsError, atomic_write
from models.params import ModelError


class UserError(Exception):
    """Bad input from the user: printed as one paragraph, exit code 2."""


def tool_version() -> str:
    try:
        return version("dampfit")
    except PackageNotFoundError:  # running from a source tree without install
        return "0+unknown"


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def parse_params(items: list[str] | None) -> dict[str, float]:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UserError(f"--param {item!r}: expected NAME=VALUE (SI units), e.g. k_s=8e6")
        name, val = item.split("=", 1)
        try:
            out[name.strip()] = float(val)
        except ValueError:
            raise UserError(f"--param {item!r}: {val!r} is not a number") from None
    return out


def parse_floats(text: str, what: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise UserError(f"{what}: no numbers given")
    return vals


def emit_json(obj, dest: str | None, force: bool) -> None:
    if dest is None:
        return
    from models.card import _json

    text = json.dumps(obj, indent=2, default=_json) + "\n"
    if dest == "-":
        sys.stdout.write(text)
    else:
        atomic_write(dest, text, force=force)


def read_drive(path: str) -> tuple[np.ndarray, np.ndarray]:
    """A drive file: CSV with a time column [s] and a displacement column [m] or [mm]
    (header names such as ``time_s``, ``displacement_mm``, ``t [s]``, ``x [mm]``)."""
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise UserError(f"{path}: no such drive file")
    try:
        df = pd.read_csv(p, sep=None, engine="python", comment="#")
    except Exception as exc:  # pandas raises many types for unreadable text
        raise UserError(f"{path}: cannot be read as a CSV table ({exc})") from None
    cols = {c.lower().strip(): c for c in df.columns}
    tcol = next((cols[c] for c in cols if c.startswith(("time", "t ", "t[", "t_")) or c == "t"), None)
    xcol = next((cols[c] for c in cols if c.startswith(("disp", "x", "stroke", "position"))), None)
    if tcol is None or xcol is None:
        raise UserError(f"{path}: needs a time column and a displacement column; found "
                        f"{list(df.columns)}")
    t = pd.to_numeric(df[tcol], errors="coerce").to_numpy(float)
    x = pd.to_numeric(df[xcol], errors="coerce").to_numpy(float)
    bad = ~(np.isfinite(t) & np.isfinite(x))
    if bad.any():
        line = int(np.argmax(bad)) + 2
        raise UserError(f"{path}, line {line}: non-numeric time or displacement")
    if len(t) < 2:
        raise UserError(f"{path}: {len(t)} data row(s); a drive needs at least two samples")
    dt = np.diff(t)
    if np.any(dt <= 0):
        line = int(np.argmax(dt <= 0)) + 3
        raise UserError(f"{path}, line {line}: time does not increase")
    if "mm" in xcol.lower():
        x = x * 1e-3
    if "ms" in tcol.lower().replace("time", ""):
        t = t * 1e-3
    return t, x


# ---------------------------------------------------------------------------------------------
# commands
# ---------------------------------------------------------------------------------------------
def cmd_models(args) -> int:
    if args.name:
        m = models.get_model(args.name)
        if args.json:
            emit_json({"model": m.name, "elements": m.element_names(),
                       "params": {p.name: {"value": p.value, "unit": p.unit, "min": p.min,
                                           "max": p.max, "vary": p.vary, "doc": p.doc,
                                           "measurement": p.name in m.measurement_params}
                                  for p in m.params}}, args.json, args.force)
        else:
            print(m.describe())
        return 0
    print("models (extend with '+element', e.g. maxwell+friction+gas_spring):")
    for n in models.model_names():
        print(f"  {n:<14} {models.model_doc(n)}")
    print("elements:")
    for n in models.element_names():
        cls = models.element_class(n)
        pars = ", ".join(f"{p.name} [{p.unit}]" for p in cls.params)
        print(f"  {n:<20} {cls.role:<12} {cls.doc}  ({pars})")
    return 0


def cmd_simulate(args) -> int:
    params = parse_params(args.param)
    model = args.model
    if args.model.lower().endswith(".json") or Path(args.model).is_file():
        from models.card import load_card

        card_model, card_values = load_card(args.model).build(
            with_measurement=args.with_measurement)
        model = card_model
        params = {**card_values, **params}
    if args.drive:
        t, x = read_drive(args.drive)
    elif args.sine:
        vals = parse_floats(args.sine, "--sine")
        if len(vals) not in (2, 3) or vals[0] <= 0 or vals[1] <= 0:
            raise UserError("--sine: expected AMPLITUDE_MM,FREQUENCY_HZ[,CYCLES], all positive")
        amp, f = vals[0] * 1e-3, vals[1]
        cycles = vals[2] if len(vals) == 3 else 5
        n = int(round(cycles * args.rate / f))
        t = np.arange(n + 1) / args.rate
        x = amp * np.sin(2 * np.pi * f * t)
    else:
        raise UserError("simulate needs --drive FILE or --sine AMPLITUDE_MM,FREQUENCY_HZ")
    res = models.simulate(model, params, t, x, states=True)
    cols = {"time_s": t, "displacement_m": x, "force_n": res.force}
    if args.states:
        cols.update({"piston_displacement_m": res.piston_displacement,
                     "piston_velocity_m_per_s": res.piston_velocity,
                     "fsd_opening": res.fsd_opening, "position_opening": res.position_opening,
                     "temperature_k": res.temperature})
    header = ",".join(cols)
    body = np.column_stack(list(cols.values()))
    meta = {"tool": f"dampfit {tool_version()}", "command": "simulate",
            "model": models.get_model(model).name, "params": params,
            "samples": len(t), "columns": list(cols)}
    side = Path(str(args.out) + ".json")
    if side.exists() and not args.force:
        raise OutputExistsError(f"{side}: exists already; use --force to overwrite it")
    # the table reads with pandas.read_csv(path) and no options: the metadata goes beside it
    lines = ([f"# dampfit {tool_version()} simulate {models.get_model(model).name} "
              f"{json.dumps(params)}"] if args.comment else []) + [header]
    lines += [",".join(f"{v:.9g}" for v in row) for row in body]
    atomic_write(args.out, "\n".join(lines) + "\n", force=args.force)
    atomic_write(side, json.dumps(meta, indent=2) + "\n", force=True)
    print(f"wrote {args.out}: {len(t)} samples, force {res.force.min():.1f} .. "
          f"{res.force.max():.1f} N")
    return 0


def cmd_kstar(args) -> int:
    params = parse_params(args.param)
    fr = parse_floats(args.freq, "--freq")
    if any(f <= 0 for f in fr):
        raise UserError("--freq: frequencies must be positive")
    amp = args.amplitude * 1e-3
    if amp <= 0:
        raise UserError("--amplitude must be positive")
    from models import frequency as freq

    sims = freq.simulated_kstar(args.model, params, fr, amp)
    closed = freq.closed_form_kstar(args.model, params, 2 * np.pi * np.asarray(fr))
    rows = []
    print(f"{args.model}: first harmonic at amplitude {args.amplitude:g} mm")
    print(f"{'f [Hz]':>8} {'K_e [MN/m]':>11} {'C_e [kN s/m]':>13} {'loss [deg]':>10} "
          f"{'E/cycle [J]':>11}" + ("  closed form K_e, C_e" if closed is not None else ""))
    for i, (f, h) in enumerate(zip(fr, sims)):
        row = {"frequency_hz": f, "k_storage_n_per_m": h.k_storage, "k_loss_n_per_m": h.k_loss,
               "c_eq_ns_per_m": h.c_eq, "c_e_ns_per_m": h.c_e,
               "loss_angle_deg": np.degrees(h.loss_angle), "energy_per_cycle_j": h.energy_per_cycle}
        extra = ""
        if closed is not None:
            ks = closed[i]
            row["closed_form"] = {"k_storage_n_per_m": ks.real, "k_loss_n_per_m": ks.imag}
            extra = f"  {ks.real / 1e6:9.4f} {ks.imag / (2 * np.pi * f) / 1e3:10.3f}"
        rows.append(row)
        print(f"{f:8.3g} {h.k_storage / 1e6:11.4f} {h.c_e / 1e3:13.3f} "
              f"{np.degrees(h.loss_angle):10.2f} {h.energy_per_cycle:11.3f}{extra}")
    emit_json({"model": args.model, "amplitude_m": amp, "params": params, "rows": rows},
              args.json, args.force)
    return 0


def cmd_demo(args) -> int:
    from .demo import run_demo

    return run_demo(Path(args.out), force=args.force, fresh=args.fresh)


def _load_plan_arg(args):
    """A plan from a preset name, a plan file, or list flags."""
    from bench import planfile, presets

    src = getattr(args, "plan", None)
    lists = [getattr(args, k, None) for k in ("amplitude", "frequency", "velocity")]
    if src and any(lists):
        raise UserError("give a preset/plan file or --amplitude/--frequency/--velocity, not both")
    if src:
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
                        "), a plan file, or --amplitude/--frequency/--velocity lists")
    changes = {}
    if getattr(args, "rate", None):
        changes["sample_rate"] = args.rate
    if getattr(args, "pause", None) is not None:
        changes["pause"] = args.pause
    if changes:

        from bench.plan import Plan

        plan = Plan(**{**{k: getattr(plan, k) for k in ("name", "tests", "pause", "sample_rate",
                                                           "description", "source", "printed")},
                       **changes})
    return plan


def _rig_from_args(args):
    from bench.limits import RIGS, Rig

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


def cmd_export(args) -> int:
    from models.card import load_card
    from models.exporters import EXPORTERS, export

    fmt = args.format
    if fmt is None:
        suffix = Path(args.out).suffix.lower()
        by_suffix = {e.suffix: e.name for e in EXPORTERS.values() if e.suffix}
        if suffix not in by_suffix:
            raise UserError(f"--out {args.out}: cannot tell the format from the suffix "
                            f"{suffix or '(none)'}; give --format "
                            f"{{{','.join(EXPORTERS)}}}")
        fmt = by_suffix[suffix]
    card = load_card(args.card)
    path = export(card, fmt, args.out, force=args.force)
    notes = {"dpr": "F-v curve; series stiffness and valves in its comments",
             "fmu": "FMI 2.0 co-simulation, linux64; input x [m], output F [N]",
             "subvar": "Simpack subvars for a series spring-damper + F-v input function",
             "modelica": "series spring + table dashpot model",
             "csv": "fv.csv and kstar.csv", "json": "damper card"}
    _say(args, f"wrote {fmt} {path} ({notes.get(fmt, '')})")
    return 0


def model_or_card(args, params: dict) -> tuple:
    """(model, parameter values) from --model NAME or --card CARD.json (flags override)."""
    if getattr(args, "card", None):
        if args.model:
            raise UserError("give --model or --card, not both")
        from models.card import load_card

        m, vals = load_card(args.card).build()
        return m, {**vals, **params}
    if not args.model:
        raise UserError("which damper? give --model NAME or --card CARD.json")
    return args.model, params


def cmd_plan(args) -> int:
    from bench import drive as drv
    from bench import planfile
    from bench.limits import check_plan, model_peak_force
    from bench.presets import PRESETS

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
    checks = check_plan(plan, rig, peak) if rig is not None else []
    forces = {}
    if callable(peak):
        forces = {t.name: peak(t) for t in plan.tests}
    elif peak is not None:
        forces = {t.name: peak for t in plan.tests}
    bad = [c for c in checks if not c.ok]
    rows = []
    for t in plan.tests:
        row = {"name": t.name, "group": t.group, "amplitude_mm": t.amplitude * 1e3,
               "frequency_hz": t.frequency, "velocity_mms": t.velocity * 1e3,
               "mean_mm": t.mean * 1e3, "cycles": t.cycles, "ramp_cycles": t.ramp_cycles,
               "settle_cycles": t.settle_cycles, "duration_s": t.duration,
               "acceleration_ms2": t.cycle.acceleration, "exposes": list(t.exposes)}
        if t.name in forces:
            row["peak_force_kn"] = forces[t.name] / 1e3
        row["limits"] = [{"quantity": c.quantity, "value": c.value, "limit": c.limit,
                          "unit": c.unit, "margin": c.margin, "margin_pct": c.margin_pct,
                          "ok": c.ok} for c in checks if c.test == t.name]
        rows.append(row)
    if args.json != "-":
        print(f"plan {plan.name}: {len(plan.tests)} tests, {plan.duration:.1f} s "
              f"({plan.duration / 60:.1f} min) with {plan.pause:g} s pauses, "
              f"{plan.sample_rate:g} Hz" + (f"  [{plan.source}]" if plan.source else ""))
        print(f"{'#':>2} {'test':<18} {'A [mm]':>7} {'f [Hz]':>7} {'v [mm/s]':>8} "
              f"{'cycles':>9} {'time [s]':>8}" + (" F [kN]" if forces else "") + "  exposes")
        for i, r in enumerate(rows, 1):
            cyc = f"{r['ramp_cycles']:g}+{r['settle_cycles']}+{r['cycles']}"
            fk = f" {r['peak_force_kn']:6.2f}" if "peak_force_kn" in r else ""
            flag = " !" if any(not c["ok"] for c in r["limits"]) else ""
            print(f"{i:>2} {r['name']:<18} {r['amplitude_mm']:7.4g} {r['frequency_hz']:7.4g} "
                  f"{r['velocity_mms']:8.4g} {cyc:>9} {r['duration_s']:8.1f}{fk}  "
                  f"{', '.join(r['exposes']) or '-'}{flag}")
        if rig is not None:
            if bad:
                print(f"\n{len(bad)} limit violation(s) on rig {rig.name}:")
                for c in bad:
                    print(f"  {c.test}: {c.quantity} {c.value:.4g} {c.unit} > limit "
                          f"{c.limit:.4g} {c.unit} (over by {-c.margin:.4g} {c.unit}, "
                          f"{-c.margin_pct:.1f} %)")
            else:
                tight = min(checks, key=lambda c: c.margin_pct) if checks else None
                print(f"\nall tests within the limits of rig {rig.name}" +
                      (f"; tightest: {tight.test} {tight.quantity} {tight.value:.4g} of "
                       f"{tight.limit:.4g} {tight.unit} ({tight.margin_pct:.1f} % margin)"
                       if tight else ""))
    emit_json({"plan": plan.name, "source": plan.source, "sample_rate_hz": plan.sample_rate,
               "pause_s": plan.pause, "duration_s": plan.duration, "tests": rows,
               "rig": None if rig is None else {k: getattr(rig, k) for k in
                                                rig.__dataclass_fields__},
               "violations": len(bad)}, args.json, args.force)
    if args.save:
        planfile.save_plan(plan, args.save, force=args.force)
        _say(args, f"wrote plan file {args.save}")
    if args.drive or args.profile or args.segments:
        d = drv.build_drive(plan)
        if args.drive:
            drv.write_drive_csv(d, args.drive, force=args.force)
            _say(args, f"wrote drive {args.drive} ({len(d.t)} samples)")
        if args.profile:
            drv.write_drive_profile(d, args.profile, force=args.force)
            _say(args, f"wrote profile {args.profile}")
        if args.segments:
            drv.write_segment_table(d, args.segments, force=args.force)
            _say(args, f"wrote segment table {args.segments}")
    return 1 if bad else 0


def _say(args, text: str) -> None:
    print(text, file=sys.stderr if getattr(args, "json", None) == "-" else sys.stdout)


def cmd_bench(args) -> int:
    from bench import export, virtual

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
    for p in targets:
        if p.exists() and not args.force:
            raise OutputExistsError(f"{p}: exists already; use --force to overwrite it")
    model_arg, params = model_or_card(args, params)
    run = virtual.run_plan(plan, model_arg, params, daq, terms)
    if can_out:
        settings = export.CanSettings(force_latency=args.force_latency_ms * 1e-3)
        counts = export.write_can_log(run.t, run.x, run.force, run.temperature, out, settings,
                                      force_overwrite=args.force)
        manifest = {"format": "dampfit CAN log", "log": out.name,
                    "dbc": str(export.BENCH_DBC.name), "can": settings.__dict__,
                    "frames": counts, "meta": run.campaign.meta,
                    "tests": [export.test_record(t) for t in run.campaign.tests]}
        atomic_write(targets[1], json.dumps(manifest, indent=2, default=float) + "\n",
                     force=args.force)
        print(f"wrote CAN log {out} ({sum(counts.values())} frames: "
              + ", ".join(f"{k} {v}" for k, v in counts.items()) + f") and {targets[1]}")
    else:
        cont = (run.t, run.x, run.force, run.temperature) if args.continuous else None
        export.write_campaign(run.campaign, out, args.dialect, force=args.force, continuous=cont)
        print(f"wrote campaign {out}: {len(run.campaign)} tests in dialect {args.dialect!r}"
              + (" + continuous log" if cont else "") + " + manifest.json")
    dT = run.temperature_true[-1] - run.temperature_true[0]
    print(f"plan {plan.name} on model {run.truth['model']}: {len(run.t)} samples "
          f"({run.t[-1]:.1f} s), peak force {np.abs(run.force_true).max() / 1e3:.2f} kN, "
          f"temperature rise {dT:.1f} K")
    return 0


def parse_assign(items: list[str] | None, flag: str) -> dict[str, str]:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UserError(f"{flag} {item!r}: expected CHANNEL=VALUE")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip().strip('"')
    return out


def ingest_options(args):
    """IngestOptions from the shared ingestion flags (ingest, fit, diagnose)."""
    from bench.condition import ConditionOptions
    from bench.ingest import IngestOptions
    from bench.readers.canlog import CanOptions, load_signal_map
    from bench.readers.csvtext import Options as TextOptions

    signals = load_signal_map(args.signal_map) if args.signal_map else {}
    signals.update(parse_assign(args.signal, "--signal"))
    shifts = {}
    for k, v in parse_assign(args.shift, "--shift").items():
        try:
            shifts[k] = float(v.removesuffix("ms")) * 1e-3
        except ValueError:
            raise UserError(f"--shift {k}={v}: expected milliseconds, e.g. force=2.5") from None
    chans = {"time", "displacement", "force", "temperature", "velocity"}
    for flag, d in (("--column", parse_assign(args.column, "--column")),
                    ("--unit", parse_assign(args.unit, "--unit"))):
        bad = set(d) - chans
        if bad:
            raise UserError(f"{flag}: unknown channel {sorted(bad)[0]!r}; channels: "
                            f"{', '.join(sorted(chans))}")
    return IngestOptions(
        text=TextOptions(columns=parse_assign(args.column, "--column"),
                         units=parse_assign(args.unit, "--unit"), flip=set(args.flip or []),
                         rate=args.sample_rate),
        can=CanOptions(dbc=args.dbc, signals=signals, shifts=shifts),
        condition=ConditionOptions(keep_ramps=args.keep_ramps, settle_cycles=args.settle_cycles,
                                   sign_fix=not args.no_sign_fix,
                                   mid=None if args.mid is None else args.mid * 1e-3,
                                   keep_mean=args.keep_mean),
        names=_plan_names(args.names_from) if getattr(args, "names_from", None) else None,
        strict=bool(getattr(args, "strict", False)))


def _plan_names(ref: str) -> list[str]:
    from bench.planfile import load_plan
    from bench.presets import PRESETS, preset

    plan = preset(ref) if ref in PRESETS else load_plan(ref)
    return [{"name": t.name, "amplitude_mm": t.cycle.amplitude * 1e3,
             "frequency_hz": t.cycle.frequency} for t in plan.tests]


def add_ingest_flags(p) -> None:
    p.add_argument("data", nargs="+", help="files or campaign folders")
    g = p.add_argument_group("reading")
    g.add_argument("--column", action="append", metavar="CH=NAME",
                   help="column for a channel (time, displacement, force, temperature)")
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


def _kns(value) -> str:
    """N s/m as kN s/m for a table cell ('-' when not known)."""
    return "-" if value is None else f"{value / 1e3:.2f}"


def cmd_ingest(args) -> int:
    from bench.ingest import ingest, summary_rows, write_conditioned

    opts = ingest_options(args)
    if args.out and Path(args.out).exists() and not args.force:
        raise OutputExistsError(f"{args.out}: exists already; use --force to overwrite it")
    camp = ingest(args.data, opts)
    rows = summary_rows(camp)
    human = args.json != "-"
    if human:
        print(f"{len(rows)} test(s) from {len(args.data)} input(s)")
        print(f"{'test':<26} {'A [mm]':>7} {'f [Hz]':>7} {'v [mm/s]':>8} {'mean':>6} {'cyc':>4} "
              f"{'F reb [kN]':>10} {'F com [kN]':>10} {'c_eq [kNs/m]':>12}  quality")
        for r in rows:
            fr = r["peak_force_rebound_n"]
            fc = r["peak_force_compression_n"]
            flags = (["sign inverted" + (", corrected" if r["sign_corrected"] else "")]
                     if r["sign_inverted"] else []) + r["quality"]
            print(f"{r['name'][:26]:<26} {r['amplitude_mm']:7.3f} {r['frequency_hz']:7.4g} "
                  f"{r['velocity_mms']:8.2f} {r['mean_position_mm']:6.2f} {r['cycles']:>4} "
                  f"{'-' if fr is None else f'{fr / 1e3:10.3f}':>10} "
                  f"{'-' if fc is None else f'{fc / 1e3:10.3f}':>10} "
                  f"{_kns(r['c_eq_ns_per_m']):>12}  {'; '.join(flags) or 'ok'}")
        for w in camp.warnings:
            print(f"warning: {w}")
    emit_json({"tests": rows, "warnings": camp.warnings, "fv_table": camp.meta.get("fv_table"),
               "skipped": camp.meta.get("skipped", [])},
              args.json, args.force)
    if args.out:
        write_conditioned(camp, args.out, force=args.force)
        _say(args, f"wrote conditioned campaign {args.out}")
    return 0


def fit_document(res, camp, elapsed: float) -> dict:
    """The JSON of ``dampfit fit``."""
    return {
        "model": res.model.name,
        "params": res.params_json(),
        "offsets": {k: {"value": v, "unit": "N", "stderr": res.offset_stderr.get(k)}
                    for k, v in res.offsets.items()},
        "metrics": {"nrmse": res.metrics["nrmse"], "nrmse_std": res.metrics["nrmse_std"],
                    "r2": res.metrics["r2"],
                    "per_test": res.per_test,
                    "residual_lag1_autocorrelation": res.metrics["residual_lag1_autocorrelation"],
                    "stderr_inflation": res.metrics["stderr_inflation"]},
        "correlation": {f"{a},{b}": c for (a, b), c in res.correl.items()},
        "warnings": list(camp.warnings) + list(res.warnings),
        "converged": res.converged,
        "method": res.method,
        "nfev": res.nfev,
        # None: one exact step per sample (a massless model without valves)
        "internal_step_s": res.h_max if res.h_max is not None and math.isfinite(res.h_max)
        else None,
        "elapsed_s": elapsed,
    }


def card_from_fit(res, doc: dict, data_paths: list[str]):
    from models.card import Card, sha256

    files = []
    for p in data_paths:
        pp = Path(p)
        for f in ([pp] if pp.is_file() else sorted(x for x in pp.rglob("*") if x.is_file())):
            files.append({"file": str(f), "sha256": sha256(f)})
    offs = list(res.offsets.values())
    meas = {"offset": {"value": float(np.mean(offs)) if offs else 0.0, "unit": "N",
                       "stderr": None, "doc": "mean of the per-test load-cell offsets"}}
    prov = {"tool_version": tool_version(), "data": files, "method": res.method,
            "fit": {"nrmse": doc["metrics"]["nrmse"], "r2": doc["metrics"]["r2"],
                    "converged": doc["converged"], "per_test": doc["metrics"]["per_test"],
                    "offsets": {k: v["value"] for k, v in doc["offsets"].items()}},
            # the programme the card was identified from, as the tests were found in the data
            "plan": [{"test": r["name"], "amplitude_mm": r.get("amplitude_mm"),
                      "frequency_hz": r.get("frequency_hz"), "velocity_mms": r.get("velocity_mms")}
                     for r in doc["metrics"]["per_test"]]}
    return Card.from_values(res.model, res.values, res.stderr, meas, prov)


def cmd_fit(args) -> int:
    import time as _time

    from bench.ingest import ingest
    from fitting.identify import identify

    t0 = _time.perf_counter()
    for dest in (args.card, args.json if args.json != "-" else None):
        if dest and Path(dest).exists() and not args.force:
            raise OutputExistsError(f"{dest}: exists already; use --force to overwrite it")
    if args.report and (Path(args.report) / "report.html").exists() and not args.force:
        raise OutputExistsError(f"{args.report}/report.html: exists already; use --force")
    model = models.get_model(args.model)  # an unknown model fails before any reading
    camp = ingest(args.data, ingest_options(args))
    res = identify(camp, model, points_per_cycle=args.points_per_cycle, offsets=args.offsets,
                   progress=not args.quiet)
    ci = {}
    if args.conf_interval:
        try:
            ci = res.conf_interval()
        except Exception as exc:  # lmfit raises plain errors when a profile cannot be traced
            res.warnings.append(f"confidence intervals could not be computed: {exc}")
    doc = fit_document(res, camp, _time.perf_counter() - t0)
    for name, d in ci.items():
        if name in doc["params"]:
            doc["params"][name]["conf_interval"] = d
    if ci:
        doc["conf_interval_note"] = ("lmfit profile intervals from the raw chi-square: unlike "
                                     "stderr they are not inflated for the residual's "
                                     "autocorrelation")
    human = args.json != "-"
    if human:
        print(f"fit {res.model.name} to {len(res.tests)} test(s): NRMSE "
              f"{100 * res.metrics['nrmse']:.2f} %, R^2 {res.metrics['r2']:.5f}, "
              f"{'converged' if res.converged else 'NOT converged'} in {doc['elapsed_s']:.1f} s")
        for k, v in doc["params"].items():
            se = "" if v["stderr"] is None else f" +- {v['stderr']:.3g}"
            print(f"  {k:<22} {v['value']:>12.6g}{se} {v['unit']}")
        print(f"  {'test':<22} {'NRMSE':>7} {'peak err':>9} {'offset [N]':>10}")
        for p in res.per_test:
            print(f"  {p['name'][:22]:<22} {100 * p['nrmse']:6.2f}% {100 * p['peak_force_error']:+8.2f}%"
                  f" {p['offset_n']:10.1f}")
        for w in doc["warnings"]:
            print(f"warning: {w}")
    emit_json(doc, args.json, args.force)
    if args.card:
        card_from_fit(res, doc, args.data).save(args.card, force=args.force)
        _say(args, f"wrote card {args.card}")
    if args.report:
        from fitting.report import write_fit_report

        p = write_fit_report(res, doc, args.report, force=args.force)
        _say(args, f"wrote report {p}")
    return 0 if res.converged else 1


def cmd_fit_table(args) -> int:
    from fitting.table import fit_table, read_table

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
    import time as _time

    from bench.ingest import ingest
    from fitting.diagnose import diagnose, diagnosis_document

    for dest in (args.card, args.json if args.json != "-" else None):
        if dest and Path(dest).exists() and not args.force:
            raise OutputExistsError(f"{dest}: exists already; use --force to overwrite it")
    if args.report and (Path(args.report) / "report.html").exists() and not args.force:
        raise OutputExistsError(f"{args.report}/report.html: exists already; use --force")
    models.get_model(args.base)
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
                 time_budget=args.time_budget)
    doc = diagnosis_document(d)
    doc["warnings"] = list(camp.warnings) + doc["warnings"]
    doc["elapsed_s"] = _time.perf_counter() - t0
    if args.json != "-":
        b = doc["base_metrics"]
        print(f"base model {doc['base_model']}: NRMSE {100 * b['nrmse']:.2f} % "
              f"(held-out {100 * b['holdout_nrmse']:.2f} %)")
        print("what is wrong:")
        for w in doc["wrong"]:
            print(f"  - {w['text']}")
        if not doc["findings"]:
            print("no catalogue effect gives a real held-out gain: the base model stands")
        for i, f in enumerate(doc["findings"], 1):
            g = f["gain"]
            pars = ", ".join(f"{k} = {v['value']:.4g} {v['unit']}" for k, v in f["params"].items())
            print(f"finding {i}: {f['effect']} ({pars}); NRMSE {100 * g['nrmse_before']:.2f} -> "
                  f"{100 * g['nrmse_after']:.2f} %, held-out {100 * g['holdout_nrmse_before']:.2f}"
                  f" -> {100 * g['holdout_nrmse_after']:.2f} %"
                  + (f"; alternatives: {', '.join(f['alternatives'])}" if f["alternatives"] else ""))
            for c in f.get("caveats", []):
                print(f"    caveat: {c}")
        fm = doc["final_metrics"]
        print(f"final model {doc['final_model']}: NRMSE {100 * fm['nrmse']:.2f} % (held-out "
              f"{100 * fm['holdout_nrmse']:.2f} %) in {doc['elapsed_s']:.0f} s")
        for r in doc["rejected"]:
            print(f"rejected: {r['text']}")
        if doc["stopped"]:
            print(f"stopped: {doc['stopped']}")
        if doc["device"]:
            print(f"device: {doc['device']}")
        print(f"static force: {doc['static_force']['text']}")
        for tr in doc["temperature"]:
            if not tr["fade"]:
                print(f"temperature: {tr['text']}")
        if doc["unexplained"]:
            print(f"unexplained: {doc['unexplained']}")
        for w in doc["warnings"]:
            print(f"warning: {w}")
    emit_json(doc, args.json, args.force)
    if args.card:
        fit_doc = fit_document(d.final_fit, camp, doc["elapsed_s"])
        card_from_fit(d.final_fit, fit_doc, args.data).save(args.card, force=args.force)
        _say(args, f"wrote card {args.card}")
    if args.report:
        from fitting.report import write_diagnosis_report

        p = write_diagnosis_report(d, doc, Path(args.report), force=args.force)
        _say(args, f"wrote report {p}")
    return 0


# ---------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="dampfit",
        description="Damper characterisation: plan bench tests, ingest logs, identify and "
                    "diagnose damper models, export damper cards.",
        epilog="exit codes: 0 done; 1 ran but found problems (a fit that did not converge, a "
               "plan beyond the rig's limits, a demo that found no cause); 2 bad input (the "
               "message names the file, line or flag; nothing is written).  --debug shows the "
               "traceback of an error.")
    ap.add_argument("--version", action="version", version=f"dampfit {tool_version()}")
    ap.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("demo", help="run the main job on shipped data")
    p.add_argument("--out", default="dampfit-demo", help="output folder (default dampfit-demo)")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument("--fresh", action="store_true",
                   help="run the virtual bench again (datasets/demo/make_demo_data.py) instead "
                        "of reading the shipped CAN log")
    p.set_defaults(func=cmd_demo)

    def plan_source(p):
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

    p = sub.add_parser("plan", help="plan a test programme: table, limits, drive files")
    plan_source(p)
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
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("ingest", help="read bench files or CAN logs into a conditioned campaign")
    add_ingest_flags(p)
    p.add_argument("--out", metavar="DIR", help="write the conditioned campaign")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_ingest)

    p = sub.add_parser("fit", help="identify a model from bench data (lmfit)")
    add_ingest_flags(p)
    p.add_argument("--model", default="maxwell", help="model to fit (default maxwell)")
    p.add_argument("--offsets", choices=["per_test", "shared", "none"], default="per_test",
                   help="load-cell offset per test (default), one shared, or none")
    p.add_argument("--points-per-cycle", type=int, default=100, help="decimation for the fit")
    p.add_argument("--card", metavar="CARD.json", help="write the damper card")
    p.add_argument("--report", metavar="DIR", help="write the HTML report and PNGs")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--conf-interval", action="store_true",
                   help="also lmfit's profile confidence intervals (1 and 2 sigma; slow)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser("fit-table", help="fit a dashpot law to a peak force-velocity table")
    p.add_argument("table", help="CSV: velocity and rebound/compression peak forces")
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
    p.add_argument("--card", metavar="CARD.json", help="card of the final model")
    p.add_argument("--report", metavar="DIR")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_diagnose)

    p = sub.add_parser("models", help="list models and elements, or describe one model")
    p.add_argument("name", nargs="?", help="model, e.g. maxwell or maxwell+friction")
    p.add_argument("--json", metavar="FILE|-", help="machine-readable description")
    p.add_argument("--force", action="store_true", help="overwrite an existing JSON file")
    p.set_defaults(func=cmd_models)

    p = sub.add_parser("simulate", help="force of a model or card for a displacement history")
    p.add_argument("model", help="model name (ifsd, maxwell+friction) or a damper card .json")
    p.add_argument("--with-measurement", action="store_true",
                   help="with a card: add its bench terms (offset...), as fitted")
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help="SI parameter value")
    p.add_argument("--drive", metavar="FILE", help="CSV with time [s] and displacement [m|mm]")
    p.add_argument("--sine", metavar="A_MM,F_HZ[,CYCLES]", help="sinusoidal drive instead")
    p.add_argument("--rate", type=float, default=1000.0, help="sample rate for --sine [Hz]")
    p.add_argument("--states", action="store_true", help="also write internal states")
    p.add_argument("--comment", action="store_true",
                   help="start the CSV with a '# dampfit ...' line (the metadata is always in "
                        "OUT.json beside it; without this the CSV reads with pandas.read_csv "
                        "and no options)")
    p.add_argument("--out", required=True, help="output CSV")
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    p.set_defaults(func=cmd_simulate)

    from models.exporters import EXPORTERS

    p = sub.add_parser("export", help="export a damper card for a simulator",
                       description="Formats: " + "; ".join(f"{e.name}: {e.doc}"
                                                          for e in EXPORTERS.values()))
    p.add_argument("card", help="damper card (.json, from fit --card or diagnose --card)")
    p.add_argument("--format", choices=list(EXPORTERS),
                   help="output format (default: from the suffix of --out)")
    p.add_argument("--out", required=True, help="output file (a folder for csv)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("kstar", help="equivalent stiffness and damping vs frequency")
    p.add_argument("model")
    p.add_argument("--param", action="append", metavar="NAME=VALUE")
    p.add_argument("--freq", default="0.5,1,2,4,6,10,20", help="frequencies [Hz]")
    p.add_argument("--amplitude", type=float, default=1.0, help="amplitude [mm] (default 1)")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_kstar)
    return ap


def _user_errors() -> tuple:
    """The exceptions that mean bad input (exit 2, one line, no traceback).  The fitting
    modules' own are taken from the modules already loaded: an error can only come from a
    module that ran, and nothing heavy is imported just to name its error class."""
    errs = [UserError, ModelError, PlanError, IngestError, OutputExistsError,
            OSError]  # OSError: missing, unwritable, disk full...
    for mod, name in (("fitting.identify", "FitError"), ("fitting.diagnose", "DiagnosisError")):
        m = sys.modules.get(mod)
        if m is not None:
            errs.append(getattr(m, name))
    return tuple(errs)


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if not getattr(args, "func", None):
        ap.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0
    except Exception as exc:
        if args.debug or not isinstance(exc, _user_errors()):
            raise
        print(f"dampfit {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
