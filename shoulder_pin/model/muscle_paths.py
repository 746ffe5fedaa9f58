"""Muscle paths: origins on the scapula (with the rhythm), insertions on the humerus, wrapping.

The scapula carries the origins and turns about the fixed x axis through the joint centre by
k * theta (rhythm k, ``rhythm.scapular_ratio``; k = 1/3 for glenohumeral : scapulothoracic = 2 : 1),
theta staying the thoraco-humeral angle. The humerus carries the insertions, R = Ry Rx Ry (q).
Each muscle wraps over its sphere centred on the joint centre (see :mod:`sphere_wrapping`).
Everything is in the fixed frame and vectorized over frames.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shoulder_pin.model.kinematics import humerus_rotation, rot_x
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.model.wrapping import SphereWrap, WrapState, wrap_sphere


def scapula_rotation(params: ModelParameters, q: np.ndarray) -> np.ndarray:
    """Rotation of the scapula, Rx(k theta), shape (..., 3, 3), for q of shape (..., 3)."""
    return rot_x(params.scapular_ratio * np.asarray(q, dtype=float)[..., 1])


def origins_fixed(
    params: ModelParameters, q: np.ndarray, scapula_q: np.ndarray | None = None
) -> np.ndarray:
    """Muscle origins in the fixed frame, shape (..., n_muscles, 3) [m].

    Args:
        params: the model.
        q: humerus angles, shape (..., 3) [rad]; the scapula follows the rhythm of theta.
        scapula_q: angles that set the scapula instead (to hold it still while q varies, as for
            W = -dL/dq); same shape as q.
    """
    Rs = scapula_rotation(params, q if scapula_q is None else scapula_q)
    return np.einsum("...ij,mj->...mi", Rs, params.origins_scapula_m)


def insertions_fixed(params: ModelParameters, q: np.ndarray) -> np.ndarray:
    """Muscle insertions in the fixed frame, shape (..., n_muscles, 3) [m]."""
    return np.einsum("...ij,mj->...mi", humerus_rotation(q), params.insertions_humerus_m)


@dataclasses.dataclass(frozen=True, eq=False)
class MusclePaths:
    """The six paths at every frame, in the fixed frame.

    Attributes:
        q: humerus angles, shape (n, 3) [rad].
        R_humerus: humerus orientations, shape (n, 3, 3).
        wrap: the wrapped paths, sample shape (n, n_muscles).
        names: muscle names, in column order.
    """

    q: np.ndarray
    R_humerus: np.ndarray
    wrap: SphereWrap
    names: tuple[str, ...]

    @property
    def lengths_m(self) -> np.ndarray:
        """Muscle-tendon path lengths, shape (n, n_muscles) [m]."""
        return self.wrap.length

    @property
    def wrapped(self) -> np.ndarray:
        """Wrap state (True: on the sphere), shape (n, n_muscles)."""
        return self.wrap.wrapped

    def points(self, n_arc: int = 16) -> np.ndarray:
        """Polylines for drawing, shape (n, n_muscles, n_arc + 2, 3) [m], fixed frame."""
        return self.wrap.points(n_arc)

    def force_directions(self, side: str) -> np.ndarray:
        """Unit direction of each muscle's force on the humerus, (n, n_muscles, 3), fixed frame.

        Args:
            side: ``"origin"`` (net force of a muscle wrapped on a humeral sphere: along its
                origin-side segment) or ``"insertion"`` (along the segment at the insertion).
        """
        if side == "origin":
            return self.wrap.direction_origin
        if side == "insertion":
            return self.wrap.direction_insertion
        raise ValueError(f"force side {side!r}: must be 'origin' or 'insertion'")


def muscle_paths(
    params: ModelParameters,
    q: np.ndarray,
    *,
    continuous: bool = True,
    scapula_q: np.ndarray | None = None,
    previous: WrapState | None = None,
) -> MusclePaths:
    """Compute the muscle paths for humerus angles q.

    Args:
        params: the model.
        q: (phi, theta, psi), shape (n, 3) or (3,) [rad], in time order when ``continuous``.
        continuous: treat q as a sequence in time: where a path's origin, insertion and sphere
            centre are collinear (a tie, every plane equally short), take the plane of the
            neighbouring frame. Every path is the shortest at every frame either way; False
            breaks ties by a fixed plane.
        scapula_q: angles that set the scapula (default: the rhythm follows q).
        previous: with ``continuous``, the wrap state of the frame before q[0]
            (``paths.wrap.end_state()`` of the previous chunk), so that chunks join seamlessly.

    Returns:
        The paths (frames on the first axis).

    Raises:
        WrappingError: a point inside its sphere (names the muscle and frame).
    """
    q2 = np.atleast_2d(np.asarray(q, dtype=float))
    sq = None if scapula_q is None else np.atleast_2d(np.asarray(scapula_q, dtype=float))
    origins = origins_fixed(params, q2, sq)
    insertions = insertions_fixed(params, q2)
    wrap = wrap_sphere(
        origins,
        insertions,
        params.wrap_radii_m,
        continuous_axis=0 if continuous else None,
        names=params.muscle_names,
        previous=previous if continuous else None,
    )
    return MusclePaths(q=q2, R_humerus=humerus_rotation(q2), wrap=wrap, names=params.muscle_names)
