"""The machine's own scaling from one process to two: the ceiling of any two-worker speed-up.

Two independent processes running the same CPU-bound loop share nothing but the machine; on a
real 2-core machine each keeps its single-process speed (efficiency 100 %), while on virtual cores
that share a physical core, or under a CPU quota, each slows down. :func:`machine_scaling` measures
that with the pipeline itself (150-frame analyses, the size of a study's sample), so that the
benchmarks of parallel runs can print their efficiency beside the machine's.
"""

from __future__ import annotations

import multiprocessing
import time


def _analyses_in(seconds: float, barrier, results) -> None:
    """Count the 150-frame analyses done in ``seconds`` of wall time, after the barrier."""
    from shoulder_pin.model.arm import ArmModel
    from shoulder_pin.model.parameters import load_parameters
    from shoulder_pin.paper.movements import builtin_motion
    from shoulder_pin.pipeline import analyze

    params = load_parameters()
    motion, arm = builtin_motion("slow-abduction", 150), ArmModel(params)
    for _ in range(10):  # warm: compiled kernels loaded, caches filled
        analyze(motion, params, arm=arm)
    barrier.wait()  # every process measures over the same window
    count, end = 0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        analyze(motion, params, arm=arm)
        count += 1
    results.put(count)


def _rate(processes: int, seconds: float) -> float:
    """Total analyses per second of ``processes`` processes running at once."""
    ctx = multiprocessing.get_context("spawn")
    barrier, results = ctx.Barrier(processes), ctx.Queue()
    procs = [
        ctx.Process(target=_analyses_in, args=(seconds, barrier, results)) for _ in range(processes)
    ]
    for proc in procs:
        proc.start()
    total = sum(results.get(timeout=120 + 2 * seconds) for _ in procs)
    for proc in procs:
        proc.join()
    return total / seconds


def machine_scaling(seconds: float = 4.0) -> tuple[float, float, float]:
    """Analyses per second in one process alone and in two at once, and the efficiency.

    Returns:
        (rate of one process alone, total rate of two processes at once [1/s],
        efficiency = total / (2 * alone)).
    """
    alone, both = _rate(1, seconds), _rate(2, seconds)
    return alone, both, both / (2.0 * alone)
