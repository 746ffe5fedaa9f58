"""Moment arms: B (humerus frame), the projection P = J^T and W = P B (Eq. 4-6).

B's column i is the moment about the joint centre of muscle i per unit tension, r_i x d_i (Eq. 4),
computed on the humerus (at the insertion, plus the contact force on an off-centre sphere; see
:meth:`MusclePaths.moments_about_joint`) and expressed in the humerus frame; for a path wrapped on
a sphere centred on the joint its norm is the sphere's radius. W = P B maps forces to the
generalized forces of the YXY angles, Q = W F (Eq. 5), and equals -dL/dq with the scapula held
still. B itself is the singularity-free body-frame form: M = B F, with no gimbal lock at theta = 0.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shoulder_pin.model.kinematics import projection_matrix
from shoulder_pin.model.muscle_paths import MusclePaths

ROWS: tuple[str, ...] = ("phi", "theta", "psi")
"""Row labels of W: plane of elevation, elevation, axial rotation."""


@dataclasses.dataclass(frozen=True, eq=False)
class MomentArms:
    """Moment-arm matrices at every frame.

    Attributes:
        B: moment per unit tension in the humerus frame, shape (n, 3, n_muscles) [m]: M = B F.
        P: the projection of Eq. 6, shape (n, 3, 3) [-].
        W: P B, shape (n, 3, n_muscles) [m]: Q = W F; W = -dL/dq (scapula held still).
        names: muscle names, in column order.
    """

    B: np.ndarray
    P: np.ndarray
    W: np.ndarray
    names: tuple[str, ...]


def moment_arms(paths: MusclePaths) -> MomentArms:
    """B, P and W for the given paths (vectorized over frames)."""
    m_fixed = paths.moments_about_joint()  # (n, m, 3), fixed frame
    B = np.einsum("nji,nmj->nim", paths.R_humerus, m_fixed)  # R^T m, as columns
    P = projection_matrix(paths.q)
    return MomentArms(B=B, P=P, W=P @ B, names=paths.names)
