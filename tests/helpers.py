"""Shared test helpers."""
import contextlib
import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REAL_DATA = ROOT.parent / "shared" / "real-data"


def sine(amplitude, frequency, cycles=6, rate=None, points_per_cycle=400):
    """Sampled sine drive: t [s], x [m]."""
    if rate is None:
        rate = points_per_cycle * frequency
    n = int(round(cycles * rate / frequency))
    t = np.arange(n + 1) / rate
    return t, amplitude * np.sin(2 * np.pi * frequency * t)


def nrmse(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))


@dataclass
class Result:
    """What a run of the program gave: as ``subprocess.CompletedProcess`` names it."""
    returncode: int
    stdout: str
    stderr: str


def run_cli(args, cwd=None) -> Result:
    """``dampfit ARGS`` in this process: :func:`dampfit.cli.main.main` with stdout and stderr
    captured (1-2 s less per command than ``python -m dampfit``: no new interpreter, nothing
    imported again).  argparse's own exits (``--help``, ``--version``, a usage error) are
    returned as their exit code, as the process would end.  An exception that is not a user
    error is not caught: it propagates and fails the test with its traceback (where a
    subprocess would print it and exit 1), so a test that asserts "no traceback" is as strict
    here.  Keep a subprocess where the process is the point: the installed entry point,
    ``--debug``, signals, Dask workers, ``python -m dampfit``, the README's commands.
    ``cwd``: the working directory for the run (relative paths in ARGS), restored after."""
    from dampfit.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    here = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(a) for a in args])
            except SystemExit as exc:  # argparse: 0 after --help/--version, 2 on a usage error
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
                if not isinstance(exc.code, (int, type(None))):
                    print(exc.code, file=err)  # sys.exit("message"): printed, exit 1
    finally:
        os.chdir(here)
    return Result(int(code), out.getvalue(), err.getvalue())
