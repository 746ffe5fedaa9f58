"""Tests of shoulder_pin.model.frame_kinematics: every frame's kinematics, the sines shared.

The reference functions it stands for (body velocity and acceleration, quaternion, rotation,
projection, centre-of-mass acceleration, glenoid frame) are tested against Pinocchio and finite
differences in test_arm_model, test_euler and test_glenoid; this one must give their numbers.
"""

from __future__ import annotations

import numpy as np

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.frame_kinematics import frame_kinematics
from shoulder_pin.model.joint_reaction import params_glenoid_frame
from shoulder_pin.model.kinematics import (
    body_acceleration,
    body_velocity,
    euler_to_quaternion_xyzw,
    humerus_rotation,
    projection_matrix,
)
from shoulder_pin.model.parameters import load_parameters
from shoulder_pin.paper.movements import builtin_motion


def _assert_same_as_the_references(params, arm, q, qd, qdd):
    kin = frame_kinematics(params, arm.com_humerus_m, q, qd, qdd)
    w, dw, R = body_velocity(q, qd), body_acceleration(q, qd, qdd), humerus_rotation(q)
    references = {
        "w": w,
        "dw": dw,
        "quat": euler_to_quaternion_xyzw(q),
        "R": R,
        "P": projection_matrix(q),
        "com_acceleration": arm.com_acceleration_body(R, w, dw),
        "glenoid": params_glenoid_frame(params, q),
    }
    for name, ref in references.items():
        got = getattr(kin, name)
        assert got.shape == ref.shape, name
        scale = max(float(np.max(np.abs(ref))), 1e-300)
        assert np.max(np.abs(got - ref)) <= 1e-15 * scale, name
    assert frame_kinematics(params, None, q, qd, qdd).com_acceleration is None


def test_frame_kinematics_equal_the_reference_functions_on_random_states():
    """On 3 000 random states (two rhythms, two glenoid tilts) each field is its reference's."""
    rng = np.random.default_rng(11)
    n = 3000
    q = np.column_stack(
        [rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, 0.0, n), rng.uniform(-2, 2, n)]
    )
    qd, qdd = rng.normal(scale=3.0, size=(n, 3)), rng.normal(scale=30.0, size=(n, 3))
    base = load_parameters()
    other = {"rhythm.scapular_ratio": 1 / 3, "reaction.glenoid_inferior_tilt_deg": 12.0}
    for params in (base, base.with_overrides(other)):
        _assert_same_as_the_references(params, ArmModel(params), q, qd, qdd)


def test_frame_kinematics_equal_the_references_on_the_paper_movement():
    """On the slow abduction with rotation each field is its reference's; R is a rotation."""
    params = load_parameters()
    motion = builtin_motion("slow-abduction-rotation", n_frames=500)
    _assert_same_as_the_references(params, ArmModel(params), motion.q, motion.qd, motion.qdd)
    R = frame_kinematics(params, None, motion.q, motion.qd, motion.qdd).R
    assert np.max(np.abs(np.einsum("nki,nkj->nij", R, R) - np.eye(3))) < 1e-14
