"""Long recordings on several cores: :func:`analyze_parallel`, chunks of one motion in processes.

The chunks are those of :func:`shoulder_pin.pipeline.analyze_chunks`; each worker process starts
its chunk from the wrap state of the frame before it (see :func:`analyze_parallel`).

A chunk's answer comes back through shared memory, not through the pool's pipe: the worker
pickles it with protocol 5, its arrays out of band, copies those into a shared-memory segment and
returns only the segment's name and the pickle's small remainder; the parent copies the arrays
out (they are ordinary arrays, owned by the caller) and reuses the segment for a later chunk.
Through the pipe, the full ``Results`` of 50 000 frames (51 MB) cost more than computing it, and
two workers were slower than one. On Windows, where a segment disappears with its creator's last
handle, answers go through the pipe as before.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import os
import pickle
from collections.abc import Callable, Iterator, Sequence
from multiprocessing import shared_memory
from typing import Any

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.external_loads import ExternalLoad
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters, load_parameters
from shoulder_pin.pipeline import analyze, motion_slice
from shoulder_pin.solve.recruitment import RecruitmentOptions

_WORKER_ARM: list = []

SHARED_MEMORY = os.name != "nt"
"""Whether chunk answers come back through shared memory (everywhere but Windows)."""

_HEADROOM = 1.25
"""A new segment is this much larger than its first answer, so that later chunks fit in it."""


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


def _worker_part(job: tuple, slot: tuple[str, int] | None) -> Any:
    """:func:`_analyze_part` in a worker process, its answer packed into shared memory."""
    answer = _analyze_part(job)
    return _packed(answer, slot) if SHARED_MEMORY else answer


def _packed(obj: Any, slot: tuple[str, int] | None) -> tuple:
    """``obj`` as (pickle without its buffers, segment name, buffer sizes), in a worker.

    The buffers go into the segment ``slot`` (name, size) if they fit, else into a new one.
    """
    buffers: list[pickle.PickleBuffer] = []
    meta = pickle.dumps(obj, protocol=5, buffer_callback=buffers.append)
    raws = [b.raw() for b in buffers]
    sizes = [r.nbytes for r in raws]
    need = sum(sizes)
    if need == 0:
        return meta, None, sizes
    if slot is not None and need <= slot[1]:
        shm = shared_memory.SharedMemory(name=slot[0])
    else:
        shm = shared_memory.SharedMemory(create=True, size=int(_HEADROOM * need) + 4096)
    try:
        start = 0
        for raw in raws:
            shm.buf[start : start + raw.nbytes] = raw
            start += raw.nbytes
    finally:
        del raws, buffers
        shm.close()
    return meta, shm.name, sizes


class _Segments:
    """The parent's shared-memory segments: free ones to hand out, and unpacking answers."""

    def __init__(self) -> None:
        self.free: list[shared_memory.SharedMemory] = []
        self.lent: dict[concurrent.futures.Future, shared_memory.SharedMemory | None] = {}

    def submit(self, pool: concurrent.futures.Executor, job: tuple) -> concurrent.futures.Future:
        """Submit ``job`` to ``pool`` with a free segment if there is one (else none)."""
        shm = self.free.pop() if self.free else None
        slot = None if shm is None else (shm.name, shm.size)
        try:
            future = pool.submit(_worker_part, job, slot)
        except BaseException:
            if shm is not None:
                self.free.append(shm)
            raise
        self.lent[future] = shm
        return future

    def answer(self, future: concurrent.futures.Future) -> Any:
        """The job's answer, its arrays copied out of shared memory; the segment freed again."""
        given = self.lent.pop(future)
        try:
            packed = future.result()
        except BaseException:
            if given is not None:
                self.free.append(given)
            raise
        if not SHARED_MEMORY:
            return packed
        meta, name, sizes = packed
        if name is None:
            if given is not None:
                self.free.append(given)
            return pickle.loads(meta, buffers=[])
        if given is not None and given.name == name:
            shm = given
        else:
            if given is not None:
                _drop(given)
            shm = shared_memory.SharedMemory(name=name)
        start, copies = 0, []
        for n in sizes:
            copies.append(bytearray(shm.buf[start : start + n]))
            start += n
        self.free.append(shm)
        return pickle.loads(meta, buffers=copies)

    def close(self) -> None:
        """Wait for the jobs still lent a segment (or cancel them), then unlink every segment."""
        for future in list(self.lent):
            if not future.cancel():
                with contextlib.suppress(Exception):  # the caller has an error already, or stopped
                    self.answer(future)
            else:
                given = self.lent.pop(future)
                if given is not None:
                    self.free.append(given)
        for shm in self.free:
            _drop(shm)
        self.free.clear()


def _drop(shm: shared_memory.SharedMemory) -> None:
    """Close and unlink a segment (it is gone once no process maps it)."""
    shm.close()
    try:
        shm.unlink()
    except FileNotFoundError:  # pragma: no cover - already unlinked
        pass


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
    :class:`~shoulder_pin.results.Results` (the same as :func:`analyze_chunks`'s, about 1 kB
    per frame with six muscles); with ``keep``, only what ``keep`` returns from it, e.g.
    ``Results.columns`` (the table, 0.6 kB per frame) or a function of your own returning the
    few arrays you need. The less each chunk sends, the closer two workers come to twice one.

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
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        yield from _in_flight(pool, jobs, workers)


def _in_flight(pool: concurrent.futures.Executor, jobs, workers: int) -> Iterator[Any]:
    """The jobs' answers in order, at most ``2 * workers`` submitted and not yet yielded."""
    segments = _Segments()
    pending: list[concurrent.futures.Future] = []
    try:
        for job in jobs:
            pending.append(segments.submit(pool, job))
            if len(pending) >= 2 * max(workers, 1):
                yield segments.answer(pending.pop(0))
        while pending:
            yield segments.answer(pending.pop(0))
    finally:
        segments.close()
