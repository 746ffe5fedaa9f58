"""The recruitment's own time with each kernel (NumPy, numba), side by side in one benchmark run."""

from __future__ import annotations

import dataclasses
import time

from shoulder_pin.solve import kernel
from shoulder_pin.solve.engine import solve
from shoulder_pin.solve.problem import RecruitmentOptions, RecruitmentProblem


def recruitment_cpu_s(
    problem: RecruitmentProblem, options: RecruitmentOptions, repeats: int
) -> float:
    """Best CPU time of ``repeats`` solves of the batch [s], after one untimed warm-up solve.

    The warm-up keeps numba's compilation (or the loading of its on-disk cache) out of the time.
    """
    solve(problem, options)
    best = float("inf")
    for _ in range(max(repeats, 1)):
        c0 = time.process_time()
        solve(problem, options)
        best = min(best, time.process_time() - c0)
    return best


def recruitment_kernel_lines(
    problem: RecruitmentProblem, options: RecruitmentOptions, repeats: int
):
    """One report line: the kernel ``options`` use, and the recruitment's CPU time per kernel.

    Args:
        problem: the batch the batched pipeline solved (n frames).
        options: the batched pipeline's options (their ``kernel`` is named).
        repeats: best of this many solves per kernel.
    """
    used = "numba" if kernel.use_kernel(problem, options) else "numpy"
    times = {}
    for name in ("numpy", "numba") if kernel.AVAILABLE else ("numpy",):
        opt = dataclasses.replace(options, kernel=name)
        times[name] = recruitment_cpu_s(problem, opt, repeats)
    parts = [
        f"{name} {t:.3f} s CPU ({1e6 * t / problem.n:.2f} us/frame)" for name, t in times.items()
    ]
    ratio = f", numpy/numba = {times['numpy'] / times['numba']:.1f}" if "numba" in times else ""
    missing = "" if kernel.AVAILABLE else " (numba not installed: extra fast)"
    return [
        f"recruitment kernel: {used} (kernel={options.kernel}){missing}; recruitment alone"
        f" (best of {repeats}): " + ", ".join(parts) + ratio
    ]
