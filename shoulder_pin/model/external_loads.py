"""External loads on the arm: forces at a point of a segment and moments, constant or per frame.

An :class:`ExternalLoad` is what OpenSim's ``ExternalForce`` describes: a force and a torque,
expressed in the fixed (ground) frame, applied at a point given either in the fixed frame (origin
at the glenohumeral centre) or in the segment's frame, on one segment: ``humerus``, ``forearm``
or ``hand`` (the hand by default). :func:`spatial_forces` turns the loads into the spatial forces
that RNEA takes (``pin.rnea(..., fext)``: per joint, in the joint's LOCAL frame).

Segment frames (axes as in :mod:`shoulder_pin.model.segments`), as OpenSim's bodies: the humerus'
origin is the joint centre, the forearm's the elbow, the hand's the wrist. The rigid arm has no
elbow or wrist: its hand is the point ``load.distance_m`` down the humeral axis (the hand frame's
origin there); a forearm load needs the segmented arm. Without a point, a load acts at the hand's
**grip point**, where ``load.mass_kg`` sits (:func:`shoulder_pin.model.arm.load_point_m`: the
hand's centre of mass on a segmented arm), or at the segment's origin: the weight of a mass m held
in the hand is ``ExternalLoad(force_N=(0, -m g, 0))`` (:func:`weight_in_hand`), without the mass's
inertia.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from shoulder_pin.errors import ParameterError
from shoulder_pin.model.kinematics import humerus_rotation, rot_y, rot_z

if TYPE_CHECKING:  # pragma: no cover
    from shoulder_pin.model.arm import ArmModel

LOAD_BODIES: tuple[str, ...] = ("humerus", "forearm", "hand")
"""The segments a load may act on."""

POINT_FRAMES: tuple[str, ...] = ("body", "ground")
"""Where a load's point is expressed: in its segment's frame, or in the fixed frame."""


def _per_frame(name: str, value: np.ndarray, n: int) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.shape == (3,):
        return np.broadcast_to(a, (n, 3))
    if a.shape != (n, 3):
        raise ParameterError(f"external load {name}: shape {a.shape}, expected (3,) or ({n}, 3)")
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class ExternalLoad:
    """A force and a moment on one segment of the arm.

    Attributes:
        force_N: the force on the arm, fixed frame, shape (3,) (constant) or (n, 3) [N].
        point_m: where it acts, shape (3,) or (n, 3) [m], in ``point_frame``; None: the hand's
            grip point, or the origin of the humerus' or forearm's frame.
        torque_Nm: a pure moment on the segment, fixed frame, shape (3,) or (n, 3) [N m].
        body: one of :data:`LOAD_BODIES`.
        point_frame: one of :data:`POINT_FRAMES`.
        name: a label (e.g. OpenSim's ExternalForce name).
    """

    force_N: np.ndarray
    point_m: np.ndarray | None = None
    torque_Nm: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    body: str = "hand"
    point_frame: str = "body"
    name: str = "load"

    def __post_init__(self) -> None:
        if self.body not in LOAD_BODIES:
            raise ParameterError(
                f"external load {self.name!r}: body {self.body!r}, choose one of"
                f" {', '.join(LOAD_BODIES)}"
            )
        if self.point_frame not in POINT_FRAMES:
            raise ParameterError(
                f"external load {self.name!r}: point_frame {self.point_frame!r}, choose one of"
                f" {', '.join(POINT_FRAMES)}"
            )
        for field in ("force_N", "point_m", "torque_Nm"):
            if getattr(self, field) is None:
                continue
            a = np.array(getattr(self, field), dtype=float)
            if a.ndim not in (1, 2) or a.shape[-1] != 3:
                raise ParameterError(
                    f"external load {self.name!r}: {field} has shape {a.shape}, expected (3,) or"
                    " (n, 3)"
                )
            if not np.all(np.isfinite(a)):
                frame = int(np.argwhere(~np.isfinite(np.atleast_2d(a)))[0][0])
                raise ParameterError(
                    f"external load {self.name!r}: {field} is not finite at frame {frame}"
                )
            a.setflags(write=False)
            object.__setattr__(self, field, a)

    @property
    def n_frames(self) -> int | None:
        """Number of frames of a per-frame load; None for a constant one."""
        arrays = (self.force_N, self.point_m, self.torque_Nm)
        sizes = {a.shape[0] for a in arrays if a is not None and a.ndim == 2}
        if len(sizes) > 1:
            raise ParameterError(f"external load {self.name!r}: columns of different lengths")
        return sizes.pop() if sizes else None

    def at(self, n: int) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """Force, point (None: the default point) and torque on n frames, each shape (n, 3).

        Raises:
            ParameterError: a per-frame load with another number of frames (named).
        """
        point = self.point_m
        return (
            _per_frame(f"{self.name!r} force_N", self.force_N, n),
            None if point is None else _per_frame(f"{self.name!r} point_m", point, n),
            _per_frame(f"{self.name!r} torque_Nm", self.torque_Nm, n),
        )

    def frames(self, start: int, stop: int) -> ExternalLoad:
        """Frames start..stop-1 of a per-frame load (a constant load is returned as it is)."""
        cut = {}
        for f in ("force_N", "point_m", "torque_Nm"):
            a = getattr(self, f)
            cut[f] = a[start:stop] if a is not None and a.ndim == 2 else a
        return dataclasses.replace(self, **cut)


def weight_in_hand(mass_kg: float, gravity_mps2: float = 9.81) -> ExternalLoad:
    """The weight of a mass held at the hand's grip point, as a force (without its inertia)."""
    return ExternalLoad(
        force_N=np.array([0.0, -mass_kg * gravity_mps2, 0.0]), name=f"{mass_kg:g} kg in the hand"
    )


def segment_frames(
    arm: ArmModel, q: np.ndarray, q_elbow: np.ndarray | None
) -> dict[str, tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Per load body: (joint of the spherical model, R, origin, origin in the joint frame, grip).

    R, shape (n, 3, 3), and the origin, shape (n, 3) [m], place the segment's frame in the fixed
    frame; then the frame's origin in the joint's frame and the default point in the segment's
    frame, each shape (3,) [m].
    """
    from shoulder_pin.model.arm import load_point_m

    Rh = humerus_rotation(q)
    n = Rh.shape[0]
    zero = np.zeros(3)
    grip = load_point_m(arm.params)
    seg = arm.params.segments
    if seg is None:
        return {
            "humerus": (1, Rh, np.zeros((n, 3)), zero, zero),
            "hand": (1, Rh, Rh @ grip, grip, zero),
        }
    flex, pro = (np.zeros(n), np.zeros(n)) if q_elbow is None else np.asarray(q_elbow).T
    upper, fore = seg.segment("upper_arm").length_m, seg.segment("forearm").length_m
    Rf = Rh @ rot_z(flex)
    elbow = Rh @ np.array([0.0, -upper, 0.0])
    Rhand = Rf @ rot_y(pro)
    wrist = elbow + Rf @ np.array([0.0, -fore, 0.0])
    return {
        "humerus": (1, Rh, np.zeros((n, 3)), zero, zero),
        "forearm": (2, Rf, elbow, zero, zero),
        "hand": (3, Rhand, wrist, zero, grip),
    }


def spatial_forces(
    arm: ArmModel, q: np.ndarray, q_elbow: np.ndarray | None, loads: Sequence[ExternalLoad]
) -> tuple[np.ndarray, np.ndarray]:
    """The loads as RNEA's external forces on the spherical model.

    Args:
        arm: the arm model.
        q: the shoulder's YXY angles, shape (n, 3) [rad].
        q_elbow: (elbow_flexion, pro_sup), shape (n, 2) [rad], or None (straight).
        loads: the loads.

    Returns:
        fext, shape (n, njoints, 6) [N, N m]: per joint of ``arm.spherical_model``, (force,
        moment about the joint origin) in the joint's LOCAL frame; and the total external force,
        fixed frame, shape (n, 3) [N].

    Raises:
        ParameterError: a load on a segment the arm does not have, or of another length.
    """
    q = np.atleast_2d(q)
    n = q.shape[0]
    frames = segment_frames(arm, q, q_elbow)
    fext = np.zeros((n, arm.spherical_model.njoints, 6))
    total = np.zeros((n, 3))
    for load in loads:
        if load.body not in frames:
            raise ParameterError(
                f"external load {load.name!r} on the {load.body}: the rigid arm has no forearm"
                " (use a parameter file with [segments])"
            )
        joint, R, origin, offset, grip = frames[load.body]
        force, point, torque = load.at(n)
        RT = np.swapaxes(R, -1, -2)
        f_local = np.einsum("nij,nj->ni", RT, force)
        if point is None:
            r_local = np.broadcast_to(offset + grip, (n, 3))
        elif load.point_frame == "body":
            r_local = offset + point
        else:
            r_local = offset + np.einsum("nij,nj->ni", RT, point - origin)
        fext[:, joint, :3] += f_local
        fext[:, joint, 3:] += np.cross(r_local, f_local) + np.einsum("nij,nj->ni", RT, torque)
        total += force
    return fext, total
