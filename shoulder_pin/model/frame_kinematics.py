"""The kinematics of every frame at once, each sine and cosine taken once.

:func:`frame_kinematics` gives what the pipeline needs of the angles and their derivatives before
the dynamics and the geometry: the body velocity and acceleration, the quaternion (Pinocchio's
order), the humerus rotation R, the projection P, the centre of mass's acceleration and the
glenoid frame. These are the expressions of the reference functions
(:func:`~.kinematics.body_velocity`, :func:`~.kinematics.body_acceleration`,
:func:`~.kinematics.euler_to_quaternion_xyzw`, :func:`~.kinematics.humerus_rotation`,
:func:`~.kinematics.projection_matrix`,
:meth:`ArmModel.com_acceleration_body <shoulder_pin.model.arm.ArmModel.com_acceleration_body>`,
:func:`~.glenoid.glenoid_frame`), in the same order, on contiguous per-frame arrays and with the
sines and cosines shared: each of those functions takes its own (a float64 sine costs about
20 ns here, NumPy has no vectorized one on this CPU). The tests hold the two equal.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shoulder_pin.model.kinematics import rot_x, rot_y


@dataclasses.dataclass(frozen=True, eq=False)
class FrameKinematics:
    """The kinematics of each frame (fixed frame unless said).

    Attributes:
        w: body angular velocity, (n, 3) [rad/s] (humerus frame).
        dw: its time derivative, (n, 3) [rad/s^2].
        quat: the humerus orientation as unit quaternions (x, y, z, w), (n, 4).
        R: the humerus rotation, (n, 3, 3): p_fixed = R p_humerus.
        P: the projection of Eq. 6, (n, 3, 3) [-].
        com_acceleration: R (dw x c + w x (w x c)), (n, 3) [m/s^2] (c the arm's centre of mass),
            or None (not asked for).
        glenoid: the glenoid frame, (n, 3, 3): columns anterior, superior, outward normal.
    """

    w: np.ndarray
    dw: np.ndarray
    quat: np.ndarray
    R: np.ndarray
    P: np.ndarray
    com_acceleration: np.ndarray | None
    glenoid: np.ndarray


def frame_kinematics(
    params, com_humerus_m: np.ndarray | None, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> FrameKinematics:
    """The kinematics of every frame (see :class:`FrameKinematics`).

    Args:
        params: the model (:class:`~shoulder_pin.model.parameters.ModelParameters`: the rhythm
            and the glenoid's tilts).
        com_humerus_m: the rigid arm's centre of mass in the humerus frame, (3,) [m]; None: no
            ``com_acceleration`` (the segmented arm's comes from its RNEA).
        q, qd, qdd: angles, velocities, accelerations, each (n, 3) [rad, rad/s, rad/s^2].
    """
    q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
    n = q.shape[0]
    angles = np.empty((7, n))
    angles[:3] = q.T
    np.multiply(q.T, 0.5, out=angles[3:6])
    np.multiply(q[:, 1], params.scapular_ratio, out=angles[6])
    S, C = np.sin(angles), np.cos(angles)
    sf, st, sp, sa, sb, sc, sk = S
    cf, ct, cp, ca, cb, cc, ck = C
    d0, d1, d2 = qd.T
    a0, a1, a2 = qdd.T
    w = np.empty((n, 3))
    w[:, 0] = w0 = st * sp * d0 + cp * d1
    w[:, 1] = w1 = ct * d0 + d2
    w[:, 2] = w2 = -st * cp * d0 + sp * d1
    dw = np.empty((n, 3))
    with np.errstate(over="ignore", invalid="ignore"):  # the pipeline names such frames
        dw[:, 0] = e0 = st * sp * a0 + cp * a1 + ((d1 * ct * sp + d2 * st * cp) * d0 - d2 * sp * d1)
        dw[:, 1] = e1 = ct * a0 + a2 + -d1 * st * d0
        dw[:, 2] = e2 = (
            -st * cp * a0 + sp * a1 + ((-d1 * ct * cp + d2 * st * sp) * d0 + d2 * cp * d1)
        )
    px, py, pz, pw = ca * sb, sa * cb, -sa * sb, ca * cb
    quat = np.empty((n, 4))
    quat[:, 0], quat[:, 1] = px * cc - pz * sc, pw * sc + py * cc
    quat[:, 2], quat[:, 3] = px * sc + pz * cc, pw * cc - py * sc
    rows = (
        (cf * cp - sf * ct * sp, sf * st, cf * sp + sf * ct * cp),
        (st * sp, ct, -st * cp),
        (-sf * cp - cf * ct * sp, cf * st, cf * ct * cp - sf * sp),
    )
    R, P = np.empty((n, 3, 3)), np.zeros((n, 3, 3))
    for i, row in enumerate(rows):
        for k, entry in enumerate(row):
            R[:, i, k] = entry
            if i == 1:
                P[:, 0, k] = entry  # P's first row is R's second
    P[:, 1, 0], P[:, 1, 2], P[:, 2, 1] = cp, sp, 1.0
    acc = None
    if com_humerus_m is not None:  # absurd velocities overflow quietly here too (see dw)
        c = np.asarray(com_humerus_m, dtype=float)
        acc = np.empty((n, 3))
        with np.errstate(over="ignore", invalid="ignore"):
            ux, uy, uz = w1 * c[2] - w2 * c[1], w2 * c[0] - w0 * c[2], w0 * c[1] - w1 * c[0]
            ax = e1 * c[2] - e2 * c[1] + w1 * uz - w2 * uy
            ay = e2 * c[0] - e0 * c[2] + w2 * ux - w0 * uz
            az = e0 * c[1] - e1 * c[0] + w0 * uy - w1 * ux
            for i, (r0, r1, r2) in enumerate(rows):
                acc[:, i] = r0 * ax + r1 * ay + r2 * az
    G0 = rot_x(params.glenoid_inferior_tilt_rad) @ rot_y(-params.glenoid_posterior_tilt_rad)
    G = np.empty((n, 3, 3))  # Rx(k theta) G0, entry by entry
    for i in range(3):
        G[:, 0, i] = G0[0, i]
        G[:, 1, i] = ck * G0[1, i] - sk * G0[2, i]
        G[:, 2, i] = sk * G0[1, i] + ck * G0[2, i]
    return FrameKinematics(w=w, dw=dw, quat=quat, R=R, P=P, com_acceleration=acc, glenoid=G)
