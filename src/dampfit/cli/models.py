"""The commands of the damper models: ``models``, ``simulate``, ``kstar``, ``export``.

``register(subparsers)`` adds them to the ``dampfit`` program (:mod:`dampfit.cli.main`)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from dampfit.common.output import OutputExistsError, atomic_write
from dampfit.cli.util import (UserError, emit_json, parse_floats, parse_params, resolve_damper, say,
                      tool_version)


def read_drive(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Read a drive file: a CSV table with a time column and a displacement column.

    The units come from the headers as bench exports write them (``time_s``, ``t [ms]``,
    ``displacement_mm``, ``x [m]``, ``Weg in mm``; see :mod:`dampfit.models.units`); a
    displacement without a unit is metres, a time without one seconds.  A decimal comma and
    absolute date-times (seconds from the first sample) are recognised.

    Parameters
    ----------
    path : str
        The file.

    Returns
    -------
    tuple of ndarray
        ``(t, x)``: time [s] and displacement [m].

    Raises
    ------
    UserError
        Naming the file (and line): missing, not a CSV table, no time or displacement column, a
        column whose unit is of another quantity, a non-numeric value, fewer than two samples,
        or a time that does not increase.
    """
    import pandas as pd

    from dampfit.models import units as U

    p = Path(path)
    if not p.is_file():
        raise UserError(f"{path}: no such drive file")
    try:
        df = pd.read_csv(p, sep=None, engine="python", comment="#")
        # a decimal comma (German and French exports: ';' between the cells)
        text = [c for c in df.columns if not pd.api.types.is_numeric_dtype(df[c])]
        if len(df) and any(df[c].iloc[:20].astype(str).str.fullmatch(
                r"\s*[-+]?\d+,\d*\s*").all() for c in text):
            df = pd.read_csv(p, sep=None, engine="python", comment="#", decimal=",")
    except Exception as exc:  # pandas raises many types for unreadable text
        raise UserError(f"{path}: cannot be read as a CSV table ({exc})") from None
    # per channel, the first column of its name whose unit is of the channel's quantity (a
    # rig that logs "Displacement (V)" beside "Displacement (mm)" means the second)
    cands: dict[str, list[tuple[str, str | None]]] = {"time": [], "displacement": []}
    for col in df.columns:
        name, unit = U.parse_header(col)
        ch = U.channel_of(name)
        if ch in cands:
            cands[ch].append((col, unit))
    if not cands["time"] or not cands["displacement"]:
        raise UserError(f"{path}: needs a time column and a displacement column; found "
                        f"{list(df.columns)}")
    out = {}
    for ch, cols in cands.items():
        want = U.QUANTITY_OF_CHANNEL[ch]
        ok = [(c, u) for c, u in cols if u is None or U.unit_quantity(u) == want]
        if not ok:
            col, unit = cols[0]
            raise UserError(f"{path}: column {col!r} has the unit {unit!r}, not a {want}")
        col, unit = ok[0]
        out[ch] = (col, unit or ("s" if ch == "time" else "m"))
    t = pd.to_numeric(df[out["time"][0]], errors="coerce").to_numpy(float)
    col = df[out["time"][0]].astype(str)
    if len(t) and not np.isfinite(t).any() and col.str.contains(r"\d[-:/]\d").all():
        # absolute date-times: seconds from the first sample
        stamp = pd.to_datetime(col, errors="coerce", format="mixed")
        if stamp.notna().all():
            t = (stamp - stamp.iloc[0]).dt.total_seconds().to_numpy(float)
            out["time"] = (out["time"][0], "s")
    x = pd.to_numeric(df[out["displacement"][0]], errors="coerce").to_numpy(float)
    _check_rows(path, t, x, "non-numeric time or displacement",
                "a drive needs at least two samples")
    return U.to_si(t, out["time"][1]), U.to_si(x, out["displacement"][1])


def _check_rows(path: str, t: np.ndarray, v: np.ndarray, bad: str, too_few: str,
                hint: str = "") -> None:
    """One line naming the file and line for a table's time and value columns: a
    non-numeric or non-finite row (``bad``), fewer than two rows (``too_few``), a time that
    does not increase (with ``hint``)."""
    wrong = ~(np.isfinite(t) & np.isfinite(v))
    if wrong.any():
        raise UserError(f"{path}, line {int(np.argmax(wrong)) + 2}: {bad}")
    if len(t) < 2:
        raise UserError(f"{path}: {len(t)} data row(s); {too_few}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise UserError(f"{path}, line {int(np.argmax(dt <= 0)) + 3}: time does not increase"
                        + hint)


# the units a command or signal file's value column may carry: unit -> factor to SI
SERIES_UNITS = {
    "force": {"n": 1.0, "kn": 1e3},
    "curvature": {"1/m": 1.0, "1_per_m": 1.0, "1/km": 1e-3, "1_per_km": 1e-3},
    "yaw_angle": {"rad": 1.0, "mrad": 1e-3, "deg": np.pi / 180.0},
}


def _value_unit(header: str) -> tuple[str, str | None]:
    """(name, unit) of a value column's header: ``force [kN]``, ``force (N)``, ``force_kn``,
    ``curvature_1_per_m``, ``yaw_angle_mrad`` (the unit lower case; None when none is
    written)."""
    import re

    h = str(header).strip().strip('"').strip()
    m = re.match(r"^(?P<n>.*?)\s*[\[(](?P<u>[^\])]+)[\])]\s*$", h)
    if m:
        return m.group("n"), m.group("u").strip().lower()
    low = h.lower()
    for units in SERIES_UNITS.values():
        for u in sorted(units, key=len, reverse=True):
            if low.endswith("_" + u):
                return h[:-len(u) - 1], u
    return h, None


def read_series(path: str, quantity: str) -> tuple[np.ndarray, np.ndarray]:
    """Read a force command or a measured signal: a CSV table, a time column (``time_s``,
    ``t [ms]``) and one value column of ``quantity`` ("force": N or kN, e.g.
    ``force_command_n``; "curvature": 1/m or 1/km; "yaw_angle": rad, mrad or deg) whose unit
    the header gives (SI when it gives none).

    Parameters
    ----------
    path : str
        The file.
    quantity : str
        ``"force"``, ``"curvature"`` or ``"yaw_angle"``.

    Returns
    -------
    tuple of ndarray
        ``(t, value)``: time [s] and the value (SI).

    Raises
    ------
    UserError
        One line naming the file (and line): missing, not a CSV table, no time or no value
        column, a unit of another quantity, a non-numeric or non-finite value, fewer than two
        rows, a time that does not increase.
    """
    import pandas as pd

    from dampfit.models import units as U

    what = "force command" if quantity == "force" else quantity.replace("_", " ")
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{path}: no such {what} file")
    try:
        df = pd.read_csv(p, sep=None, engine="python", comment="#")
    except Exception as exc:  # pandas raises many types for unreadable text
        raise UserError(f"{path}: cannot be read as a CSV table ({exc})") from None
    tcol = next((c for c in df.columns if U.channel_of(U.parse_header(c)[0]) == "time"), None)
    others = [c for c in df.columns if c != tcol]
    if tcol is None or not others:
        raise UserError(f"{path}: a {what} file needs a time column and a {what} column "
                        f"(e.g. time_s,{'force_command_n' if quantity == 'force' else quantity}"
                        f"); found {list(df.columns)}")
    _tname, tunit = U.parse_header(tcol)
    if tunit is not None and U.unit_quantity(tunit) != "time":
        raise UserError(f"{path}: column {tcol!r} has the unit {tunit!r}, not a time")
    vcol = others[0]
    _n, vunit = _value_unit(vcol)
    units = SERIES_UNITS[quantity]
    if vunit is not None and vunit not in units:
        raise UserError(f"{path}: column {vcol!r} has the unit {vunit!r}; a {what} is in "
                        f"{' or '.join(units)}")
    t = pd.to_numeric(df[tcol], errors="coerce").to_numpy(float)
    v = pd.to_numeric(df[vcol], errors="coerce").to_numpy(float)
    _check_rows(path, t, v, f"non-numeric or non-finite time or {what}",
                f"a {what} needs at least two", " (a step is two rows at close times)")
    return U.to_si(t, tunit or "s"), v * units[vunit or next(iter(units))]


def _on_grid(path: str, ts: np.ndarray, vs: np.ndarray, t: np.ndarray, what: str):
    """The series (ts, vs) interpolated linearly at the simulation's times t; a UserError when
    it does not cover them."""
    tol = 1e-9 * max(1.0, abs(t[-1]))
    if ts[0] > t[0] + tol or ts[-1] < t[-1] - tol:
        raise UserError(f"{path}: the {what} covers {ts[0]:.6g} .. {ts[-1]:.6g} s, the "
                        f"simulation runs {t[0]:.6g} .. {t[-1]:.6g} s")
    return np.interp(t, ts, vs)


def force_command(args, card, model, params, t, x, notes) -> tuple[np.ndarray | None, dict]:
    """The force command [N] at the samples for ``simulate`` of a model with an actuator:
    ``--command FILE``, else the card's ``actuator_law`` on ``--signal FILE`` or on the
    damper's own stroke, else 0 (the passive damper); with what it was, for the JSON.

    Parameters
    ----------
    args : argparse.Namespace
        ``command_file``, ``signal_file``.
    card : Card or None
        The card simulated (its ``actuator_law``), None for a model name.
    model : DamperModel or str
        The model.
    params : dict
        Its parameter values (SI; ``f_max`` for a law).
    t, x : ndarray
        The simulation's times [s] and strokes [m].
    notes : list of str
        Appended to: where the command came from.

    Returns
    -------
    tuple
        The command [N] per sample (None without an actuator) and its JSON record.

    Raises
    ------
    UserError
        A command or signal for a model without an actuator, both given, a law that cannot
        measure its signal, a file that cannot be read or does not cover the run.
    """
    from dampfit import models

    m = models.get_model(model)
    law = card.command_law() if card is not None else None
    if not m.has("actuator"):
        for opt in ("command", "signal"):
            if getattr(args, f"{opt}_file"):
                raise UserError(f"--{opt}: {m.name} has no actuator (e.g. active_yaw or "
                                "MODEL+actuator)")
        return None, {}
    if args.command_file and args.signal_file:
        raise UserError("--command and --signal: give the force command or the signal its "
                        "law is evaluated on, not both")
    if args.command_file:
        tc, fc = read_series(args.command_file, "force")
        notes.append(f"actuator force command from {args.command_file}")
        return _on_grid(args.command_file, tc, fc, t, "force command"), {
            "source": "file", "file": str(args.command_file)}
    f_max = float(params["f_max"]) if "f_max" in params else m.params["f_max"].value
    if law is None:
        if args.signal_file:
            raise UserError(f"--signal {args.signal_file}: the card has no actuator_law to "
                            "evaluate it with (give --command FILE)")
        notes.append("no force command (--command FILE): the actuator stays unloaded, the "
                     "force is the passive damper's")
        return np.zeros_like(t), {"source": "none"}
    if args.signal_file:
        ts, sv = read_series(args.signal_file, law.signal)
        s = _on_grid(args.signal_file, ts, sv, t, law.signal.replace("_", " "))
        src = {"source": "law", "signal_file": str(args.signal_file)}
    else:
        try:
            s = law.signal_from_stroke(x)
        except models.ModelError as exc:
            raise UserError(f"{exc}: --signal FILE or --command FILE") from None
        src = {"source": "law", "signal": "the damper's stroke"}
    notes.append(f"actuator force command from the card's {law.kind} law on the "
                 f"{law.signal.replace('_', ' ')} ({src.get('signal_file', 'the stroke')})")
    return law.command(s, f_max), {**src, "law": law.to_dict()}


# ---------------------------------------------------------------------------------------------
def cmd_models(args) -> int:
    """``dampfit models``: list the models and elements, or describe one model.

    Without a name prints every model and element with its parameters [units]; with one prints
    its description, or writes its parameters as JSON to ``--json``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``name``, ``json``, ``force``).

    Returns
    -------
    int
        Exit code 0; an unknown model raises a user error (exit 2).
    """
    from dampfit import models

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
    """``dampfit simulate``: the force of a model or card for a displacement history.

    The history is a drive file (``--drive``, referred to ``--mid`` mm when given) or a sine
    (``--sine AMPLITUDE_MM,FREQUENCY_HZ[,CYCLES]`` at ``--rate`` Hz).  Writes the CSV ``--out``
    (time [s], displacement [m], force [N], with ``--states`` the internal states) and
    ``OUT.json`` beside it (tool, model, parameters, notes); prints the notes (warnings on
    stderr) and the force range [N].

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0; bad input or an existing output without ``--force`` raises a user error
        (exit 2).
    """
    from dampfit import models

    d = resolve_damper(args.model, parse_params(args.param),
                       with_measurement=args.with_measurement, control=args.control)
    model, params, card = d.model, d.values, d.card
    notes = []
    if args.control is not None:
        law = card.control_law()
        from dampfit.models.control import parse_input

        uval = parse_input(args.control)[0]
        notes.append(f"parameters at the operating point {args.control} of the card's "
                     f"{law.quantity} law")
        if law.outside(uval):
            how = ", ".join(sorted({"tables held at their end values" if q.kind == "table" else
                                    "polynomials extrapolated" for q in law.laws.values()}))
            notes.append(f"warning: {args.control} lies outside the {law.quantity}s the card "
                         f"was identified over ({law.range[0]:.4g}..{law.range[1]:.4g} "
                         f"{law.unit}): {how}")
    if args.drive:
        t, x = read_drive(args.drive)
        if args.mid is not None:
            x = x - args.mid * 1e-3
            notes.append(f"displacement referred to the mid position {args.mid:g} mm")
        else:
            # the model's x is referred to mid-stroke: a gas spring or a position by-pass
            # acts on it, and a raw rig position would put them elsewhere
            mid, half = 0.5 * (x.max() + x.min()), 0.5 * (x.max() - x.min())
            m = models.get_model(model)
            if abs(mid) > 0.2 * max(half, 1e-9) and (m.has("gas_spring")
                                                     or m.has("position_bypass")
                                                     or m.has("actuator")):
                notes.append(f"warning: the drive is centred on {mid * 1e3:.4g} mm; "
                             f"{m.name} acts on the displacement from mid-stroke (its gas "
                             "spring, its position by-pass, its actuator's stroke limit): "
                             "give --mid MM if that is not it")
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
    if card is not None and card.validity:
        from dampfit.models.validity import outside, run_conditions

        notes += [f"warning: {m}" for m in outside(card.validity, run_conditions(t, x))]
    cmd, cmd_meta = force_command(args, card, model, params, t, x, notes)
    res = models.simulate(model, params, t, x, states=True, command=cmd)
    cols = {"time_s": t, "displacement_m": x, "force_n": res.force}
    if res.actuator_force is not None:
        cols.update({"force_command_n": cmd, "actuator_force_n": res.actuator_force})
    if args.states:
        cols.update({"piston_displacement_m": res.piston_displacement,
                     "piston_velocity_m_per_s": res.piston_velocity,
                     "fsd_opening": res.fsd_opening, "position_opening": res.position_opening,
                     "temperature_k": res.temperature})
    header = ",".join(cols)
    body = np.column_stack(list(cols.values()))
    meta = {"tool": f"dampfit {tool_version()}", "command": "simulate",
            "model": models.get_model(model).name, "params": params,
            "samples": len(t), "columns": list(cols), "notes": notes}
    if cmd_meta:
        meta["force_command"] = cmd_meta
    side = Path(str(args.out) + ".json")
    if side.exists() and not args.force:
        raise OutputExistsError(f"{side}: exists already; use --force to overwrite it")
    # the table reads with pandas.read_csv(path) and no options: the metadata goes beside it
    lines = ([f"# dampfit {tool_version()} simulate {models.get_model(model).name} "
              f"{json.dumps(params)}"] if args.comment else []) + [header]
    lines += [",".join(f"{v:.9g}" for v in row) for row in body]
    atomic_write(args.out, "\n".join(lines) + "\n", force=args.force)
    atomic_write(side, json.dumps(meta, indent=2) + "\n", force=True)
    for n in notes:
        print(n, file=sys.stderr if n.startswith("warning") else sys.stdout)
    print(f"wrote {args.out}: {len(t)} samples, force {res.force.min():.1f} .. "
          f"{res.force.max():.1f} N")
    return 0


def cmd_kstar(args) -> int:
    """``dampfit kstar``: equivalent stiffness and damping of a model or card against frequency.

    Prints, per frequency of ``--freq`` [Hz] at ``--amplitude`` [mm], the first-harmonic K_e
    [MN/m], C_e [kN s/m], loss angle [deg] and energy per cycle [J] (with the closed form when
    the model has one), on stderr when the JSON goes to stdout; writes ``--json``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0; a frequency or amplitude that is not positive raises a user error (exit 2).
    """
    if getattr(args, "grid", False):
        return _kstar_grid(args)
    fr = parse_floats(args.freq, "--freq")
    if any(f <= 0 for f in fr):
        raise UserError("--freq: frequencies must be positive")
    amp = args.amplitude * 1e-3
    if not amp > 0:
        raise UserError("--amplitude must be positive")
    d = resolve_damper(args.model, parse_params(args.param))
    model, params = d.model, d.values
    from dampfit.models.frequency import kstar_table

    table = kstar_table(model, params, fr, amp,
                        card=None if d.card is None else str(args.model))
    what = model.name if d.card is None else f"{args.model} ({model.name})"
    # the table on stdout, unless the JSON goes there
    print(table.report(what), file=sys.stderr if args.json == "-" else sys.stdout)
    emit_json(table.to_dict(), args.json, args.force)
    return 0


def _kstar_grid(args) -> int:
    """``dampfit kstar CARD --grid``: the card's measured complex stiffness per test beside
    the model's, as a table, JSON and (``--plot``) a picture over the grid."""
    d = resolve_damper(args.model, parse_params(args.param))
    grid = None if d.card is None else d.card.kstar_grid
    if not grid:
        raise UserError(f"{args.model}: --grid needs a card with a kstar_grid (a card that "
                        "dampfit fit or diagnose wrote from measured tests)")
    out = sys.stderr if args.json == "-" else sys.stdout
    print(f"{args.model}: complex stiffness of the measured loops against the model's "
          f"({len(grid)} tests)", file=out)
    head = ["K' meas", "K' model", "K'' meas", "K'' model"]
    print(f"{'test':<24} {'A [mm]':>7} {'f [Hz]':>7} " + " ".join(f"{h:>10}" for h in head)
          + "  [MN/m]", file=out)
    for r in sorted(grid, key=lambda r: (r["amplitude_mm"], r["frequency_hz"])):
        ms, ml = r.get("model_storage_n_per_m"), r.get("model_loss_n_per_m")
        print(f"{r['test'][:24]:<24} {r['amplitude_mm']:7.3g} {r['frequency_hz']:7.3g} "
              f"{r['storage_n_per_m'] / 1e6:10.4f} "
              f"{'-' if ms is None else f'{ms / 1e6:10.4f}':>10} "
              f"{r['loss_n_per_m'] / 1e6:10.4f} "
              f"{'-' if ml is None else f'{ml / 1e6:10.4f}':>10}", file=out)
    if args.plot:
        from dampfit.models.plots import kstar_grid_plot

        kstar_grid_plot(grid, args.plot, title=str(args.model), force=args.force)
        print(f"wrote {args.plot}", file=out)
    emit_json({"card": str(args.model), "model": d.model.name, "kstar_grid": grid}, args.json,
              args.force)
    return 0


def cmd_export(args) -> int:
    """``dampfit export``: write a damper card for a simulator.

    The format is ``--format`` or the suffix of ``--out`` (dpr, fmu, subvar, modelica, csv,
    json); prints what was written.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``card``, ``format``, ``out``, ``force``).

    Returns
    -------
    int
        Exit code 0; a card that cannot be read, a format that cannot be told or an existing
        output without ``--force`` raises a user error (exit 2).
    """
    from dampfit.models.card import load_card
    from dampfit.models.exporters import EXPORTERS, export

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
             "fmu": "FMI 2.0 co-simulation, linux64; input x [m], output F [N]"
                    + (", input force_command [N]" if card.build()[0].has("actuator") else ""),
             "subvar": "Simpack subvars for a series spring-damper + F-v input function",
             "modelica": "the card's whole model: series spring, law table, friction, play, gas, valves",
             "csv": "fv.csv and kstar.csv", "json": "damper card"}
    say(args, f"wrote {fmt} {path} ({notes.get(fmt, '')})")
    return 0


def _law_from_flag(text: str):
    """``--law kind=switched,signal=curvature,dead_band=0.0017[,gain=..,lever_arm_m=..,
    half_bogie_distance_m=..]`` as an :class:`~dampfit.models.actuator.ActuatorLaw`."""
    from dampfit.models.actuator import ActuatorLaw
    from dampfit.models.params import ModelError

    fields = {}
    for item in text.split(","):
        if "=" not in item:
            raise UserError(f"--law {item!r}: expected KEY=VALUE, e.g. kind=switched,"
                            "signal=curvature,dead_band=0.0017")
        k, v = (p.strip() for p in item.split("=", 1))
        if k in ("kind", "signal", "note"):
            fields[k] = v
        elif k in ("dead_band", "gain", "lever_arm_m", "half_bogie_distance_m"):
            try:
                fields[k] = float(v)
            except ValueError:
                raise UserError(f"--law {k}={v!r}: not a number") from None
        else:
            raise UserError(f"--law: unknown key {k!r} (kind, signal, dead_band, gain, "
                            "lever_arm_m, half_bogie_distance_m, note)")
    missing = [k for k in ("kind", "signal") if k not in fields]
    if missing:
        raise UserError(f"--law: give {' and '.join(missing)} (kind=switched|proportional, "
                        "signal=curvature|yaw_angle)")
    try:
        return ActuatorLaw(**fields)
    except ModelError as exc:
        raise UserError(f"--law: {exc}") from None


def cmd_card(args) -> int:
    """``dampfit card``: a damper card from a model's values or from another card, with
    parameters changed and, with ``--actuator``, an actuator added (an active yaw damper from
    a fitted passive card: seed 004's ADD), its command law from ``--law``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``source``, ``param``, ``actuator``, ``law``, ``out``,
        ``force``).

    Returns
    -------
    int
        Exit code 0; a model or card that cannot be read, a bad parameter or law, or an
        existing output without ``--force`` raises a user error (exit 2).
    """
    from dampfit.models.card import Card
    from dampfit.models.params import ModelError

    changed = parse_params(args.param)
    d = resolve_damper(args.source, changed)
    model = d.model
    if args.actuator and not model.has("actuator"):
        model = model.extend("actuator")  # the card's own elements kept (a table law's points)
    values = {k: v for k, v in d.values.items() if k in model.params}
    law = None if args.law is None else _law_from_flag(args.law)
    if law is None and d.card is not None and model.has("actuator"):
        law = d.card.actuator_law
    if law is not None and not model.has("actuator"):
        raise UserError(f"--law: model {model.name!r} has no actuator (add --actuator)")
    unknown = sorted(set(changed) - {p.name for p in model.params})
    if unknown:
        raise UserError(f"--param {', '.join(unknown)}: not a parameter of {model.name!r} "
                        f"({', '.join(p.name for p in model.params)})")
    src = d.card
    stderr, meas, prov, corr = {}, None, {}, None
    if src is not None:
        # what the fit measured stays with the values it measured; changed ones lose it
        stderr = {k: r.get("stderr") for k, r in src.params.items() if k not in changed}
        meas = src.measurement
        prov = dict(src.provenance)
        corr = {k: v for k, v in (src.correlation or {}).items()
                if not set(k.split(",")) & set(changed)}
    prov["edited"] = {"by": "dampfit card", "from": str(args.source),
                      "changed": {k: v for k, v in changed.items()},
                      "actuator_added": bool(args.actuator and not d.model.has("actuator"))}
    prov.pop("created", None)
    try:
        card = Card.from_values(model, values, stderr=stderr, measurement=meas, provenance=prov,
                                correlation=corr, actuator_law=law,
                                control=None if src is None else src.control)
    except ModelError as exc:
        raise UserError(f"{args.source}: {exc}") from None
    path = card.save(args.out, force=args.force)
    say(args, f"wrote card {path} (model {card.model}"
        + (f", actuator law {law.kind} on the {law.signal}" if law is not None else "")
        + (f"; changed {', '.join(sorted(changed))}" if changed else "") + ")")
    return 0


# ---------------------------------------------------------------------------------------------
def register(sub) -> None:
    """Add ``models``, ``simulate``, ``export``, ``card`` and ``kstar`` to the ``dampfit``
    subparsers ``sub``."""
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
    p.add_argument("--control", metavar="VALUE",
                   help="operating point of a card whose parameters follow a control input "
                        "(MR damper current), e.g. 1.2A or 0.87V")
    p.add_argument("--drive", metavar="FILE", help="CSV with a time and a displacement column, "
                   "units in the header (time_s, displacement_mm, x [m]...)")
    p.add_argument("--mid", type=float, metavar="MM",
                   help="with --drive: the mid-stroke position of the drive's displacement "
                        "(subtracted; the model's x is referred to mid-stroke)")
    p.add_argument("--sine", metavar="A_MM,F_HZ[,CYCLES]", help="sinusoidal drive instead")
    p.add_argument("--command", metavar="FILE", dest="command_file",
                   help="a model with an actuator (active_yaw): CSV of its force command, a "
                        "time and a force column (time_s,force_command_n or [kN]), linear "
                        "between rows, covering the drive's time")
    p.add_argument("--signal", metavar="FILE", dest="signal_file",
                   help="a card with an actuator_law: CSV of the signal it is evaluated on "
                        "(time_s,curvature_1_per_m or time_s,yaw_angle_rad; default: the "
                        "damper's own stroke through the law's lever arm)")
    p.add_argument("--rate", type=float, default=1000.0, help="sample rate for --sine [Hz]")
    p.add_argument("--states", action="store_true", help="also write internal states")
    p.add_argument("--comment", action="store_true",
                   help="start the CSV with a '# dampfit ...' line (the metadata is always in "
                        "OUT.json beside it; without this the CSV reads with pandas.read_csv "
                        "and no options)")
    p.add_argument("--out", required=True, help="output CSV")
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    p.set_defaults(func=cmd_simulate)

    from dampfit.models.exporters import EXPORTERS

    p = sub.add_parser("export", help="export a damper card for a simulator",
                       description="Formats: " + "; ".join(f"{e.name}: {e.doc}"
                                                          for e in EXPORTERS.values()))
    p.add_argument("card", help="damper card (.json, from fit --card or diagnose --card)")
    p.add_argument("--format", choices=list(EXPORTERS),
                   help="output format (default: from the suffix of --out)")
    p.add_argument("--out", required=True, help="output file (a folder for csv)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("card", help="a card from a model or a card: parameters changed, an "
                       "actuator added (an active yaw damper)")
    p.add_argument("source", help="model name (maxwell, active_yaw) or a damper card .json")
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="SI parameter value (overrides the card's; the actuator's f_max [N], "
                        "tau_act [s], stroke_limit [m])")
    p.add_argument("--actuator", action="store_true",
                   help="add an actuator (MODEL+actuator): the card becomes an active damper")
    p.add_argument("--law", metavar="KEY=VALUE,...",
                   help="its command law: kind=switched|proportional, signal=curvature|"
                        "yaw_angle, dead_band (signal's unit), gain (proportional), "
                        "lever_arm_m, half_bogie_distance_m")
    p.add_argument("--out", required=True, help="output card (.json)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    p.set_defaults(func=cmd_card)

    p = sub.add_parser("kstar", help="equivalent stiffness and damping vs frequency")
    p.add_argument("model", help="model name (ifsd, maxwell+friction) or a damper card .json")
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="SI parameter value (overrides the card's)")
    p.add_argument("--freq", default="0.5,1,2,4,6,10,20", help="frequencies [Hz]")
    p.add_argument("--amplitude", type=float, default=1.0, help="amplitude [mm] (default 1)")
    p.add_argument("--grid", action="store_true",
                   help="the card's measured complex stiffness per test (kstar_grid) beside "
                        "the model's")
    p.add_argument("--plot", metavar="FILE.png", help="with --grid: measured against modelled")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_kstar)
