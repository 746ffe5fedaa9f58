"""Glenohumeral stability in the pipeline: the border as a constraint (exact) or a penalty."""

from __future__ import annotations

import numpy as np
import pytest
from soc_reference import soc_reference

from shoulder_pin.model.glenoid import glenoid_components
from shoulder_pin.model.joint_reaction import params_glenoid_frame
from shoulder_pin.paper.cases import MOVEMENTS
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.paper.stability import MODES, render_stability_section, stability_study
from shoulder_pin.pipeline import analyze, motion_slice

N_FRAMES = 60


@pytest.fixture(scope="module")
def rotation():
    return builtin_motion("slow-abduction-rotation", N_FRAMES)


@pytest.fixture(scope="module")
def free(params, rotation):
    return analyze(rotation, params)


def _shear_N(res):
    """|R_t| per frame [N]: the shear of R on the glenoid plane."""
    comp = glenoid_components(res.R, params_glenoid_frame(res.params, res.motion.q))
    return np.hypot(comp[:, 1], comp[:, 2])


@pytest.mark.parametrize("shape", ["circle", "ellipse"])
def test_a_wide_border_changes_nothing(params, rotation, free, shape):
    """With a border wider than every solved frame's direction, the forces are the free ones.

    (The first frames, arm hanging, have the reaction almost perpendicular to the glenoid
    normal: the slice starts where the free reaction is within 80 deg of it.)
    """
    start = int(np.argmax(free.glenoid.angle_rad < np.radians(80.0)))
    part = motion_slice(rotation, start, rotation.n_frames)
    base = analyze(part, params)
    solved = base.status == "solved"
    half = np.degrees(base.glenoid.angle_rad[solved].max()) + 1.0
    over = {"stability.mode": "constraint", "stability.shape": shape}
    over |= {f"stability.half_angle{s}_deg": half for s in ("", "_si", "_ap")}
    res = analyze(part, params.with_overrides(over))
    assert np.array_equal(res.status, base.status)
    assert np.array_equal(res.F[solved], base.F[solved])
    assert np.all(res.cone.n_cuts == 0)


@pytest.mark.parametrize("shape", ["circle", "ellipse"])
def test_a_binding_border_holds_and_equals_the_independent_cone_solve(
    params, rotation, free, shape
):
    """Every solved frame lies within the border to 1e-3 deg; F equals Clarabel's within 0.1 N.

    The default borders bind (some free frames lie outside them), so the cuts do work here.
    """
    p = params.with_overrides({"stability.mode": "constraint", "stability.shape": shape})
    res = analyze(rotation, p)
    free_margin = free.glenoid_measures_for(p.stability).margin_rad
    assert np.any((free.status == "solved") & (free_margin < 0)), "the border should bind"
    solved = res.status == "solved"
    assert solved.sum() > N_FRAMES // 2
    assert np.degrees(res.glenoid.margin_rad[solved]).min() >= -1e-3
    F_ref, feasible = soc_reference(res)
    assert np.array_equal(solved, feasible), "solved exactly where the cone problem is feasible"
    assert np.max(np.abs(res.F[solved] - F_ref[solved])) < 0.1
    assert np.all(res.status[~feasible] != "solved")
    # the moment is produced on every solved frame
    assert np.max(res.recruitment.residual_norm_Nm[solved]) < 1e-6


def test_infeasible_frames_are_flagged_with_best_effort_and_violation(params, rotation, free):
    """A border too narrow for the bounded forces: those frames are infeasible, never solved.

    Each such frame (solved without the border) keeps the moment, and reports its violation as a
    negative margin; the independent solve finds no force for it either.
    """
    p = params.with_overrides({"stability.mode": "constraint", "stability.half_angle_deg": 6.0})
    res = analyze(rotation, p)
    ci = res.cone.cone_infeasible
    assert ci.any()
    assert np.all(res.status[ci] == "infeasible")
    assert np.all(res.glenoid.margin_rad[ci] < 0)
    assert np.max(res.recruitment.residual_norm_Nm[ci]) < 1e-6
    _, feasible = soc_reference(res)
    assert not np.any(feasible & (res.status != "solved"))
    assert not np.any(~feasible & (res.status == "solved"))
    summary = res.summary()
    assert summary.n_unstable == int(ci.sum())
    assert "border" in str(res.unsolved_error())


def test_penalty_weight_to_zero_gives_the_unconstrained_answer(params, rotation, free):
    """As the penalty weight goes to 0 the forces tend to the paper's (mode off)."""
    solved = free.status == "solved"
    scale = free.F[solved].max()
    gaps = []
    for w in (1e-2, 1e-4, 1e-6):
        p = params.with_overrides({"stability.mode": "penalty", "stability.penalty_weight": w})
        res = analyze(rotation, p)
        assert np.array_equal(res.status, free.status)
        gaps.append(np.max(np.abs(res.F[solved] - free.F[solved])))
    assert gaps[-1] < 1e-6 * scale
    assert gaps[0] >= gaps[1] >= gaps[2]


def test_a_growing_penalty_weight_drives_the_shear_down(params, rotation, free):
    """The shear on every solved frame does not grow with the weight, and falls overall."""
    solved = free.status == "solved"
    shear = [_shear_N(free)[solved]]
    for w in (0.1, 1.0, 10.0, 100.0):
        p = params.with_overrides({"stability.mode": "penalty", "stability.penalty_weight": w})
        res = analyze(rotation, p)
        assert np.array_equal(res.status == "solved", solved)
        shear.append(_shear_N(res)[solved])
    shear = np.array(shear)
    slack = 1e-6 * shear.max()
    assert np.all(np.diff(shear, axis=0) <= slack)
    assert shear[-1].sum() < 0.5 * shear[0].sum()


def test_the_results_table_carries_the_stability_columns(free):
    """The table has the angles, ratio and margin, consistent with R_glenoid_angle_deg."""
    cols = free.columns()
    for name in ("R_glenoid_si_deg", "R_glenoid_ap_deg", "stability_ratio", "stability_margin_deg"):
        assert name in cols and cols[name].shape == (free.n_frames,)
    compress = np.cos(np.radians(cols["R_glenoid_angle_deg"])) > 0
    ratio = np.hypot(
        np.tan(np.radians(cols["R_glenoid_si_deg"])), np.tan(np.radians(cols["R_glenoid_ap_deg"]))
    )
    assert np.allclose(cols["stability_ratio"][compress], ratio[compress], rtol=1e-9)


def test_the_report_section_compares_the_modes_on_every_movement(params):
    """The stability study runs each movement in each mode; constrained rows hold the border."""
    study = stability_study(params, 30)
    assert set(study["movements"]) == set(MOVEMENTS)
    text = "\n".join(render_stability_section(study))
    for name in MOVEMENTS:
        rows = study["movements"][name]
        assert set(rows) == set(MODES)
        for mode in ("circle", "ellipse"):
            r = rows[mode]
            assert r["n_within_border"] >= r["n_solved"]
            assert r["n_solved"] + r["n_infeasible"] <= r["n_frames"]
            assert f"| {name} | {mode} |" in text
        half = study["border"]["half_angle_deg"]
        assert rows["circle"]["max_angle_solved_deg"] <= half + 1e-3
