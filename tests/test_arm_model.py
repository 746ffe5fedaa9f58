"""Tests of the Pinocchio arm against the paper's analytic Lagrangian (Eq. 1-3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shoulder_pin.errors import ModelFileError
from shoulder_pin.model.arm import ArmModel, urdf_string
from shoulder_pin.model.kinematics import (
    body_acceleration,
    body_jacobian,
    humerus_rotation,
    projection_matrix,
)
from shoulder_pin.model.lagrangian import (
    generalized_forces_lagrangian,
    kinetic_energy_eq2,
    mass_matrix,
    potential_energy_eq3,
)

URDF_FILE = Path(__file__).resolve().parents[1] / "urdf" / "shoulder_arm.urdf"
rng = np.random.default_rng(3)


def _random_states(n=200):
    n = max(n, 60)
    q = rng.uniform(-np.pi, np.pi, (n, 3))
    # include gimbal-lock neighbourhoods: theta near 0 and near -pi
    q[:20, 1] = rng.normal(scale=1e-7, size=20)
    q[20:40, 1] = -np.pi + rng.normal(scale=1e-7, size=20)
    q[40, 1] = 0.0
    return q, rng.normal(scale=2.0, size=(n, 3)), rng.normal(scale=20.0, size=(n, 3))


@pytest.mark.parametrize("load_kg", [0.0, 2.0])
def test_rnea_equals_lagrangian(params, load_kg):
    """RNEA on the Euler chain equals Q of Eq. 1-3 to 1e-9 N m, theta near 0 and -pi included."""
    p = params.with_overrides({"load.mass_kg": load_kg})
    arm = ArmModel(p)
    q, qd, qdd = _random_states()
    Q = arm.generalized_forces(q, qd, qdd)
    assert np.max(np.abs(Q - generalized_forces_lagrangian(p, q, qd, qdd))) < 1e-9


def test_spherical_moments_mapped_by_p_equal_q(params, arm):
    """The spherical joint's body moments M give the same Q through Q = P M."""
    q, qd, qdd = _random_states()
    M = arm.body_moments(q, qd, qdd)
    Q = np.einsum("nij,nj->ni", projection_matrix(q), M)
    assert np.max(np.abs(Q - generalized_forces_lagrangian(params, q, qd, qdd))) < 1e-9


def test_body_moments_are_euler_equations(params, arm):
    """M = I dw/dt + w x I w - c x m g (body frame): the Newton-Euler moment about the joint."""
    from shoulder_pin.model.lagrangian import joint_inertia

    q, qd, qdd = _random_states(50)
    J = body_jacobian(q)
    w = np.einsum("nij,nj->ni", J, qd)
    dw = body_acceleration(q, qd, qdd)
    Ij = joint_inertia(params)
    g_body = np.einsum("nji,j->ni", humerus_rotation(q), params.gravity_vector)
    c = np.array([0.0, -params.com_distance_m, 0.0])
    M = dw @ Ij + np.cross(w, w @ Ij) - np.cross(c, params.arm_mass_kg * g_body)
    assert np.max(np.abs(arm.body_moments(q, qd, qdd) - M)) < 1e-10


def test_kinetic_energy_eq2_is_the_mass_matrix_form(params):
    """Eq. 2 as printed equals 1/2 qdot^T M(q) qdot with M = J^T I J."""
    q, qd, _ = _random_states()
    T = 0.5 * np.einsum("ni,nij,nj->n", qd, mass_matrix(params, q), qd)
    assert np.max(np.abs(T - kinetic_energy_eq2(params, q, qd))) < 1e-12


def test_lagrangian_q_by_finite_differences_of_the_energies(params):
    """Eq. 1 evaluated by finite differences of Eq. 2-3 equals the closed form."""
    q, qd, qdd = (a[:30] for a in _random_states())
    h = 1e-5

    def dL_dqd(qq, vv):
        out = np.zeros_like(qq)
        for i in range(3):
            e = np.zeros(3)
            e[i] = h
            out[:, i] = (
                kinetic_energy_eq2(params, qq, vv + e) - kinetic_energy_eq2(params, qq, vv - e)
            ) / (2 * h)
        return out

    ddt = (
        dL_dqd(q + h * qd + 0.5 * h**2 * qdd, qd + h * qdd)
        - dL_dqd(q - h * qd + 0.5 * h**2 * qdd, qd - h * qdd)
    ) / (2 * h)
    dL_dq = np.zeros_like(q)
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        Lp = kinetic_energy_eq2(params, q + e, qd) - potential_energy_eq3(params, q + e)
        Lm = kinetic_energy_eq2(params, q - e, qd) - potential_energy_eq3(params, q - e)
        dL_dq[:, i] = (Lp - Lm) / (2 * h)
    Q_fd = ddt - dL_dq
    assert np.max(np.abs(Q_fd - generalized_forces_lagrangian(params, q, qd, qdd))) < 1e-4


def test_gravity_moment_at_90_degrees(arm):
    """At theta = -90 deg at rest the muscles must supply Q_theta = -m g d = -12.0 N m (y up)."""
    Q = arm.generalized_forces(np.array([0.0, -np.pi / 2, 0.0]), np.zeros(3), np.zeros(3))
    assert Q == pytest.approx([0.0, -12.0, 0.0], abs=1e-9)
    assert tuple(arm.euler_model.gravity.linear) == pytest.approx((0.0, -9.81, 0.0))


def test_load_in_the_hand(params):
    """2 kg at D adds 2 g D sin(theta) to the gravity moment and m_L D^2 to the inertia."""
    p = params.with_overrides({"load.mass_kg": 2.0, "load.distance_m": 0.6})
    arm = ArmModel(p)
    Q = arm.generalized_forces(np.array([0.0, -np.pi / 4, 0.0]), np.zeros(3), np.zeros(3))
    assert Q[1] == pytest.approx(-(37.5 * 0.32 + 2 * 9.81 * 0.6) * np.sin(np.pi / 4))
    assert arm.mass_kg == pytest.approx(37.5 / 9.81 + 2.0)


def test_com_acceleration_by_finite_differences(params, arm):
    """Pinocchio's centre-of-mass acceleration equals d2/dt2 of R(q(t)) c by central differences."""
    q, qd, qdd = (a[40:60] for a in _random_states())
    h = 1e-4
    c = np.array([0.0, -params.com_distance_m, 0.0])

    def pos(t):
        return humerus_rotation(q + t * qd + 0.5 * t**2 * qdd) @ c

    fd = (pos(h) - 2 * pos(0.0) + pos(-h)) / h**2
    assert np.max(np.abs(arm.com_acceleration(q, qd, qdd) - fd)) < 1e-5


def test_shipped_urdf_is_the_generated_one(params):
    """urdf/shoulder_arm.urdf is exactly what urdf_string(default parameters) generates."""
    assert URDF_FILE.read_text() == urdf_string(params)


def test_shipped_urdf_loads_to_the_same_dynamics(params, arm):
    """Loading the shipped URDF file gives the same Q as the generated model."""
    from_file = ArmModel(params, URDF_FILE)
    q, qd, qdd = _random_states(20)
    assert np.array_equal(
        from_file.generalized_forces(q, qd, qdd), arm.generalized_forces(q, qd, qdd)
    )


def test_bad_urdf_is_a_model_file_error(params, tmp_path):
    """A URDF whose joints are not the YXY chain raises ModelFileError naming the file."""
    bad = tmp_path / "bad.urdf"
    bad.write_text(urdf_string(params).replace('axis xyz="1 0 0"', 'axis xyz="0 0 1"'))
    with pytest.raises(ModelFileError, match=r"bad\.urdf.*elevation"):
        ArmModel(params, bad)
    with pytest.raises(ModelFileError, match="cannot read"):
        ArmModel(params, tmp_path / "missing.urdf")
