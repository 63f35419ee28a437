"""The ``dampfit`` command: a thin layer over the library.

Exit codes: 0 ok, 1 ran but found problems, 2 bad input (a clear message, no traceback;
``--debug`` shows the traceback).
"""
from __future__ import annotations

import argparse
import json
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

import models
from models import frequency as freq
from models._io import OutputExistsError, atomic_write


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
    text = json.dumps(obj, indent=2, default=float) + "\n"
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
    res = models.simulate(args.model, params, t, x, states=True)
    cols = {"time_s": t, "displacement_m": x, "force_n": res.force}
    if args.states:
        cols.update({"piston_displacement_m": res.piston_displacement,
                     "piston_velocity_m_per_s": res.piston_velocity,
                     "fsd_opening": res.fsd_opening, "position_opening": res.position_opening,
                     "temperature_k": res.temperature})
    header = ",".join(cols)
    body = np.column_stack(list(cols.values()))
    lines = [f"# dampfit {tool_version()} simulate {args.model} {json.dumps(params)}", header]
    lines += [",".join(f"{v:.9g}" for v in row) for row in body]
    atomic_write(args.out, "\n".join(lines) + "\n", force=args.force)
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

    return run_demo(Path(args.out), force=args.force)


# ---------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="dampfit",
        description="Damper characterisation: plan bench tests, ingest logs, identify and "
                    "diagnose damper models, export damper cards.")
    ap.add_argument("--version", action="version", version=f"dampfit {tool_version()}")
    ap.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("demo", help="run the main job on shipped data")
    p.add_argument("--out", default="dampfit-demo", help="output folder (default dampfit-demo)")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("models", help="list models and elements, or describe one model")
    p.add_argument("name", nargs="?", help="model, e.g. maxwell or maxwell+friction")
    p.add_argument("--json", metavar="FILE|-", help="machine-readable description")
    p.add_argument("--force", action="store_true", help="overwrite an existing JSON file")
    p.set_defaults(func=cmd_models)

    p = sub.add_parser("simulate", help="force of a model for a displacement history")
    p.add_argument("model", help="model name, e.g. ifsd or maxwell+friction")
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help="SI parameter value")
    p.add_argument("--drive", metavar="FILE", help="CSV with time [s] and displacement [m|mm]")
    p.add_argument("--sine", metavar="A_MM,F_HZ[,CYCLES]", help="sinusoidal drive instead")
    p.add_argument("--rate", type=float, default=1000.0, help="sample rate for --sine [Hz]")
    p.add_argument("--states", action="store_true", help="also write internal states")
    p.add_argument("--out", required=True, help="output CSV")
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("kstar", help="equivalent stiffness and damping vs frequency")
    p.add_argument("model")
    p.add_argument("--param", action="append", metavar="NAME=VALUE")
    p.add_argument("--freq", default="0.5,1,2,4,6,10,20", help="frequencies [Hz]")
    p.add_argument("--amplitude", type=float, default=1.0, help="amplitude [mm] (default 1)")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_kstar)
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if not getattr(args, "func", None):
        ap.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (UserError, models.ModelError, OutputExistsError, FileNotFoundError,
            PermissionError, IsADirectoryError) as exc:
        if args.debug:
            raise
        print(f"dampfit {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
