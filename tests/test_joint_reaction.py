"""Tests of the joint reaction (Eq. 18) against an independent Newton-Euler computation."""

from __future__ import annotations

import numpy as np
import pytest

from shoulder_pin.model.joint_reaction import angle_to_glenoid_deg, glenoid_normal
from shoulder_pin.model.kinematics import body_acceleration, body_velocity, humerus_rotation
from shoulder_pin.model.lagrangian import joint_inertia
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.paper.movements import builtin_motion, static_pose
from shoulder_pin.pipeline import analyze


@pytest.fixture(scope="module", params=[0.0, 2.0])
def fast(request, params):
    p = params.with_overrides({"load.mass_kg": request.param})
    return analyze(builtin_motion("fast-abduction", 60), p)


def _newton_euler(res):
    """Linear and angular momentum balance of the arm written from scratch (fixed frame)."""
    p, mo = res.params, res.motion
    m = p.arm_mass_kg + p.load_mass_kg
    c_body = np.array(
        [0.0, -(p.arm_mass_kg * p.com_distance_m + p.load_mass_kg * p.load_distance_m) / m, 0.0]
    )
    Rh = humerus_rotation(mo.q)
    w = body_velocity(mo.q, mo.qd)
    dw = body_acceleration(mo.q, mo.qd, mo.qdd)
    a_body = np.cross(dw, c_body) + np.cross(w, np.cross(w, c_body))
    a = np.einsum("nij,nj->ni", Rh, a_body)
    paths = muscle_paths(p, mo.q)
    side = paths.force_directions(p.force_side)
    F_vec = np.einsum("nm,nmi->nmi", res.F, side)
    R = m * a - m * p.gravity_vector - F_vec.sum(axis=1)
    # angular: Rh (I dw + w x I w) = sum (contact x F) + (c x m g); R passes through the centre
    Ij = joint_inertia(p)
    lhs = np.einsum("nij,nj->ni", Rh, dw @ Ij + np.cross(w, w @ Ij))
    contact = np.where(paths.wrapped[..., None], paths.wrap.tangent_origin, paths.wrap.insertion)
    if p.force_side == "insertion":
        contact = paths.wrap.insertion
    moment = np.cross(contact, F_vec).sum(axis=1) + np.cross(
        np.einsum("nij,j->ni", Rh, c_body), m * p.gravity_vector
    )
    return R, lhs, moment


def test_reaction_equals_newton_euler(fast):
    """R of Eq. 18 equals m a - m g - sum F_i d_i computed independently of Pinocchio."""
    R, _, _ = _newton_euler(fast)
    assert np.max(np.abs(fast.R - R)) < 1e-8


def test_angular_momentum_balance_about_the_joint(fast):
    """On solved frames the recruited forces, on their lines, balance the angular momentum change.

    (With 2 kg the final deceleration of the fast movement has infeasible frames: no bounded
    forces balance it, and their residual is reported instead.)
    """
    _, lhs, moment = _newton_euler(fast)
    solved = fast.status == "solved"
    assert solved.sum() >= fast.n_frames // 2
    assert np.max(np.abs(lhs - moment)[solved]) < 1e-7
    bad = ~solved
    if bad.any():
        gap = np.linalg.norm(lhs - moment, axis=1)[bad]
        assert gap == pytest.approx(fast.recruitment.residual_norm_Nm[bad], rel=1e-6)


def test_insertion_side_changes_r_but_not_the_moment(params):
    """Using the insertion-side directions in Eq. 18 changes R (the choice matters) but not M."""
    mo = builtin_motion("slow-abduction", 40)
    a = analyze(mo, params)
    b = analyze(mo, params.with_overrides({"reaction.force_side": "insertion"}))
    assert np.allclose(a.F, b.F)
    assert np.max(np.abs(a.R_bw_pct - b.R_bw_pct)) > 1.0
    _, lhs, moment = _newton_euler(b)
    assert np.max(np.abs(lhs - moment)) < 1e-7


def test_hanging_arm_reaction_is_its_weight(params):
    """At rest, arm hanging with no muscle force needed, R supports the weight: m g upward."""
    res = analyze(static_pose(0.0), params)
    muscle_sum = np.einsum(
        "nm,nmi->ni", res.F, muscle_paths(params, res.motion.q).force_directions("origin")
    )
    assert res.R[0] + muscle_sum[0] == pytest.approx([0.0, 37.5, 0.0], abs=1e-9)


def test_glenoid_normal_and_angle(params):
    """The glenoid normal is lateral, tilted 5 deg down and back, and turns with the scapula.

    A reaction along it has angle 0.
    """
    n0 = glenoid_normal(params, np.zeros((1, 3)))[0]
    assert n0[2] > 0.99 and n0[1] < 0 and n0[0] < 0
    assert np.degrees(np.arcsin(-n0[1])) == pytest.approx(5.0, abs=0.1)
    n90 = glenoid_normal(params, np.array([[0.0, -np.pi / 2, 0.0]]))[0]
    turn = np.pi / 2 * params.scapular_ratio  # Rx(k theta): keeps x, turns (y, z)
    expected = n0[0] ** 2 + (n0[1] ** 2 + n0[2] ** 2) * np.cos(turn)
    assert np.dot(n0, n90) == pytest.approx(expected, abs=1e-12)
    assert angle_to_glenoid_deg(n0[None] * 100, n0[None])[0] == pytest.approx(0.0, abs=1e-6)
