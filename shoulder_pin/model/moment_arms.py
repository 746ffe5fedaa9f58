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
from shoulder_pin.model.muscle_paths import MusclePaths, frames_last
from shoulder_pin.model.wrapping import matvec_rows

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


def moment_arms(paths: MusclePaths, P: np.ndarray | None = None) -> MomentArms:
    """B, P and W for the given paths (vectorized over frames).

    B = R^T m and W = P B are written as sums of products of frame vectors, frames last (the
    inner loops run over the frames); B and W are (n, 3, n_muscles) views of those buffers.
    ``P`` is the projection at ``paths.q`` if already computed, (n, 3, 3) (see
    :func:`~shoulder_pin.model.kinematics.projection_matrix`).
    """
    P = projection_matrix(paths.q) if P is None else P
    if paths.compiled is not None:
        return MomentArms(B=paths.compiled.B, P=P, W=paths.compiled.W, names=paths.names)
    m = frames_last(paths.moments_about_joint())  # (3, n_muscles, n), fixed frame
    Rt = np.ascontiguousarray(np.moveaxis(paths.R_humerus, 0, -1))  # (3, 3, n)
    B = matvec_rows(np.swapaxes(Rt, 0, 1)[:, :, None], m)  # R^T m
    W = matvec_rows(np.ascontiguousarray(np.moveaxis(P, 0, -1))[:, :, None], B)  # P B
    return MomentArms(B=np.moveaxis(B, -1, 0), P=P, W=np.moveaxis(W, -1, 0), names=paths.names)
