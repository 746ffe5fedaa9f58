"""The ``shoulder-pin`` command line (the only module that prints).

Subcommands: ``moment-arms``, ``simulate``, ``reproduce``. Errors of shoulder_pin become a
one-line message on stderr and exit code 2 (``--debug`` shows the traceback).
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shoulder_pin.errors import ShoulderPinError
from shoulder_pin.parameters import ModelParameters, load_parameters, parse_override

EXIT_ERROR = 2
EXIT_STRICT_INFEASIBLE = 3


def _parameters(args: argparse.Namespace) -> ModelParameters:
    overrides = dict(parse_override(text) for text in args.set or [])
    return load_parameters(args.params, overrides)


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--params", type=Path, default=None, help="parameter file (TOML); default: packaged"
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a parameter by its file key, e.g. rhythm.scapular_ratio=0.5 (repeatable)",
    )
    p.add_argument("--force", action="store_true", help="overwrite existing output files")


def cmd_moment_arms(args: argparse.Namespace) -> int:
    """Write moment_arms.csv and moment_arms.png for a scapular-plane abduction sweep."""
    from shoulder_pin.moment_arms import ROWS, moment_arms
    from shoulder_pin.muscle_paths import muscle_paths
    from shoulder_pin.fileio import write_table_csv

    params = _parameters(args)
    if not 0 < args.step <= 90:
        raise ShoulderPinError(f"--step {args.step:g}: must be in (0, 90] degrees")
    elevation = np.arange(0.0, 180.0 + 1e-9, args.step)
    q = np.zeros((elevation.size, 3))
    q[:, 1] = -np.radians(elevation)
    W = moment_arms(muscle_paths(params, q)).W
    cols = {"elevation_deg": elevation}
    for r, row in enumerate(ROWS):
        for m, name in enumerate(params.muscle_names):
            cols[f"W_{row}_{name}_mm"] = 1e3 * W[:, r, m]
    out = Path(args.out)
    csv_path = out / "moment_arms.csv"
    write_table_csv(csv_path, cols, force=args.force)
    print(f"wrote {csv_path}")
    try:
        from shoulder_pin.plots import plot_moment_arms
    except ImportError:
        print("matplotlib is not installed: no figure (pip install 'shoulder-pin[plots]')")
        return 0
    png = out / "moment_arms.png"
    plot_moment_arms(elevation, W, params.muscle_names, png, force=args.force)
    print(f"wrote {png}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Time the batched pipeline against the per-frame reference; print the report."""
    from shoulder_pin.benchmark import run_benchmark

    if args.frames < 2:
        raise ShoulderPinError(f"--frames {args.frames}: must be >= 2")
    for line in run_benchmark(args.frames, naive_frames=args.naive_frames, solver=args.solver):
        print(line)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``shoulder-pin``."""
    parser = argparse.ArgumentParser(
        prog="shoulder-pin",
        description="Shoulder model of Terrier et al. (2010): muscle forces and glenohumeral"
        " reaction by pseudo-inverse and null-space optimization (Pinocchio + PIQP).",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser(
        "moment-arms",
        help="moment arms W over a scapular-plane abduction sweep (CSV + Fig. 3 style PNG)",
    )
    p.add_argument("--out", default=".", help="output directory (default: .)")
    p.add_argument("--step", type=float, default=1.0, help="elevation step [deg] (default: 1)")
    _add_common(p)
    p.set_defaults(func=cmd_moment_arms)

    p = sub.add_parser("bench", help="benchmark the batched pipeline against the per-frame loop")
    p.add_argument("--frames", type=int, default=20_000, help="frames (default: 20000)")
    p.add_argument("--naive-frames", type=int, default=None, help="frames for the naive loop")
    p.add_argument("--solver", default="piqp", choices=("piqp", "active-set"))
    p.set_defaults(func=cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``shoulder-pin``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args))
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
