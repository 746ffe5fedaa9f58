"""``shoulder-pin bench``: time the batched pipeline against the per-frame reference."""

from __future__ import annotations

import argparse

from shoulder_pin.cli.options import int_at_least


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``bench`` subcommand."""
    p = sub.add_parser("bench", help="benchmark the batched pipeline against the per-frame loop")
    p.add_argument("--frames", type=int_at_least(2), default=20_000, help="frames (default: 20000)")
    p.add_argument(
        "--naive-frames",
        type=int_at_least(1),
        default=None,
        help="frames for the naive loop (default: all)",
    )
    p.add_argument("--solver", default="auto", choices=("auto", "piqp"))
    p.add_argument(
        "--no-muscle-count",
        action="store_true",
        help="skip the line timing 12 muscles (two heads each) against the six",
    )
    p.add_argument(
        "--so-frames",
        type=int_at_least(0),
        default=200,
        help="frames of OpenSim's static optimization, if the opensim extra is installed"
        " (default: 200; 0 skips it)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Time the batched pipeline against the per-frame reference; print the report."""
    from shoulder_pin.bench.benchmark import run_benchmark

    for line in run_benchmark(
        args.frames,
        naive_frames=args.naive_frames,
        solver=args.solver,
        muscle_count=not args.no_muscle_count,
        so_frames=args.so_frames,
    ):
        print(line)
    return 0
