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


@pytest.mark.skipif(not parallel.MAPPED_FILES, reason="answers go through the pipe here")
def test_chunk_files_are_removed_and_answers_stay_usable(textbook, monkeypatch):
    """The chunks' files are gone after the call, and the answers' arrays stay valid and writable.

    Run on threads (the same code path as processes, in this one): the answers are one call's,
    their arrays are writable after their files are removed, and the private directory is gone,
    both after the last chunk and when the caller stops after the first one.
    """
    made = []
    real = parallel._scratch

    def scratch():
        made.append(real())
        return made[-1]

    monkeypatch.setattr(parallel, "_scratch", scratch)
    params, motion = textbook, _motion()
    whole = analyze(motion, params)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        parts = list(analyze_parallel(motion, params, workers=2, chunk_frames=200, executor=pool))
        assert len(parts) == 8 and len(made) == 1
        assert not made[0].exists()
        _same_as_one_call(parts, whole)
        F = parts[3].F
        assert F.flags.writeable and F.flags.aligned
        F[:] = -1.0  # the caller's own memory now
        assert np.all(parts[3].recruitment.F == -1.0)
        stream = analyze_parallel(motion, params, workers=2, chunk_frames=200, executor=pool)
        first = next(stream)
        assert made[1].is_dir()  # the chunks in flight write into it
        stream.close()  # the caller stops early: the chunks in flight are waited for, removed
    assert not made[1].exists()
    assert np.array_equal(first.status, whole.status[:200])
