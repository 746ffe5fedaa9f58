"""YXY Euler angles of the humerus: rotations, body Jacobian J and the paper's projection P = J^T.

Convention (ISB, the paper's section 2.1): the humerus orientation in the fixed frame is
R = Ry(phi) Rx(theta) Ry(psi), with q = (phi, theta, psi). The body-frame angular velocity is
w = J(q) qdot, and the paper's P (Eq. 6) is exactly J(q)^T, mapping a moment expressed in the
humerus frame to generalized forces: Q = P M. det P = -sin(theta): the parameterization is
singular (gimbal lock) at theta = 0 and theta = -pi.

All functions are vectorized over leading axes: q of shape (..., 3) gives matrices (..., 3, 3).
"""

from __future__ import annotations

import numpy as np


def rot_x(angle: np.ndarray | float) -> np.ndarray:
    """Rotation matrices about x, shape (..., 3, 3) for angles of shape (...) [rad]."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([one, zero, zero], -1), np.stack([zero, c, -s], -1), np.stack([zero, s, c], -1)],
        -2,
    )


def rot_y(angle: np.ndarray | float) -> np.ndarray:
    """Rotation matrices about y, shape (..., 3, 3) for angles of shape (...) [rad]."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)],
        -2,
    )


def rot_z(angle: np.ndarray | float) -> np.ndarray:
    """Rotation matrices about z, shape (..., 3, 3) for angles of shape (...) [rad]."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)],
        -2,
    )


def humerus_rotation(q: np.ndarray) -> np.ndarray:
    """Orientation of the humerus in the fixed frame, R = Ry(phi) Rx(theta) Ry(psi).

    Args:
        q: (phi, theta, psi), shape (..., 3) [rad].

    Returns:
        R, shape (..., 3, 3): p_fixed = R @ p_humerus (the product written out entry by entry).
    """
    q = np.asarray(q, dtype=float)
    sf, cf = np.sin(q[..., 0]), np.cos(q[..., 0])
    st, ct = np.sin(q[..., 1]), np.cos(q[..., 1])
    sp, cp = np.sin(q[..., 2]), np.cos(q[..., 2])
    R = np.empty((*q.shape[:-1], 3, 3))
    R[..., 0, 0] = cf * cp - sf * ct * sp
    R[..., 0, 1] = sf * st
    R[..., 0, 2] = cf * sp + sf * ct * cp
    R[..., 1, 0] = st * sp
    R[..., 1, 1] = ct
    R[..., 1, 2] = -st * cp
    R[..., 2, 0] = -sf * cp - cf * ct * sp
    R[..., 2, 1] = cf * st
    R[..., 2, 2] = cf * ct * cp - sf * sp
    return R


def body_jacobian(q: np.ndarray) -> np.ndarray:
    """J(q) with w_body = J qdot (angular velocity of the humerus in its own frame).

    Columns: phi -> Ry(psi)^T Rx(theta)^T e_y, theta -> Ry(psi)^T e_x, psi -> e_y.

    Args:
        q: (phi, theta, psi), shape (..., 3) [rad].

    Returns:
        J, shape (..., 3, 3) [-].
    """
    q = np.asarray(q, dtype=float)
    st, ct = np.sin(q[..., 1]), np.cos(q[..., 1])
    sp, cp = np.sin(q[..., 2]), np.cos(q[..., 2])
    zero, one = np.zeros_like(st), np.ones_like(st)
    col_phi = np.stack([st * sp, ct, -st * cp], -1)
    col_theta = np.stack([cp, zero, sp], -1)
    col_psi = np.stack([zero, one, zero], -1)
    return np.stack([col_phi, col_theta, col_psi], -1)


def body_jacobian_partials(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """dJ/dtheta and dJ/dpsi (J does not depend on phi), each of shape (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    st, ct = np.sin(q[..., 1]), np.cos(q[..., 1])
    sp, cp = np.sin(q[..., 2]), np.cos(q[..., 2])
    zero = np.zeros_like(st)
    d_theta = np.stack(
        [
            np.stack([ct * sp, -st, -ct * cp], -1),
            np.stack([zero] * 3, -1),
            np.stack([zero] * 3, -1),
        ],
        -1,
    )
    d_psi = np.stack(
        [
            np.stack([st * cp, zero, st * sp], -1),
            np.stack([-sp, zero, cp], -1),
            np.stack([zero] * 3, -1),
        ],
        -1,
    )
    return d_theta, d_psi


def body_jacobian_dot(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Time derivative of J along the motion, shape (..., 3, 3) [1/s]."""
    d_theta, d_psi = body_jacobian_partials(q)
    qd = np.asarray(qd, dtype=float)
    return d_theta * qd[..., 1, None, None] + d_psi * qd[..., 2, None, None]


def projection_matrix(q: np.ndarray) -> np.ndarray:
    """The paper's P (Eq. 6) = J(q)^T: Q = P M for a moment M in the humerus frame.

    Args:
        q: (phi, theta, psi), shape (..., 3) [rad].

    Returns:
        P, shape (..., 3, 3) [-]; rows are the phi, theta, psi components.
    """
    return np.swapaxes(body_jacobian(q), -1, -2)


def singularity_measure(q: np.ndarray) -> np.ndarray:
    """|det P| = |sin(theta)|, shape (...): 0 at gimbal lock (theta = 0 or -pi), 1 at best."""
    return np.abs(np.sin(np.asarray(q, dtype=float)[..., 1]))


def body_velocity(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """w_body = J qdot, shape (..., 3) [rad/s]."""
    return np.einsum("...ij,...j->...i", body_jacobian(q), qd)


def body_acceleration(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """dw_body/dt = J qddot + Jdot qdot, shape (..., 3) [rad/s^2]."""
    return np.einsum("...ij,...j->...i", body_jacobian(q), qdd) + np.einsum(
        "...ij,...j->...i", body_jacobian_dot(q, qd), qd
    )


def _quat_mul_xyzw(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        -1,
    )


def euler_to_quaternion_xyzw(q: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w), Pinocchio's order, of R = Ry(phi) Rx(theta) Ry(psi).

    Args:
        q: (phi, theta, psi), shape (..., 3) [rad].

    Returns:
        Quaternions, shape (..., 4).
    """
    q = np.asarray(q, dtype=float)
    half = 0.5 * q
    zero = np.zeros_like(half[..., 0])
    qy_phi = np.stack([zero, np.sin(half[..., 0]), zero, np.cos(half[..., 0])], -1)
    qx_theta = np.stack([np.sin(half[..., 1]), zero, zero, np.cos(half[..., 1])], -1)
    qy_psi = np.stack([zero, np.sin(half[..., 2]), zero, np.cos(half[..., 2])], -1)
    return _quat_mul_xyzw(_quat_mul_xyzw(qy_phi, qx_theta), qy_psi)
