"""Benchmark: the batched pipeline, PIQP on every frame and the per-frame loop, in one run.

:func:`run_benchmark` returns the report as lines of text (the CLI and
``benchmarks/bench_pipeline.py`` print them); its last line is
``frames_per_s=<batched> ratio=<batched/naive>``. The line before it,
``muscle_count_ratio=<12-muscle / 6-muscle time>``, is the per-frame cost of the same movement
with every muscle split in two heads (:mod:`shoulder_pin.bench.muscle_count`; target <= 3).
"""

from __future__ import annotations

import importlib.util
import os
import platform
import resource
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from shoulder_pin.allocator import allocator_description
from shoulder_pin.bench.kernel_timing import recruitment_kernel_lines
from shoulder_pin.bench.muscle_count import muscle_count_lines
from shoulder_pin.bench.naive import analyze_naive
from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.geometry_kernel import numba_available
from shoulder_pin.model.parameters import load_parameters
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.pipeline import STAGES, analyze, motion_slice
from shoulder_pin.solve.recruitment import METHODS, SOLVED, RecruitmentOptions

MOTION = "slow-abduction-rotation"


def compare(batched_F, batched_status, naive_F, naive_status) -> dict[str, float]:
    """Max |F| differences (all frames, solved frames) [N] and the number of status mismatches."""
    d = np.max(np.abs(batched_F - naive_F), axis=1)
    solved = (batched_status == SOLVED) & (naive_status == SOLVED)
    return {
        "max_dF_N": float(d.max()),
        "max_dF_solved_N": float(d[solved].max()) if solved.any() else 0.0,
        "status_mismatches": int(np.sum(batched_status != naive_status)),
    }


def _best_run(motion, params, arm, options, repeats, kernel="auto"):
    """The fastest of ``repeats`` runs: (seconds, timings, results, CPU seconds of that run)."""
    best, best_t, res, cpu = np.inf, {}, None, np.inf
    for _ in range(max(repeats, 1)):
        timings: dict[str, float] = {}
        t0, c0 = time.perf_counter(), time.process_time()
        out = analyze(motion, params, arm=arm, options=options, timings=timings, kernel=kernel)
        dt = time.perf_counter() - t0
        if dt < best:
            best, best_t, res, cpu = dt, timings, out, time.process_time() - c0
    return best, best_t, res, cpu


def proposer_shares(method: np.ndarray) -> str:
    """Share of frames per proposer, e.g. ``pseudo-inverse 25.0%, neighbour 60.0%, ...``."""
    n = max(len(method), 1)
    return ", ".join(
        f"{m} {100 * np.sum(method == m) / n:.1f}%" for m in METHODS if np.any(method == m)
    )


def run_benchmark(
    n_frames: int = 20_000,
    *,
    naive_frames: int | None = None,
    repeats: int = 3,
    solver: str = "auto",
    muscle_count: bool = True,
    so_frames: int = 200,
) -> list[str]:
    """Time the pipelines on the slow abduction with conjunct rotation; return the report.

    In one run: the batched pipeline (``solver``), the same pipeline with PIQP on every QP frame
    (``solver="piqp"``, the paper's method), the naive per-frame loop, the share of frames per
    proposer, agreement (forces and statuses), the time split and the peak memory.

    Args:
        n_frames: frames of the motion.
        naive_frames: run the per-frame reference on the first this many frames only (its rate
            is then extrapolated, and the report says so); None: all frames.
        repeats: the batched pipeline's time is the best of this many runs.
        solver: the batched pipeline's recruitment solver
            (see ``shoulder_pin.solve.problem.SOLVERS``).
        muscle_count: also time the movement with 12 muscles (each muscle in two heads) against
            the six-muscle model (:func:`~shoulder_pin.bench.muscle_count.muscle_count_lines`).
        so_frames: frames of OpenSim's static optimization (when the ``opensim`` extra is
            installed; its rate is extrapolated); 0 skips it.
    """
    params = load_parameters()
    arm = ArmModel(params)
    motion = builtin_motion(MOTION, n_frames)
    options = RecruitmentOptions(solver=solver)
    lines = [
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpu(s),"
        f" python {platform.python_version()}, numpy {np.__version__},"
        f" OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')},"
        f" load average {os.getloadavg()[0]:.1f}",
        f"allocator: {allocator_description()}",
        f"motion: {MOTION}, {n_frames} frames, {len(params.muscle_names)} muscles;"
        f" batched solver: {solver}",
    ]
    analyze(motion_slice(motion, 0, min(200, n_frames)), params, arm=arm, options=options)
    best, best_t, res, cpu = _best_run(motion, params, arm, options, repeats)
    rec = res.recruitment
    piqp_options = RecruitmentOptions(solver="piqp")
    t_piqp, _, res_piqp, cpu_piqp = _best_run(motion, params, arm, piqp_options, 1)
    n_ref = n_frames if naive_frames is None else min(naive_frames, n_frames)
    part = motion if n_ref == n_frames else motion_slice(motion, 0, n_ref)
    t0, c0 = time.perf_counter(), time.process_time()
    naive = analyze_naive(part, params, arm=arm)
    t_naive, cpu_naive = time.perf_counter() - t0, time.process_time() - c0
    fps_b = n_frames / best
    fps_n = n_ref / t_naive
    cmp = compare(res.F[:n_ref], res.status[:n_ref], naive.F, naive.status)
    cmp_piqp = compare(res.F, res.status, res_piqp.F, res_piqp.status)
    dR = float(np.max(np.abs(res.R[:n_ref] - naive.R)))
    tracemalloc.start()
    analyze(motion, params, arm=arm, options=options)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    maxrss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    counts = {str(s): int(np.sum(res.status == s)) for s in np.unique(res.status)}
    piqp_calls = res_piqp.recruitment.n_piqp
    lines += [
        f"frames: {counts}; proposers: {proposer_shares(rec.method)}; PIQP calls: {rec.n_piqp}",
        f"batched: {best:.3f} s (best of {repeats}) = {fps_b:,.0f} frames/s"
        f" (CPU {cpu:.3f} s = {n_frames / cpu:,.0f} frames per CPU second)",
        "  split: "
        + ", ".join(
            f"{k} {best_t.get(k, 0.0):.3f} s ({100 * best_t.get(k, 0.0) / best:.0f}%)"
            for k in STAGES
        ),
        f"PIQP on every QP frame (solver=piqp, the paper's method): {t_piqp:.3f} s"
        f" = {n_frames / t_piqp:,.0f} frames/s (CPU {cpu_piqp:.3f} s), {piqp_calls} PIQP calls;"
        f" against the batched: max |dF| = {cmp_piqp['max_dF_N']:.2e} N,"
        f" status mismatches = {cmp_piqp['status_mismatches']}",
        f"naive (per frame, PIQP on every frame): {t_naive:.3f} s for {n_ref} frames"
        f" = {fps_n:,.0f} frames/s (CPU {cpu_naive:.3f} s)"
        + ("" if n_ref == n_frames else f" (EXTRAPOLATED from {n_ref} of {n_frames} frames)"),
        f"agreement on {n_ref} frames: max |dF| = {cmp['max_dF_N']:.2e} N (all frames, incl."
        f" infeasible best effort), {cmp['max_dF_solved_N']:.2e} N (solved frames),"
        f" max |dR| = {dR:.2e} N, status mismatches = {cmp['status_mismatches']}",
        f"peak memory: tracemalloc {peak / 2**20:.1f} MiB (one batched run),"
        f" maxrss {maxrss_kb / 1024:.1f} MiB (process)",
        *recruitment_kernel_lines(rec.problem, options, repeats),
        *stability_lines(motion, params, arm, options, fps_b),
        *kernel_lines(motion, params, arm, options, repeats, (best, best_t, res)),
        *opensim_lines(motion, params, so_frames, fps_b),
    ]
    if muscle_count:
        lines += muscle_count_lines(params, MOTION, n_frames, repeats, options)
    lines.append(f"frames_per_s={fps_b:.0f} ratio={fps_b / fps_n:.1f}")
    return lines


def kernel_lines(motion, params, arm, options, repeats, compiled) -> list[str]:
    """The batched pipeline with the NumPy kernels beside the compiled ones (numba, if present).

    ``compiled`` is the default run's (seconds, timings, results). Each stage's NumPy/numba
    ratio is printed: a compiled kernel must add 3x on the stage it replaces (the geometry, the
    recruitment); the dynamics and the reaction are NumPy and Pinocchio either way.
    """
    if not numba_available():
        return ["kernels: numba is not installed (the fast extra): NumPy kernels only"]
    best, split_nb, res = compiled
    t_np, split, res_np, cpu_np = _best_run(motion, params, arm, options, repeats, "numpy")
    cmp = compare(res.F, res.status, res_np.F, res_np.status)
    n = motion.n_frames
    return [
        f"kernels: numba {n / best:,.0f} frames/s, NumPy only {n / t_np:,.0f} frames/s"
        f" (CPU {cpu_np:.3f} s): ratio {t_np / best:.2f}; max |dF| = {cmp['max_dF_N']:.2e} N,"
        f" status mismatches = {cmp['status_mismatches']}",
        "  NumPy only, split: " + ", ".join(f"{k} {split.get(k, 0.0):.3f} s" for k in STAGES),
        "  NumPy/numba per stage: "
        + ", ".join(
            f"{k} {split.get(k, 0.0) / max(split_nb.get(k, 0.0), 1e-12):.1f}" for k in STAGES
        ),
    ]


def opensim_lines(motion, params, so_frames: int, fps_b: float) -> list[str]:
    """OpenSim's static optimization on the exported model (``opensim`` extra), and its ratio."""
    if so_frames <= 0:
        return []
    if importlib.util.find_spec("opensim") is None:
        return ["OpenSim static optimization: not installed (the opensim extra)"]
    from shoulder_pin.bench.opensim_so import time_static_optimization

    part = motion_slice(motion, 0, min(so_frames, motion.n_frames))
    with tempfile.TemporaryDirectory() as tmp:
        wall, _, n_out = time_static_optimization(params, part, Path(tmp))
    fps = n_out / wall
    return [
        f"OpenSim 4.6 static optimization (exported model, scapula still): {wall:.2f} s for"
        f" {n_out} frames = {fps:,.1f} frames/s (EXTRAPOLATED); batched / OpenSim ="
        f" {fps_b / fps:,.0f}"
    ]


def stability_lines(motion, params, arm, options, fps_free: float) -> list[str]:
    """Each stability mode (constraint: circle, ellipse; penalty), best of two, beside the free."""
    lines = []
    for label, over in (
        ("constraint, circle", {"stability.mode": "constraint", "stability.shape": "circle"}),
        ("constraint, ellipse", {"stability.mode": "constraint", "stability.shape": "ellipse"}),
        ("penalty", {"stability.mode": "penalty"}),
    ):
        p = params.with_overrides(over)
        dt, _, res, _ = _best_run(motion, p, arm, options, 2)
        cuts = (
            f", cut frames {int(np.sum(res.cone.n_cuts > 0))}, rounds {res.cone.rounds}"
            if res.cone is not None
            else ""
        )
        lines.append(
            f"stability {label}: {dt:.3f} s (best of 2) = {motion.n_frames / dt:,.0f} frames/s"
            f" ({fps_free:,.0f} without); solved {int(np.sum(res.status == SOLVED))}{cuts}"
        )
    return lines
