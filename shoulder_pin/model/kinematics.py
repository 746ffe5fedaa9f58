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


def _rotation(angle: np.ndarray | float, axis: int) -> np.ndarray:
    """Rotation matrices about coordinate ``axis`` (0 x, 1 y, 2 z), shape (..., 3, 3) [rad]."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((*a.shape, 3, 3))
    u, v = (axis + 1) % 3, (axis + 2) % 3  # the plane turned: u -> v
    R[..., axis, axis] = 1.0
    R[..., u, u] = c
    R[..., v, v] = c
    R[..., u, v] = -s
    R[..., v, u] = s
    return R


def rot_x(angle: np.ndarray | float) -> np.ndarray:
    """Rotation matrices about x, shape (..., 3, 3) for angles of shape (...) [rad]."""
    return _rotation(angle, 0)


def rot_y(angle: np.ndarray | float) -> np.ndarray:
    """Rotation matrices about y, shape (..., 3, 3) for angles of shape (...) [rad]."""
    return _rotation(angle, 1)


def rot_z(angle: np.ndarray | float) -> np.ndarray:
    """Rotation matrices about z, shape (..., 3, 3) for angles of shape (...) [rad]."""
    return _rotation(angle, 2)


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
    """w_body = J qdot, shape (..., 3) [rad/s] (the product written out component by component)."""
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    st, ct = np.sin(q[..., 1]), np.cos(q[..., 1])
    sp, cp = np.sin(q[..., 2]), np.cos(q[..., 2])
    w = np.empty(np.broadcast_shapes(q.shape, qd.shape))
    w[..., 0] = st * sp * qd[..., 0] + cp * qd[..., 1]
    w[..., 1] = ct * qd[..., 0] + qd[..., 2]
    w[..., 2] = -st * cp * qd[..., 0] + sp * qd[..., 1]
    return w


def body_acceleration(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """dw_body/dt = J qddot + Jdot qdot, shape (..., 3) [rad/s^2] (written out by component)."""
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    st, ct = np.sin(q[..., 1]), np.cos(q[..., 1])
    sp, cp = np.sin(q[..., 2]), np.cos(q[..., 2])
    d0, d1, d2 = qd[..., 0], qd[..., 1], qd[..., 2]
    dw = body_velocity(q, qdd)
    # Jdot qdot: the phi column moves with theta and psi, the theta column with psi (absurd
    # velocities overflow quietly: the pipeline names the frame whose moments are not finite)
    with np.errstate(over="ignore", invalid="ignore"):
        dw[..., 0] += (d1 * ct * sp + d2 * st * cp) * d0 - d2 * sp * d1
        dw[..., 1] += -d1 * st * d0
        dw[..., 2] += (-d1 * ct * cp + d2 * st * sp) * d0 + d2 * cp * d1
    return dw


def euler_to_quaternion_xyzw(q: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w), Pinocchio's order, of R = Ry(phi) Rx(theta) Ry(psi).

    Args:
        q: (phi, theta, psi), shape (..., 3) [rad].

    Returns:
        Quaternions, shape (..., 4).
    """
    q = np.asarray(q, dtype=float)
    half = 0.5 * q
    sa, ca = np.sin(half[..., 0]), np.cos(half[..., 0])
    sb, cb = np.sin(half[..., 1]), np.cos(half[..., 1])
    sc, cc = np.sin(half[..., 2]), np.cos(half[..., 2])
    # qy(phi) qx(theta) = (ca sb, sa cb, -sa sb, ca cb), then times qy(psi) = (0, sc, 0, cc)
    px, py, pz, pw = ca * sb, sa * cb, -sa * sb, ca * cb
    out = np.empty((*q.shape[:-1], 4))
    out[..., 0] = px * cc - pz * sc
    out[..., 1] = pw * sc + py * cc
    out[..., 2] = px * sc + pz * cc
    out[..., 3] = pw * cc - py * sc
    return out
