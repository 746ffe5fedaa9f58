"""Tests of the YXY Euler kinematics: R, J, P = J^T, and the quaternion."""

from __future__ import annotations

import numpy as np
import pytest

from shoulder_pin.model.kinematics import (
    body_acceleration,
    body_jacobian,
    body_jacobian_dot,
    euler_to_quaternion_xyzw,
    humerus_rotation,
    projection_matrix,
    rot_x,
    rot_y,
    singularity_measure,
)

rng = np.random.default_rng(7)
Q_RANDOM = rng.uniform(-np.pi, np.pi, (50, 3))


def _skew_inv(S):
    return np.stack([S[..., 2, 1], S[..., 0, 2], S[..., 1, 0]], -1)


def test_rotation_order_is_y_x_y():
    """R = Ry(phi) Rx(theta) Ry(psi) and the humeral axis -y goes lateral for theta < 0."""
    q = Q_RANDOM[0]
    assert humerus_rotation(q) == pytest.approx(rot_y(q[0]) @ rot_x(q[1]) @ rot_y(q[2]))
    down = humerus_rotation(np.array([0.0, -np.pi / 2, 0.0])) @ np.array([0.0, -1.0, 0.0])
    assert down == pytest.approx([0.0, 0.0, 1.0])


def test_body_jacobian_matches_rotation_derivative():
    """[w]x = R^T dR/dt by central differences equals J qdot (body angular velocity)."""
    qd = rng.normal(size=Q_RANDOM.shape)
    h = 1e-6
    dR = (humerus_rotation(Q_RANDOM + h * qd) - humerus_rotation(Q_RANDOM - h * qd)) / (2 * h)
    w_fd = _skew_inv(np.swapaxes(humerus_rotation(Q_RANDOM), -1, -2) @ dR)
    w = np.einsum("nij,nj->ni", body_jacobian(Q_RANDOM), qd)
    assert np.max(np.abs(w - w_fd)) < 1e-8


def test_projection_is_eq6_and_its_determinant():
    """P equals Eq. 6 as printed, P = J^T, and det P = -sin(theta)."""
    _, th, ps = Q_RANDOM.T
    P6 = np.stack(
        [
            np.stack([np.sin(th) * np.sin(ps), np.cos(th), -np.sin(th) * np.cos(ps)], -1),
            np.stack([np.cos(ps), 0 * th, np.sin(ps)], -1),
            np.stack([0 * th, 1 + 0 * th, 0 * th], -1),
        ],
        -2,
    )
    P = projection_matrix(Q_RANDOM)
    assert np.max(np.abs(P - P6)) < 1e-15
    assert np.max(np.abs(P - np.swapaxes(body_jacobian(Q_RANDOM), -1, -2))) == 0.0
    assert np.linalg.det(P) == pytest.approx(-np.sin(th), abs=1e-12)
    assert singularity_measure(np.array([0.3, 0.0, 1.0])) == 0.0


def test_jacobian_dot_by_finite_differences():
    """Jdot along a motion equals (J(q + h qd) - J(q - h qd)) / 2h; wdot = J qdd + Jdot qd."""
    qd = rng.normal(size=Q_RANDOM.shape)
    qdd = rng.normal(size=Q_RANDOM.shape)
    h = 1e-6
    fd = (body_jacobian(Q_RANDOM + h * qd) - body_jacobian(Q_RANDOM - h * qd)) / (2 * h)
    assert np.max(np.abs(body_jacobian_dot(Q_RANDOM, qd) - fd)) < 1e-8

    # w(t) along q(t) = q + t qd + t^2/2 qdd: dw/dt at t = 0
    def w_at(t):
        qt = Q_RANDOM + t * qd + 0.5 * t**2 * qdd
        return np.einsum("nij,nj->ni", body_jacobian(qt), qd + t * qdd)

    fd_w = (w_at(h) - w_at(-h)) / (2 * h)
    assert np.max(np.abs(body_acceleration(Q_RANDOM, qd, qdd) - fd_w)) < 1e-7


def test_quaternion_represents_the_rotation():
    """The (x, y, z, w) quaternion gives the same rotation matrix as R(q)."""
    x, y, z, w = np.moveaxis(euler_to_quaternion_xyzw(Q_RANDOM), -1, 0)
    Rq = np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )
    assert np.max(np.abs(Rq - humerus_rotation(Q_RANDOM))) < 1e-14
