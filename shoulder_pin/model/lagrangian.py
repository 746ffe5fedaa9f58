"""The paper's analytic Lagrangian dynamics (Eq. 1-3), the independent reference for Pinocchio.

T (Eq. 2) = 1/2 w^T I w, with w = J(q) qdot the body angular velocity and
I = diag(I_t + m l^2, I_l, I_t + m l^2) about the joint centre, so T = 1/2 qdot^T M(q) qdot with
M = J^T I J. V (Eq. 3) = m g l (1 - cos theta). Eq. 1 then gives, with Christoffel symbols of M,

    Q_i = sum_j M_ij qddot_j + sum_jk Gamma_ijk qdot_j qdot_k + dV/dq_i.

A point load of mass m_L at distance D along the humeral axis adds m_L D^2 to the transverse
inertia and m_L g D (1 - cos theta) to V. Nothing here uses Pinocchio.
"""

from __future__ import annotations

import numpy as np

from shoulder_pin.model.kinematics import body_jacobian, body_jacobian_partials
from shoulder_pin.model.parameters import ModelParameters


def joint_inertia(params: ModelParameters) -> np.ndarray:
    """Inertia of arm (+ load) about the joint centre in the humerus frame, (3, 3) [kg m^2]."""
    transverse = (
        params.inertia_transverse_kgm2
        + params.arm_mass_kg * params.com_distance_m**2
        + params.load_mass_kg * params.load_distance_m**2
    )
    return np.diag([transverse, params.inertia_longitudinal_kgm2, transverse])


def gravity_lever(params: ModelParameters) -> float:
    """First mass moment m l + m_L D: the first mass moment along the humeral axis [kg m]."""
    return params.arm_mass_kg * params.com_distance_m + params.load_mass_kg * params.load_distance_m


def kinetic_energy_eq2(params: ModelParameters, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Eq. 2 as printed in the paper (with the load added to I_t + m l^2), shape (...) [J]."""
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    Ij = joint_inertia(params)
    it, il = Ij[0, 0], Ij[1, 1]
    th, ps = q[..., 1], q[..., 2]
    dph, dth, dps = qd[..., 0], qd[..., 1], qd[..., 2]
    return 0.5 * (
        it * (dph * np.sin(th) * np.sin(ps) + dth * np.cos(ps)) ** 2
        + il * (dph * np.cos(th) + dps) ** 2
        + it * (dth * np.sin(ps) - dph * np.sin(th) * np.cos(ps)) ** 2
    )


def potential_energy_eq3(params: ModelParameters, q: np.ndarray) -> np.ndarray:
    """Eq. 3, V = m g l (1 - cos theta) (+ the load), shape (...) [J]."""
    q = np.asarray(q, dtype=float)
    return params.gravity_mps2 * gravity_lever(params) * (1.0 - np.cos(q[..., 1]))


def mass_matrix(params: ModelParameters, q: np.ndarray) -> np.ndarray:
    """M(q) = J^T I J, shape (..., 3, 3) [kg m^2]."""
    J = body_jacobian(q)
    return np.swapaxes(J, -1, -2) @ joint_inertia(params) @ J


def generalized_forces_lagrangian(
    params: ModelParameters, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> np.ndarray:
    """Q of Eq. 1 from the closed-form Lagrangian of Eq. 2-3.

    Args:
        params: the model (arm, load, gravity).
        q, qd, qdd: YXY angles and their derivatives, shape (..., 3) [rad, rad/s, rad/s^2].

    Returns:
        Q = (Q_phi, Q_theta, Q_psi), shape (..., 3) [N m]: the generalized forces the muscles
        must provide.
    """
    q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
    Ij = joint_inertia(params)
    J = body_jacobian(q)
    d_theta, d_psi = body_jacobian_partials(q)
    JT = np.swapaxes(J, -1, -2)
    M = JT @ Ij @ J
    zeros = np.zeros_like(M)
    dM = [zeros]  # dM/dphi = 0
    for dJ in (d_theta, d_psi):
        dJT = np.swapaxes(dJ, -1, -2)
        dM.append(dJT @ Ij @ J + JT @ Ij @ dJ)
    dM = np.stack(dM, -1)  # (..., i, j, k) = dM_ij / dq_k
    # Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)
    gamma = 0.5 * (dM + np.swapaxes(dM, -1, -2) - np.moveaxis(dM, -1, -3))
    coriolis = np.einsum("...ijk,...j,...k->...i", gamma, qd, qd)
    gravity = np.zeros_like(q)
    gravity[..., 1] = params.gravity_mps2 * gravity_lever(params) * np.sin(q[..., 1])
    return np.einsum("...ij,...j->...i", M, qdd) + coriolis + gravity
