"""Benchmark: the batched pipeline against the per-frame reference (shoulder_pin.bench.benchmark).

Run: ``python benchmarks/bench_pipeline.py [--frames 20000] [--naive-frames N]
[--solver auto|piqp] [--no-muscle-count]``.
The last line printed is ``frames_per_s=<batched> ratio=<batched/naive>``.
"""

from __future__ import annotations

import argparse

from shoulder_pin.bench.benchmark import run_benchmark


def main() -> None:
    """Parse the options, run the benchmark, print its report."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=20_000)
    parser.add_argument("--naive-frames", type=int, default=None)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--solver", default="auto", choices=("auto", "piqp"))
    parser.add_argument("--no-muscle-count", action="store_true")
    args = parser.parse_args()
    for line in run_benchmark(
        args.frames,
        naive_frames=args.naive_frames,
        repeats=args.repeats,
        solver=args.solver,
        muscle_count=not args.no_muscle_count,
    ):
        print(line)


if __name__ == "__main__":
    main()
