"""The ``shoulder-pin`` command line (the only part of the package that prints).

Subcommands: ``reproduce`` (the paper's section 3), ``simulate`` (one movement, built-in or
recorded), ``moment-arms`` (Fig. 3), ``export-osim`` (the model for OpenSim), ``study``
(populations and sensitivity on Dask), ``bench``, ``view`` (Meshcat). Each lives in its own
module of this package with a ``register(subparsers)`` that adds its parser and sets ``func`` to
the function that runs it; adding a subcommand is a new module and one entry in
:data:`COMMANDS`.

Errors of shoulder_pin become a one-line message on stderr and exit code 2 (``--debug`` shows the
traceback); ``--strict`` makes infeasible frames exit with 3.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

from shoulder_pin import __version__
from shoulder_pin.allocator import keep_freed_memory
from shoulder_pin.cli import bench, export_osim, moment_arms, reproduce, simulate, study, view
from shoulder_pin.cli.messages import EXIT_ERROR, EXIT_STRICT_INFEASIBLE, redelivered_interrupts
from shoulder_pin.cli.warmup import ANALYSING, warm_kernels
from shoulder_pin.errors import InfeasibleRecruitmentError, ShoulderPinError

__all__ = [
    "COMMANDS",
    "EXIT_ERROR",
    "EXIT_STRICT_INFEASIBLE",
    "ShoulderPinError",
    "build_parser",
    "main",
]

COMMANDS = (reproduce, simulate, moment_arms, export_osim, study, bench, view)
"""The subcommand modules, in the order of ``--help``; each has ``register(subparsers)``."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``shoulder-pin``."""
    parser = argparse.ArgumentParser(
        prog="shoulder-pin",
        description="Shoulder model of Terrier et al. (2010): muscle forces and glenohumeral"
        " reaction by pseudo-inverse and null-space optimization (Pinocchio + PIQP).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.register(sub)
    for p in sub.choices.values():  # also accepted after the subcommand, e.g. `simulate X --debug`
        p.add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks"
        )
        p.add_argument(
            "-v",
            "--verbose",
            action="store_true",
            default=argparse.SUPPRESS,
            help="log progress details",
        )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``shoulder-pin``; returns the exit code."""
    keep_freed_memory()  # the command line owns its process (see shoulder_pin.allocator)
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        with redelivered_interrupts():  # a Ctrl-C caught in a callback still stops the run
            if args.command in ANALYSING:
                warm_kernels()  # says so on a terminal when numba compiles (the first run)
            return int(args.func(args))
    except InfeasibleRecruitmentError as exc:
        if args.debug:
            raise
        print(f"shoulder-pin: error: {exc}", file=sys.stderr)
        return EXIT_STRICT_INFEASIBLE
    except ShoulderPinError as exc:
        if args.debug:
            raise
        print(f"shoulder-pin: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("shoulder-pin: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
