"""The benchmark's muscle-count line: per-frame cost of the six-muscle model against 12 heads.

Nothing that runs per frame may grow like 2^m or 3^m in the number of muscles m. This times the
same movement on the paper's model and on the model with every muscle split in two
(:func:`shoulder_pin.model.muscle_sets.split_into_heads`): the target is a ratio within 3.
"""

from __future__ import annotations

import time

import numpy as np

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.muscle_sets import split_into_heads
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.pipeline import analyze
from shoulder_pin.solve.recruitment import RecruitmentOptions

MAX_RATIO = 3.0
"""The per-frame cost of the 12-muscle model may be at most this many times the six-muscle one."""


def _best_time(
    motion, params: ModelParameters, repeats: int, options: RecruitmentOptions | None
) -> tuple[float, dict[str, int]]:
    arm = ArmModel(params)
    analyze(motion, params, arm=arm, options=options)  # warm-up (PIQP set-up, caches)
    best = np.inf
    res = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = analyze(motion, params, arm=arm, options=options)
        best = min(best, time.perf_counter() - t0)
    assert res is not None
    counts = {str(s): int(np.sum(res.status == s)) for s in np.unique(res.status)}
    return best, counts


def muscle_count_lines(
    params: ModelParameters,
    motion_name: str = "slow-abduction-rotation",
    n_frames: int = 2000,
    repeats: int = 3,
    options: RecruitmentOptions | None = None,
) -> list[str]:
    """Time ``motion_name`` with ``params`` and with every muscle split into two heads.

    Args:
        params: the six-muscle (or any) model.
        motion_name: a built-in movement.
        n_frames: its frames.
        repeats: each time is the best of this many runs.
        options: the recruitment options of both runs (None: the defaults).

    Returns:
        Report lines; the last is ``muscle_count_ratio=<12-muscle time / 6-muscle time>``.
    """
    motion = builtin_motion(motion_name, n_frames)
    heads = split_into_heads(params, heads=2)
    t_base, c_base = _best_time(motion, params, repeats, options)
    t_heads, c_heads = _best_time(motion, heads, repeats, options)
    ratio = t_heads / t_base
    verdict = "within" if ratio <= MAX_RATIO else "ABOVE"
    return [
        f"muscle count: {motion_name}, {n_frames} frames, best of {repeats}:"
        f" {params.n_muscles} muscles {1e6 * t_base / n_frames:.0f} us/frame {c_base};"
        f" {heads.n_muscles} muscles (two heads each) {1e6 * t_heads / n_frames:.0f} us/frame"
        f" {c_heads}; ratio {ratio:.2f} ({verdict} the target {MAX_RATIO:g})",
        f"muscle_count_ratio={ratio:.2f}",
    ]
