"""The ``dampfit`` command: a thin shell that gathers the commands of each package.

``bench`` owns plan, bench and ingest (:mod:`bench.cli`), ``models`` owns models, simulate,
kstar and export (:mod:`models.cli`), ``fitting`` owns fit, fit-table, diagnose and demo
(:mod:`fitting.commands`); each adds its subcommands with ``register(subparsers)``.

Exit codes: 0 ok, 1 ran but found problems, 2 bad input (a clear message, no traceback;
``--debug`` shows the traceback).
"""
from __future__ import annotations

import argparse
import gc
import sys

from bench import cli as bench_cli
from bench.plan import PlanError
from bench.record import IngestError
from models import cli as models_cli
from models._io import OutputExistsError
from models.cliutil import UserError, tool_version
from models.params import ModelError

from . import commands as fitting_cli

# the packages whose commands make up the command line, in the order of `dampfit --help`
PACKAGES = (fitting_cli, bench_cli, models_cli)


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
    for pkg in PACKAGES:
        pkg.register(sub)
    return ap


def _user_errors() -> tuple:
    """The exceptions that mean bad input (exit 2, one line, no traceback).  The fitting
    modules' own are taken from the modules already loaded: an error can only come from a
    module that ran, and nothing heavy is imported just to name its error class."""
    errs = [UserError, ModelError, PlanError, IngestError, OutputExistsError,
            OSError]  # OSError: missing, unwritable, disk full...
    for mod, name in (("fitting.identify", "FitError"), ("fitting.diagnose", "DiagnosisError"),
                      ("fitting.batch", "BatchError")):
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


def run() -> None:
    """The console entry point: :func:`main`, then the process ends.  Everything the command
    made is moved out of the garbage collector's reach first (``gc.freeze``): the collection
    the interpreter runs on the way out would only walk the objects of every module loaded
    (0.15 s of a 2 s ``dampfit fit``, measured), to free memory the process is about to give
    back anyway.  Files, atexit handlers and threads end as usual."""
    code = main()
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
