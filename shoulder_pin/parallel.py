"""Long recordings on several cores: :func:`analyze_parallel`, chunks of one motion in processes.

The chunks are those of :func:`shoulder_pin.pipeline.analyze_chunks`; each worker process starts
its chunk from the wrap state of the frame before it (see :func:`analyze_parallel`).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from collections.abc import Iterator, Sequence

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.external_loads import ExternalLoad
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters, load_parameters
from shoulder_pin.pipeline import analyze, motion_slice
from shoulder_pin.results import Results
from shoulder_pin.solve.recruitment import RecruitmentOptions

_WORKER_ARM: list = []


def _analyze_part(job: tuple) -> Results:
    """One chunk in a worker process: the wrap state from the frame before it, then analyze."""
    motion, params, before_q, kwargs = job
    if not _WORKER_ARM or _WORKER_ARM[0] != params:
        _WORKER_ARM[:] = [params, ArmModel(params)]
    state = None
    if before_q is not None:
        state = muscle_paths(params, before_q[None], continuous=True).end_state()
    return analyze(motion, params, arm=_WORKER_ARM[1], wrap_state=state, **kwargs)


def analyze_parallel(
    motion: Motion,
    params: ModelParameters | None = None,
    *,
    workers: int = 2,
    chunk_frames: int | None = None,
    formulation: str = "body",
    continuous: bool = True,
    options: RecruitmentOptions | None = None,
    loads: Sequence[ExternalLoad] = (),
    executor: concurrent.futures.Executor | None = None,
) -> Iterator[Results]:
    """:func:`analyze_chunks` on ``workers`` processes (long recordings), in order.

    Each chunk starts from the wrap state of the frame just before it, recomputed in its worker
    from that frame alone. That is the state a single call carries there: the path is the
    shortest one at every frame, and memory only breaks exact ties, so the two could differ only
    if that one frame is an exact collinear tie. At most ``2 * workers`` chunks are in flight
    (memory bounded by them).

    A worker process takes about 3 s to start here (importing Pinocchio, loading the compiled
    kernels), as long as one core analyses some 400 000 frames: for repeated calls, start the
    processes once and pass them as ``executor``.

    Args:
        motion, params, formulation, continuous, options, loads: as for :func:`analyze`.
        workers: processes (1 and no ``executor``: no process, the chunks in this one).
        chunk_frames: frames per chunk (default: the motion split in ``4 * workers`` chunks of
            at least 5 000 frames).
        executor: a process pool to run the chunks on (kept open by the caller, e.g. a
            ``concurrent.futures.ProcessPoolExecutor`` with the "spawn" context); None starts
            ``workers`` processes for this call.

    Yields:
        The results of consecutive chunks, in order.
    """
    params = params if params is not None else load_parameters()
    n = motion.n_frames
    if chunk_frames is None:
        chunk_frames = max(5_000, -(-n // (4 * max(workers, 1))))
    if chunk_frames < 1:
        raise ValueError(f"chunk_frames = {chunk_frames}: must be >= 1")
    kwargs = {
        "formulation": formulation,
        "continuous": continuous,
        "options": options,
        "loads": tuple(loads),
    }
    jobs = (
        (
            motion_slice(motion, start, min(start + chunk_frames, n)),
            params,
            motion.q[start - 1] if start > 0 and continuous else None,
            kwargs,
        )
        for start in range(0, n, chunk_frames)
    )
    if executor is not None:
        yield from _in_flight(executor, jobs, workers)
        return
    if workers <= 1:
        yield from map(_analyze_part, jobs)
        return
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        yield from _in_flight(pool, jobs, workers)


def _in_flight(pool: concurrent.futures.Executor, jobs, workers: int) -> Iterator[Results]:
    """The jobs' results in order, at most ``2 * workers`` submitted and not yet yielded."""
    pending: list = []
    for job in jobs:
        pending.append(pool.submit(_analyze_part, job))
        if len(pending) >= 2 * max(workers, 1):
            yield pending.pop(0).result()
    for fut in pending:
        yield fut.result()
