"""The batched pipeline against the per-frame reference, and chunked against unchunked."""

from __future__ import annotations

import numpy as np

from shoulder_pin.bench.benchmark import compare
from shoulder_pin.bench.naive import analyze_naive
from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.presets import PRESETS
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.pipeline import STAGES, analyze, analyze_chunks, analyze_to_csv, motion_slice
from shoulder_pin.solve.recruitment import RecruitmentOptions


def _motion():
    # 3000 frames up to 150 deg: frames 2400..2700 hold infeasible frames from about 2567
    # (high elevation with conjunct rotation) and QP frames before them.
    return builtin_motion("slow-abduction-rotation", 3000)


def test_batched_equals_naive_forces_and_statuses(params):
    """Batched and per-frame pipelines give the same forces (1e-6 N) and the same statuses.

    With the textbook rhythm (k = 1/3) this part of the movement has infeasible frames too.
    """
    params = params.with_overrides(PRESETS["textbook-rhythm"].overrides)
    arm = ArmModel(params)
    part = motion_slice(_motion(), 2400, 2700)
    res = analyze(part, params, arm=arm)
    ref = analyze_naive(part, params, arm=arm)
    cmp = compare(res.F, res.status, ref.F, ref.status)
    assert cmp["status_mismatches"] == 0
    assert set(res.status) >= {"solved", "infeasible"}
    assert cmp["max_dF_N"] < 1e-6
    assert np.max(np.abs(res.R - ref.R)) < 1e-5


def test_piqp_path_agrees_with_the_default_path(params):
    """solver='piqp' (PIQP on every QP frame) gives the default path's forces and statuses.

    With the textbook rhythm (k = 1/3), where this part of the movement needs the QP.
    """
    params = params.with_overrides(PRESETS["textbook-rhythm"].overrides)
    arm = ArmModel(params)
    part = motion_slice(_motion(), 2400, 2700)
    a = analyze(part, params, arm=arm)
    b = analyze(part, params, arm=arm, options=RecruitmentOptions(solver="piqp"))
    assert np.array_equal(a.status, b.status)
    assert np.max(np.abs(a.F - b.F)) < 1e-6
    assert b.recruitment.n_piqp > 0 and a.recruitment.n_piqp < b.recruitment.n_piqp
    assert a.recruitment.n_qp == b.recruitment.n_qp


def test_chunked_equals_unchunked(params, arm, tmp_path):
    """Chunks (wrap state carried across boundaries) give the results of one call."""
    motion = motion_slice(_motion(), 0, 1500)
    whole = analyze(motion, params, arm=arm)
    parts = list(analyze_chunks(motion, params, chunk_frames=337, arm=arm))
    F = np.concatenate([p.F for p in parts])
    assert np.max(np.abs(F - whole.F)) < 1e-9
    assert np.array_equal(np.concatenate([p.wrapped for p in parts]), whole.wrapped)
    n = np.concatenate([p.lengths_m for p in parts])
    assert np.max(np.abs(n - whole.lengths_m)) < 1e-15
    assert np.array_equal(np.concatenate([p.status for p in parts]), whole.status)
    counts = analyze_to_csv(motion, tmp_path / "r.csv", params, chunk_frames=500, arm=arm)
    assert counts["n_frames"] == motion.n_frames
    assert len((tmp_path / "r.csv").read_text().splitlines()) == motion.n_frames + 1


def test_wrap_state_carries_the_side_through_a_collinear_pose(params):
    """Frame-by-frame wrapping with the carried state equals the whole-sequence wrapping."""
    from shoulder_pin.model.muscle_paths import muscle_paths

    q = np.zeros((181, 3))
    q[:, 1] = -np.radians(np.linspace(0.0, 180.0, 181))
    whole = muscle_paths(params, q)
    state, lengths = None, []
    for k in range(q.shape[0]):
        p = muscle_paths(params, q[k], previous=state)
        state = p.wrap.end_state()
        lengths.append(p.lengths_m[0])
    assert np.max(np.abs(np.array(lengths) - whole.lengths_m)) < 1e-15


def test_benchmark_report_keeps_its_lines_and_its_agreement(params):
    """The benchmark's report keeps its lines, and every agreement it prints holds.

    The agreement line in its usual form (within 1e-6 N), the kernels' line (within 1e-9 N), the
    OpenSim line, and the last line ``frames_per_s=X ratio=Y``.
    """
    import importlib.util
    import os
    import re

    from shoulder_pin.bench.benchmark import run_benchmark

    lines = run_benchmark(120, naive_frames=30, repeats=1, muscle_count=False, so_frames=12)
    assert re.fullmatch(r"frames_per_s=\d+ ratio=\d+\.\d", lines[-1])
    agreement = next(line for line in lines if line.startswith("agreement on 30 frames"))
    found = re.search(
        r"max \|dF\| = (\S+) N \(all frames.*\), (\S+) N \(solved frames\)", agreement
    )
    assert found and max(float(found[1]), float(found[2])) < 1e-6
    assert "status mismatches = 0" in agreement
    kernels = next(line for line in lines if line.startswith("kernels:"))
    if "not installed" not in kernels:
        assert float(re.search(r"max \|dF\| = (\S+) N", kernels)[1]) < 1e-9
        assert "status mismatches = 0" in kernels
        ratios = next(line for line in lines if line.startswith("  NumPy/numba per stage:"))
        assert re.findall(r"(\w+) \d+\.\d", ratios) == list(STAGES)  # every stage's ratio
    so = next(line for line in lines if line.startswith("OpenSim"))
    if os.environ.get("CI") or importlib.util.find_spec("opensim") is not None:
        assert re.search(r"for 1[12] frames = [\d.,]+ frames/s", so), so


def test_machine_scaling_measures_one_process_and_two():
    """The machine's 1 -> 2 process scaling: both rates measured, efficiency their ratio / 2."""
    from shoulder_pin.bench.machine import machine_scaling

    alone, both, efficiency = machine_scaling(seconds=0.5)
    assert alone > 0 and both > 0
    assert efficiency == both / (2 * alone)
