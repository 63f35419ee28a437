"""The ``dampfit`` program: a thin shell that gathers the command groups.

Each module of :mod:`dampfit.cli` is one group and adds its subcommands with
``register(subparsers)``: :mod:`~dampfit.cli.fitting` (demo, fit, fit-table, diagnose),
:mod:`~dampfit.cli.acceptance` (accept, batch), :mod:`~dampfit.cli.bench` (plan, bench,
ingest), :mod:`~dampfit.cli.models` (models, simulate, export, kstar) and
:mod:`~dampfit.cli.vehicle` (vehicle).  :mod:`~dampfit.cli.util` holds what they share.

Exit codes: 0 ok, 1 ran but found problems, 2 bad input (a clear message, no traceback;
``--debug`` shows the traceback).
"""
from __future__ import annotations

import argparse
import gc
import sys

from dampfit.cli import acceptance as acceptance_cli
from dampfit.cli import bench as bench_cli
from dampfit.cli import fitting as fitting_cli
from dampfit.cli import models as models_cli
from dampfit.cli import vehicle as vehicle_cli
from dampfit.cli.util import tool_version
from dampfit.common.errors import InputError

# the packages whose commands make up the command line, in the order of `dampfit --help`
PACKAGES = (fitting_cli, acceptance_cli, bench_cli, models_cli, vehicle_cli)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``dampfit`` program, with every group's subcommands.

    Returns
    -------
    argparse.ArgumentParser
        ``--version``, ``--debug`` and the subcommands of :data:`PACKAGES`, each with its
        ``func``.
    """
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
    for pkg in PACKAGES:
        pkg.register(sub)
    return ap


def _user_errors() -> tuple:
    """The exceptions that mean bad input (exit 2, one line, no traceback): every subclass of
    :class:`dampfit.common.errors.InputError` (the user errors of every layer derive from it,
    so nothing heavy is imported here just to name an error class), and OSError (missing,
    unwritable, disk full)."""
    return (InputError, OSError)


def main(argv: list[str] | None = None) -> int:
    """Run the ``dampfit`` program on a command line.

    A user error (a subclass of :class:`~dampfit.common.errors.InputError`, an ``OSError``) is
    printed as ``dampfit COMMAND: error: MESSAGE`` on stderr without a traceback (``--debug``
    raises it); other exceptions propagate.  A broken pipe (output into ``head``) ends quietly.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code: the command's (0 done, 1 ran but found problems), 2 for a user error or no
        command given (the help is printed), 0 after a broken pipe.
    """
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


def run() -> None:
    """The console entry point: :func:`main`, then the process ends with its exit code.

    Everything the command made is moved out of the garbage collector's reach first
    (``gc.freeze``): the collection the interpreter runs on the way out would only walk the
    objects of every module loaded (0.15 s of a 2 s ``dampfit fit``, measured), to free memory
    the process is about to give back anyway.  Files, atexit handlers and threads end as usual.

    Raises
    ------
    SystemExit
        Always, with the code of :func:`main`.
    """
    code = main()
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
