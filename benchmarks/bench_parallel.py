"""A long recording on one core and on two: :func:`shoulder_pin.parallel.analyze_parallel`.

Run: ``python benchmarks/bench_parallel.py [--frames 400000] [--chunk-frames 50000]``.

Times the same motion (the slow abduction with conjunct rotation, ``--frames`` frames) through
``analyze_parallel`` with one worker (the chunks in this process) and with two worker processes
already started (a pool passed as ``executor``; their start-up is printed apart), each the best
of ``--repeats`` runs after a warm-up, and checks that both give the same forces. Twice: each
chunk's full ``Results`` sent back, and only its table (``keep=Results.columns``).
Prints the frame rates, the speed-up and the scaling efficiency speed-up / 2, and the machine's own
scaling from one process to two (the ceiling). On a shared machine the rates depend on the other
users' load (printed beside them). The last line is ``frames_per_s_1=X frames_per_s_2=Y
efficiency=Z table_efficiency=T machine_efficiency=M`` (X, Y, Z for the full ``Results``).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import os
import time

import numpy as np

from shoulder_pin.allocator import allocator_description, keep_freed_memory
from shoulder_pin.bench.machine import machine_scaling
from shoulder_pin.model.parameters import load_parameters
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.parallel import analyze_parallel
from shoulder_pin.results import Results

KEEPS = {"full Results": None, "table only": Results.columns}
"""What each chunk sends back, timed in turn."""


def forces(part) -> np.ndarray:
    """A chunk's muscle forces, shape (n, m) [N], from its Results or its table."""
    if isinstance(part, Results):
        return part.F
    return np.column_stack([v for k, v in part.items() if k.startswith("F_") and k.endswith("_N")])


def timed(motion, params, workers: int, chunk_frames: int, repeats: int, pool, keep):
    """The best wall time of ``repeats`` runs, and the forces of the last one."""
    best, F = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        F = [
            forces(part)
            for part in analyze_parallel(
                motion, params, workers=workers, chunk_frames=chunk_frames, executor=pool, keep=keep
            )
        ]
        best = min(best, time.perf_counter() - t0)
    return best, np.concatenate(F)


def main() -> None:
    """Parse the options, time one and two workers, print the lines."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=400_000)
    ap.add_argument("--chunk-frames", type=int, default=50_000)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    keep_freed_memory()  # as the command line does, here and in the workers
    params = load_parameters()
    motion = builtin_motion("slow-abduction-rotation", args.frames)
    warm = builtin_motion("slow-abduction-rotation", 2 * 2000)
    list(analyze_parallel(warm, params, workers=1, chunk_frames=2000))
    print(
        f"analyze_parallel: slow-abduction-rotation, {args.frames} frames, chunks of"
        f" {args.chunk_frames}; {os.cpu_count()} cores; allocator: {allocator_description()}"
    )
    ctx = multiprocessing.get_context("spawn")
    t0 = time.perf_counter()
    with concurrent.futures.ProcessPoolExecutor(
        2, mp_context=ctx, initializer=keep_freed_memory
    ) as pool:
        list(analyze_parallel(warm, params, workers=2, chunk_frames=2000, executor=pool))
        print(f"two workers started, with a first small run: {time.perf_counter() - t0:.2f} s")
        speedups = {}
        for label, keep in KEEPS.items():
            rates, F = {}, {}
            for w in (1, 2):
                t, F[w] = timed(
                    motion,
                    params,
                    w,
                    args.chunk_frames,
                    args.repeats,
                    pool if w == 2 else None,
                    keep,
                )
                rates[w] = args.frames / t
                print(
                    f"{label}, {w} worker{'s' if w > 1 else ' '}: {t:.2f} s (best of"
                    f" {args.repeats}{', processes started' if w > 1 else ', in this process'}) ="
                    f" {rates[w]:,.0f} frames/s (load average {os.getloadavg()[0]:.1f})"
                )
            speedups[label] = rates[2] / rates[1], rates
            print(
                f"{label}: speed-up 1 -> 2 workers {rates[2] / rates[1]:.2f} (efficiency"
                f" {50 * rates[2] / rates[1]:.0f} %); max |dF| between them ="
                f" {np.max(np.abs(F[1] - F[2])):.2e} N"
            )
    alone, both, ceiling = machine_scaling()
    print(
        f"the machine's own scaling (two independent processes of 150-frame analyses):"
        f" {alone:.0f}/s alone, {both:.0f}/s for both = {100 * ceiling:.0f} %"
    )
    (speedup, rates), (table_speedup, _) = speedups["full Results"], speedups["table only"]
    print(
        f"frames_per_s_1={rates[1]:.0f} frames_per_s_2={rates[2]:.0f}"
        f" efficiency={speedup / 2:.3f} table_efficiency={table_speedup / 2:.3f}"
        f" machine_efficiency={ceiling:.3f}"
    )


if __name__ == "__main__":
    main()
