"""Muscle paths: origins on the scapula (with the rhythm), insertions on the humerus, wrapping.

The scapula carries the origins and turns about the fixed x axis through the joint centre by
k * theta (rhythm k, ``rhythm.scapular_ratio``; k = 1/2 by default, see the parameter file),
theta staying the thoraco-humeral angle. The humerus carries the insertions, R = Ry Rx Ry (q).
Each muscle wraps over its sphere (see :mod:`shoulder_pin.model.wrapping`); the sphere belongs to
the humerus and is centred on the joint centre unless the file gives ``wrap_centre_mm``. Everything
is in the fixed frame and vectorized over frames.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from shoulder_pin.model.geometry_kernel import CompiledGeometry, muscle_geometry, use_numba
from shoulder_pin.model.kinematics import humerus_rotation, rot_x
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.model.wrapping import (
    SphereWrap,
    WrapState,
    cross_rows,
    matvec_rows,
    wrap_sphere,
)


def scapula_rotation(params: ModelParameters, q: np.ndarray) -> np.ndarray:
    """Rotation of the scapula, Rx(k theta), shape (..., 3, 3), for q of shape (..., 3)."""
    return rot_x(params.scapular_ratio * np.asarray(q, dtype=float)[..., 1])


def _rotated_points(R: np.ndarray, points: np.ndarray) -> np.ndarray:
    """R @ p for every frame of R (..., 3, 3) and point p of (n_points, 3), frames last.

    Returns:
        Shape (3, n_points, ...): each component of each point as a contiguous array over the
        frames (sums of products of frame vectors: no (..., n_points, 3) temporary, and the
        inner loops run over the frames, not over the few points).
    """
    lead = R.shape[:-2]
    Rt = np.ascontiguousarray(np.moveaxis(R, (-2, -1), (0, 1)))  # (3, 3, ...)
    X = points.T.reshape(3, points.shape[0], *([1] * len(lead)))  # (3, n_points, 1, ...)
    return matvec_rows(Rt[:, :, None], X)


def _as_vectors(parts: np.ndarray) -> np.ndarray:
    """A (3, n_points, ...) array seen as points (..., n_points, 3) (a view, no copy)."""
    return np.moveaxis(np.moveaxis(parts, 1, -1), 0, -1)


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
    return _as_vectors(_rotated_points(Rs, params.origins_scapula_m))


def insertions_fixed(params: ModelParameters, q: np.ndarray) -> np.ndarray:
    """Muscle insertions in the fixed frame, shape (..., n_muscles, 3) [m]."""
    return _as_vectors(_rotated_points(humerus_rotation(q), params.insertions_humerus_m))


def sphere_centres_fixed(params: ModelParameters, q: np.ndarray) -> np.ndarray:
    """Wrapping sphere centres (they turn with the humerus), shape (..., n_muscles, 3) [m]."""
    return _as_vectors(_rotated_points(humerus_rotation(q), params.wrap_centres_humerus_m))


@dataclasses.dataclass(frozen=True, eq=False)
class MusclePaths:
    """The muscles' paths at every frame, in the fixed frame.

    Attributes:
        q: humerus angles, shape (n, 3) [rad].
        R_humerus: humerus orientations, shape (n, 3, 3).
        names: muscle names, in column order.
        centres: the sphere centres, shape (n, n_muscles, 3) [m], fixed frame (zero for spheres
            centred on the joint).
        computed: the NumPy path's wrapped paths; None when the compiled kernel computed these
            paths (then :attr:`wrap` computes them on first use).
        compiled: what the compiled kernel computed (lengths, directions, B, W), or None.
        params: the model (to compute :attr:`wrap` on demand after the compiled kernel).
    """

    q: np.ndarray
    R_humerus: np.ndarray
    names: tuple[str, ...]
    centres: np.ndarray
    computed: SphereWrap | None = None
    compiled: CompiledGeometry | None = None
    params: ModelParameters | None = None

    @functools.cached_property
    def wrap(self) -> SphereWrap:
        """The wrapped paths, sample shape (n, n_muscles), centred on each muscle's sphere.

        ``wrap.origin`` is the origin minus ``centres``.
        """
        if self.computed is not None:
            return self.computed
        # the compiled kernel ran, so no frame is collinear: the NumPy path, frame by frame
        return muscle_paths(self.params, self.q, continuous=False, kernel="numpy").wrap

    @property
    def lengths_m(self) -> np.ndarray:
        """Muscle-tendon path lengths, shape (n, n_muscles) [m]."""
        return self.compiled.length if self.compiled is not None else self.wrap.length

    @property
    def wrapped(self) -> np.ndarray:
        """Wrap state (True: on the sphere), shape (n, n_muscles)."""
        return self.compiled.wrapped if self.compiled is not None else self.wrap.wrapped

    def end_state(self) -> WrapState:
        """The wrap state at the last frame, to continue the sequence in another call."""
        if self.compiled is None:
            return self.wrap.end_state()
        return WrapState(normal=self.compiled.end_normal, wrapped=self.compiled.wrapped[-1])

    def points(self, n_arc: int = 16) -> np.ndarray:
        """Polylines for drawing, shape (n, n_muscles, n_arc + 2, 3) [m], fixed frame."""
        return self.wrap.points(n_arc) + self.centres[..., None, :]

    def moments_about_joint(self) -> np.ndarray:
        """Moment about the joint centre per unit tension, (n, n_muscles, 3) [m], fixed frame.

        The muscle pulls its insertion along ``d_I``; the sphere (part of the humerus) takes the
        contact force ``d_O - d_I``, whose line passes through the sphere's centre C. The moment
        on the humerus is therefore ``(I - C) x d_I + C x d_O``: ``I x d_I`` for a sphere centred
        on the joint, and equal to ``T_O x d_O`` at the origin-side contact point T_O.
        """
        w = self.wrap
        moment = cross_rows(frames_last(w.insertion), frames_last(w.direction_insertion))
        if np.any(self.centres):
            moment += cross_rows(frames_last(self.centres), frames_last(w.direction_origin))
        return _as_vectors(moment)

    def force_directions(self, side: str) -> np.ndarray:
        """Unit direction of each muscle's force on the humerus, (n, n_muscles, 3), fixed frame.

        Args:
            side: ``"origin"`` (net force of a muscle wrapped on a humeral sphere: along its
                origin-side segment) or ``"insertion"`` (along the segment at the insertion).
        """
        if self.compiled is not None and side == self.compiled.side:
            return self.compiled.direction
        if side == "origin":
            return self.wrap.direction_origin
        if side == "insertion":
            return self.wrap.direction_insertion
        raise ValueError(f"force side {side!r}: must be 'origin' or 'insertion'")


def _no_centres(shape: tuple[int, ...]) -> np.ndarray:
    """Zero sphere centres (every sphere on the joint), component first: a read-only view."""
    return np.broadcast_to(np.zeros(()), shape)


def frames_last(v: np.ndarray) -> np.ndarray:
    """Points (n, n_points, 3) as a (3, n_points, n) view (contiguous for this module's arrays)."""
    return np.moveaxis(np.moveaxis(v, -1, 0), 1, -1)


def muscle_paths(
    params: ModelParameters,
    q: np.ndarray,
    *,
    continuous: bool = True,
    scapula_q: np.ndarray | None = None,
    previous: WrapState | None = None,
    kernel: str = "auto",
    R: np.ndarray | None = None,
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
        kernel: ``"auto"`` (the compiled geometry where numba is installed and applies),
            ``"numpy"`` or ``"numba"`` (:mod:`shoulder_pin.model.geometry_kernel`); the same
            paths either way.
        R: the humerus rotations of q if already computed, shape (n, 3, 3) (see
            :func:`~shoulder_pin.model.kinematics.humerus_rotation`).

    Returns:
        The paths (frames on the first axis).

    Raises:
        WrappingError: a point inside its sphere (names the muscle and frame).
    """
    q2 = np.atleast_2d(np.asarray(q, dtype=float))
    sq = None if scapula_q is None else np.atleast_2d(np.asarray(scapula_q, dtype=float))
    R = humerus_rotation(q2) if R is None else np.asarray(R, dtype=float).reshape(-1, 3, 3)
    geo = muscle_geometry(params, q2, R) if sq is None and use_numba(kernel) else None
    if geo is not None:
        return _compiled_paths(params, q2, R, geo)
    Rs = scapula_rotation(params, q2 if sq is None else sq)
    origins = _rotated_points(Rs, params.origins_scapula_m)
    insertions = _rotated_points(R, params.insertions_humerus_m)
    if np.any(params.wrap_centres_humerus_m):
        centres = _rotated_points(R, params.wrap_centres_humerus_m)
        origins -= centres
        insertions -= centres
    else:
        centres = _no_centres(origins.shape)
    centres, origins, insertions = (_as_vectors(v) for v in (centres, origins, insertions))
    wrap = wrap_sphere(
        origins,
        insertions,
        params.wrap_radii_m,
        continuous_axis=0 if continuous else None,
        names=params.muscle_names,
        previous=previous if continuous else None,
    )
    return MusclePaths(q=q2, R_humerus=R, names=params.muscle_names, centres=centres, computed=wrap)


def _compiled_paths(params: ModelParameters, q: np.ndarray, R: np.ndarray, geo) -> MusclePaths:
    """MusclePaths over the compiled kernel's results (the full wrap is computed on demand)."""
    shape = (q.shape[0], len(params.muscle_names))
    return MusclePaths(
        q=q,
        R_humerus=R,
        names=params.muscle_names,
        centres=_as_vectors(_no_centres((3, shape[1], shape[0]))),
        compiled=geo,
        params=params,
    )
