"""Long recordings on several cores: :func:`analyze_parallel`, chunks of one motion in processes.

The chunks are those of :func:`shoulder_pin.pipeline.analyze_chunks`; each worker process starts
its chunk from the wrap state of the frame before it (see :func:`analyze_parallel`).

A chunk's answer does not come back through the pool's pipe: the worker pickles it with protocol
5, its arrays out of band, writes those arrays into a file of a private temporary directory in
memory (``/dev/shm`` where there is one) and returns only the file's name and the pickle's small
remainder. The parent maps the file (copy on write), removes it at once, and builds the answer's
arrays on the mapping: nothing is copied in the parent, and a page is read only if the caller
reads it. The memory goes when the last array of the answer goes. Through the pipe, the full
``Results`` of 50 000 frames (51 MB) cost more than computing it, and two workers were slower
than one. On Windows, where an open file cannot be removed, answers go through the pipe.
"""

from __future__ import annotations

import concurrent.futures
import mmap
import multiprocessing
import os
import pickle
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from shoulder_pin.allocator import keep_freed_memory
from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.external_loads import ExternalLoad
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters, load_parameters
from shoulder_pin.pipeline import analyze, motion_slice
from shoulder_pin.solve.recruitment import RecruitmentOptions

_WORKER_ARM: list = []

MAPPED_FILES = os.name != "nt"
"""Whether chunk answers come back through memory-mapped files (everywhere but Windows)."""

_ALIGN = 64
"""Each array starts at a multiple of this many bytes in its file (aligned for NumPy)."""


def _analyze_part(job: tuple) -> Any:
    """One chunk: the wrap state from the frame before it, analyze, then ``keep`` of it."""
    motion, params, before_q, kwargs, keep = job
    if not _WORKER_ARM or _WORKER_ARM[0] != params:
        _WORKER_ARM[:] = [params, ArmModel(params)]
    state = None
    if before_q is not None:
        state = muscle_paths(params, before_q[None], continuous=True).end_state()
    res = analyze(motion, params, arm=_WORKER_ARM[1], wrap_state=state, **kwargs)
    return res if keep is None else keep(res)


def _worker_part(job: tuple, path: str | None) -> Any:
    """:func:`_analyze_part` in a worker; its arrays written to ``path`` (None: all pickled).

    Returns:
        (the pickle without its arrays, ``path`` or None if there were none, their offsets and
        sizes in the file [bytes]); or, with ``path`` None, the answer itself.
    """
    answer = _analyze_part(job)
    if path is None:
        return answer
    buffers: list[pickle.PickleBuffer] = []
    meta = pickle.dumps(answer, protocol=5, buffer_callback=buffers.append)
    raws = [b.raw() for b in buffers]
    spans, start = [], 0
    for raw in raws:
        spans.append((start, raw.nbytes))
        start += -(-raw.nbytes // _ALIGN) * _ALIGN
    if start == 0:
        return meta, None, spans
    with open(path, "wb") as fh:
        for raw in raws:
            fh.write(raw)
            fh.write(b"\0" * (-raw.nbytes % _ALIGN))
    return meta, path, spans


def _answer(future: concurrent.futures.Future) -> Any:
    """A job's answer, its arrays on a copy-on-write mapping of its file (then removed)."""
    packed = future.result()
    if not MAPPED_FILES:
        return packed
    meta, path, spans = packed
    if path is None:
        return pickle.loads(meta, buffers=[bytearray() for _ in spans])
    try:
        with open(path, "rb") as fh:
            view = memoryview(mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_COPY))
    finally:
        os.unlink(path)
    return pickle.loads(meta, buffers=[view[a : a + n] for a, n in spans])


def _scratch() -> Path:
    """A new private directory for the chunks' files: in memory (``/dev/shm``) where possible."""
    shm = Path("/dev/shm")
    where = shm if shm.is_dir() and os.access(shm, os.W_OK) else None
    return Path(tempfile.mkdtemp(prefix="shoulder-pin-chunks-", dir=where))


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
    keep: Callable[[Any], Any] | None = None,
) -> Iterator[Any]:
    """:func:`analyze_chunks` on ``workers`` processes (long recordings), in order.

    Each chunk starts from the wrap state of the frame just before it, recomputed in its worker
    from that frame alone. That is the state a single call carries there: the path is the
    shortest one at every frame, and memory only breaks exact ties, so the two could differ only
    if that one frame is an exact collinear tie. At most ``2 * workers`` chunks are in flight
    (memory bounded by them).

    What comes back is what a worker sends: by default each chunk's full
    :class:`~shoulder_pin.results.Results` (the same numbers as :func:`analyze_chunks`'s, about
    1 kB per frame with six muscles); with ``keep``, only what ``keep`` returns from it, e.g.
    ``Results.columns`` (the table, 0.6 kB per frame) or a function of your own returning the
    few arrays you need. From worker processes, the answer's arrays are writable NumPy arrays on
    a private copy-on-write mapping of memory the worker filled (see the module's docstring):
    nothing is copied, and the memory is freed with the last array that uses it.

    A worker process takes about 3 s to start here (importing Pinocchio, loading the compiled
    kernels), as long as one core analyses some 400 000 frames: for repeated calls, start the
    processes once and pass them as ``executor``.

    Args:
        motion, params, formulation, continuous, options, loads: as for :func:`analyze`.
        workers: processes (1 and no ``executor``: no process, the chunks in this one).
        chunk_frames: frames per chunk (default: the motion split in ``4 * workers`` chunks of
            at least 5 000 frames).
        executor: a process pool to run the chunks on (kept open by the caller, e.g. a
            ``concurrent.futures.ProcessPoolExecutor`` with the "spawn" context and
            ``initializer=shoulder_pin.allocator.keep_freed_memory``); None starts ``workers``
            processes for this call, which keep freed memory for reuse (see
            :mod:`shoulder_pin.allocator`: they are this call's own processes).
        keep: a function of a chunk's ``Results``, run in the worker, whose answer is yielded
            instead of the ``Results`` (a module-level function, so that it can be pickled);
            None yields the ``Results``.

    Yields:
        For consecutive chunks, in order: their ``Results``, or ``keep`` of them.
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
            keep,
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
    with concurrent.futures.ProcessPoolExecutor(
        workers, mp_context=ctx, initializer=keep_freed_memory
    ) as pool:
        yield from _in_flight(pool, jobs, workers)


def _in_flight(pool: concurrent.futures.Executor, jobs, workers: int) -> Iterator[Any]:
    """The jobs' answers in order, at most ``2 * workers`` submitted and not yet yielded.

    The chunks' files live in a private directory, removed at the end (also on an error or when
    the caller stops early: the jobs in flight are cancelled or waited for first).
    """
    scratch = _scratch() if MAPPED_FILES else None
    pending: list[concurrent.futures.Future] = []
    try:
        for k, job in enumerate(jobs):
            path = None if scratch is None else str(scratch / f"chunk-{k}.bin")
            pending.append(pool.submit(_worker_part, job, path))
            if len(pending) >= 2 * max(workers, 1):
                yield _answer(pending.pop(0))
        while pending:
            yield _answer(pending.pop(0))
    finally:
        for future in pending:
            future.cancel()
        concurrent.futures.wait(pending)
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
