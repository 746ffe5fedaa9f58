"""Long recordings on several cores: analyze_parallel gives one call's numbers, cleans up."""

from __future__ import annotations

import concurrent.futures
import multiprocessing

import numpy as np
import pytest

import shoulder_pin.parallel as parallel
from shoulder_pin.model.presets import PRESETS
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.parallel import analyze_parallel
from shoulder_pin.pipeline import analyze, motion_slice
from shoulder_pin.results import Results


@pytest.fixture(scope="module")
def textbook(params):
    """The textbook rhythm (k = 1/3): infeasible frames at high elevation."""
    return params.with_overrides(PRESETS["textbook-rhythm"].overrides)


def _motion():
    # Frames 1200..2800 of 3000 up to 150 deg: QP frames, infeasible ones from about 2567,
    # and muscles wrapped across chunk borders.
    return motion_slice(builtin_motion("slow-abduction-rotation", 3000), 1200, 2800)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _same_as_one_call(parts: list[Results], whole: Results) -> None:
    """The chunks' forces, statuses and wrap states are one call's."""
    assert np.array_equal(np.concatenate([p.status for p in parts]), whole.status)
    assert _relative(np.concatenate([p.F for p in parts]), whole.F) < 1e-9
    assert _relative(np.concatenate([p.R for p in parts]), whole.R) < 1e-9
    assert np.array_equal(np.concatenate([p.wrapped for p in parts]), whole.wrapped)
    assert _relative(np.concatenate([p.lengths_m for p in parts]), whole.lengths_m) < 1e-12


def test_parallel_chunks_equal_one_call(textbook):
    """analyze_parallel on two processes (its own or a given pool) gives one call's results.

    Forces and reactions to 1e-9 relative, the same statuses, the same wrap state at every frame
    (the chunk borders included) and, with ``keep=Results.columns``, the same table.
    """
    params, motion = textbook, _motion()
    whole = analyze(motion, params)
    borders = np.arange(400, motion.n_frames, 400)
    assert whole.wrapped[borders].any()  # the wrap state matters at the borders
    assert {"solved", "infeasible"} <= set(whole.status)
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=ctx) as pool:
        for executor in (None, pool):  # processes started per call, or the caller's pool
            parts = list(
                analyze_parallel(motion, params, workers=2, chunk_frames=400, executor=executor)
            )
            assert len(parts) == 4 and all(isinstance(p, Results) for p in parts)
            _same_as_one_call(parts, whole)
        tables = list(
            analyze_parallel(
                motion, params, workers=2, chunk_frames=300, executor=pool, keep=Results.columns
            )
        )
    expected = whole.columns()
    assert [list(t) for t in tables] == [list(expected)] * len(tables)
    for name, values in expected.items():
        got = np.concatenate([t[name] for t in tables])
        if values.dtype.kind in "US":
            assert np.array_equal(got, values), name
        else:
            assert _relative(got, values) < 1e-9 or np.array_equal(got, values), name


class _Recorder:
    """Records every shared-memory segment created, to check that none is left behind."""

    def __init__(self, monkeypatch):
        self.names: list[str] = []
        real = parallel.shared_memory.SharedMemory

        def make(*args, **kwargs):
            shm = real(*args, **kwargs)
            if kwargs.get("create"):
                self.names.append(shm.name)
            return shm

        monkeypatch.setattr(parallel.shared_memory, "SharedMemory", make)
        self.real = real

    def left(self) -> list[str]:
        """The recorded segments that still exist."""
        out = []
        for name in self.names:
            try:
                shm = self.real(name=name)
            except FileNotFoundError:
                continue
            shm.close()
            out.append(name)
        return out


@pytest.mark.skipif(not parallel.SHARED_MEMORY, reason="answers go through the pipe here")
def test_shared_memory_segments_are_reused_and_removed(textbook, monkeypatch):
    """Chunk answers reuse a few shared-memory segments, all removed after the call.

    Run on threads (the same code path as processes, in this one): 8 chunks use no more segments
    than chunks in flight, the answers are one call's, and no segment is left behind, neither
    after the last chunk nor when the caller stops after the first one.
    """
    rec = _Recorder(monkeypatch)
    params, motion = textbook, _motion()
    whole = analyze(motion, params)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        parts = list(analyze_parallel(motion, params, workers=2, chunk_frames=200, executor=pool))
        assert len(parts) == 8
        _same_as_one_call(parts, whole)
        assert 1 <= len(rec.names) <= 4  # at most 2 * workers chunks in flight
        assert rec.left() == []
        stream = analyze_parallel(motion, params, workers=2, chunk_frames=200, executor=pool)
        first = next(stream)
        stream.close()  # the caller stops early: the chunks in flight are waited for, cleaned
    assert np.array_equal(first.status, whole.status[:200])
    assert rec.left() == []
