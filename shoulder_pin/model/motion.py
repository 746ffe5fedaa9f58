"""The motion type: YXY Euler angles of the humerus with their time derivatives.

A :class:`Motion` holds the YXY Euler angles q = (phi, theta, psi) [rad] of the humerus, with
their first and second time derivatives, on a time base [s]. Elevation in the scapular plane has
theta < 0 (the paper's convention); :func:`elevation_deg` gives the positive elevation angle used at
the edges (files, plots, CLI). The paper's movements and static poses that build motions live in
:mod:`shoulder_pin.paper.movements`; recorded motions in :mod:`shoulder_pin.io.motion_files`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from shoulder_pin.errors import MotionError
from shoulder_pin.model.smoothing import SmoothingOptions, smooth_and_differentiate, uniform_grid

MAX_ABS_ANGLE_RAD = 2.0 * math.pi
"""Euler angles beyond +-2 pi are rejected as out of physical range (degrees given as radians)."""


@dataclasses.dataclass(frozen=True, eq=False)
class Motion:
    """A movement of the humerus in YXY Euler angles.

    Attributes:
        name: a label (built-in name or file name).
        time_s: sample times, shape (n,), strictly increasing [s].
        q: (phi, theta, psi), shape (n, 3) [rad].
        qd: their time derivatives, shape (n, 3) [rad/s].
        qdd: their second time derivatives, shape (n, 3) [rad/s^2].
        metadata: how the motion was made (formula, file, smoothing), for the results.
        q_elbow: the elbow's angles (``elbow_flexion``, ``pro_sup``), shape (n, 2) [rad], for a
            segmented arm; None: elbow straight and forearm at 0 (see :func:`with_elbow`).
        qd_elbow: their time derivatives, shape (n, 2) [rad/s]; None with ``q_elbow``.
        qdd_elbow: their second time derivatives, shape (n, 2) [rad/s^2]; None with ``q_elbow``.
    """

    name: str
    time_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    metadata: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    q_elbow: np.ndarray | None = None
    qd_elbow: np.ndarray | None = None
    qdd_elbow: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = np.array(self.time_s, dtype=float, ndmin=1)
        n = t.shape[0]
        if t.ndim != 1 or n == 0:
            raise MotionError(f"motion {self.name!r}: time_s must be a non-empty 1-D array")
        arrays = {"time_s": t}
        for field in ("q", "qd", "qdd"):
            a = np.array(getattr(self, field), dtype=float)
            if a.shape != (n, 3):
                raise MotionError(
                    f"motion {self.name!r}: {field} has shape {a.shape}, expected ({n}, 3)"
                )
            arrays[field] = a
        elbow = [getattr(self, f) for f in ELBOW_FIELDS]
        if any(e is not None for e in elbow):
            if any(e is None for e in elbow):
                raise MotionError(
                    f"motion {self.name!r}: give q_elbow, qd_elbow and qdd_elbow together"
                )
            for field, e in zip(ELBOW_FIELDS, elbow, strict=True):
                a = np.array(e, dtype=float)
                if a.shape != (n, 2):
                    raise MotionError(
                        f"motion {self.name!r}: {field} has shape {a.shape}, expected ({n}, 2)"
                        " (elbow_flexion, pro_sup)"
                    )
                arrays[field] = a
        for field, a in arrays.items():
            bad = ~np.isfinite(a)
            if bad.any():
                frame = int(np.argwhere(bad)[0][0])
                raise MotionError(
                    f"motion {self.name!r}: {field} is not finite at frame {frame}"
                    f" (t = {t[frame]:g} s)"
                )
        if n > 1:
            dt = np.diff(t)
            if np.any(dt <= 0):
                frame = int(np.argmax(dt <= 0)) + 1
                raise MotionError(
                    f"motion {self.name!r}: time is not strictly increasing at frame {frame}"
                    f" (t = {t[frame - 1]:g} s then {t[frame]:g} s)"
                )
        big = np.abs(arrays["q"]) > MAX_ABS_ANGLE_RAD
        if "q_elbow" in arrays and np.any(np.abs(arrays["q_elbow"]) > MAX_ABS_ANGLE_RAD):
            frame = int(np.argwhere(np.abs(arrays["q_elbow"]) > MAX_ABS_ANGLE_RAD)[0][0])
            raise MotionError(
                f"motion {self.name!r}: an elbow angle is beyond +-2 pi rad at frame {frame}"
                " (degrees given where radians are expected?)"
            )
        if big.any():
            frame, col = (int(i) for i in np.argwhere(big)[0])
            raise MotionError(
                f"motion {self.name!r}: {('phi', 'theta', 'psi')[col]} = "
                f"{arrays['q'][frame, col]:g} rad at frame {frame} is beyond +-2 pi"
                " (degrees given where radians are expected?)"
            )
        for field, a in arrays.items():
            a.setflags(write=False)
            object.__setattr__(self, field, a)
        object.__setattr__(self, "metadata", dict(self.metadata))

    @classmethod
    def from_angles(
        cls,
        time_s: Any,
        phi: Any,
        theta: Any,
        psi: Any,
        *,
        name: str = "angles",
        smoothing: SmoothingOptions | None = None,
    ) -> Motion:
        """A motion from sampled YXY angles: made uniform in time, smoothed and differentiated.

        Args:
            time_s: sample times, shape (n,), strictly increasing [s].
            phi, theta, psi: the YXY angles at those times, each shape (n,) [rad]; scapular-plane
                elevation has theta < 0.
            name: a label for the results.
            smoothing: the smoother and differentiator (default: Savitzky-Golay, 0.25 s, order 3).

        Returns:
            The motion on the uniform time base, with qd [rad/s] and qdd [rad/s^2].

        Raises:
            MotionError: arrays of different lengths, time not increasing, or too few frames.
        """
        options = SmoothingOptions() if smoothing is None else smoothing
        t = np.asarray(time_s, dtype=float)
        cols = [np.asarray(a, dtype=float) for a in (phi, theta, psi)]
        if t.ndim != 1 or t.size < 2 or any(c.shape != t.shape for c in cols):
            raise MotionError(
                f"motion {name!r}: time_s, phi, theta and psi must be 1-D arrays of one length"
                f" >= 2 (got {t.shape}, {', '.join(str(c.shape) for c in cols)})"
            )
        if not np.all(np.diff(t) > 0):
            raise MotionError(f"motion {name!r}: time_s must be strictly increasing")
        t_u, q_u, dt, resampling = uniform_grid(t, np.column_stack(cols), options)
        q, qd, qdd = smooth_and_differentiate(q_u, dt, options)
        metadata = {
            "kind": "sampled angles",
            "resampled": resampling is not None,
            "resampling": resampling,
            "smoothing": options.describe(dt),
        }
        return cls(name=name, time_s=t_u, q=q, qd=qd, qdd=qdd, metadata=metadata)

    @classmethod
    def from_mobl(
        cls,
        time_s: Any,
        elv_angle_deg: Any,
        shoulder_elv_deg: Any,
        shoulder_rot_deg: Any,
        *,
        plane_offset_deg: float = 0.0,
        name: str = "mobl",
        smoothing: SmoothingOptions | None = None,
    ) -> Motion:
        """A motion from MoBL-ARMS coordinates [deg], mapped exactly to our YXY angles.

        phi = elv_angle - plane_offset, theta = -shoulder_elv, psi = shoulder_rot - elv_angle
        (see :mod:`shoulder_pin.io.motion_files` for the derivation), then as
        :meth:`from_angles`.

        Args:
            time_s: sample times, shape (n,) [s].
            elv_angle_deg, shoulder_elv_deg, shoulder_rot_deg: the coordinates, shape (n,) [deg].
            plane_offset_deg: ``elv_angle`` of our scapular plane [deg].
            name: a label for the results.
            smoothing: as in :meth:`from_angles`.
        """
        elv = np.radians(np.asarray(elv_angle_deg, dtype=float))
        up = np.radians(np.asarray(shoulder_elv_deg, dtype=float))
        rot = np.radians(np.asarray(shoulder_rot_deg, dtype=float))
        return cls.from_angles(
            time_s,
            elv - math.radians(plane_offset_deg),
            -up,
            rot - elv,
            name=name,
            smoothing=smoothing,
        )

    @property
    def has_elbow(self) -> bool:
        """Whether the motion carries the elbow's angles (else: elbow straight)."""
        return self.q_elbow is not None

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.time_s.shape[0])

    def elevation_deg(self) -> np.ndarray:
        """Positive elevation of the humeral axis from the vertical, shape (n,) [deg]."""
        return elevation_deg(self.q)


ELBOW_FIELDS: tuple[str, ...] = ("q_elbow", "qd_elbow", "qdd_elbow")
"""The optional elbow fields of :class:`Motion`; columns (elbow_flexion, pro_sup)."""


def with_elbow(motion: Motion, flexion_deg: float, pro_sup_deg: float = 0.0) -> Motion:
    """The motion with the elbow held at a fixed angle (a built-in movement, for instance).

    Args:
        motion: the shoulder's movement (its elbow fields are replaced).
        flexion_deg: elbow flexion, 0 = straight, > 0 brings the forearm forwards [deg].
        pro_sup_deg: forearm rotation about its long axis [deg].

    Returns:
        The same motion with constant elbow angles (zero velocity and acceleration).
    """
    if not all(math.isfinite(x) and abs(x) <= 360.0 for x in (flexion_deg, pro_sup_deg)):
        raise MotionError(
            f"elbow angles ({flexion_deg!r}, {pro_sup_deg!r}) deg: must be finite, within +-360"
        )
    n = motion.n_frames
    q_elbow = np.tile(np.radians([flexion_deg, pro_sup_deg]), (n, 1))
    return dataclasses.replace(
        motion,
        metadata={
            **motion.metadata,
            "elbow": f"fixed: elbow_flexion {flexion_deg:g} deg, pro_sup {pro_sup_deg:g} deg",
        },
        q_elbow=q_elbow,
        qd_elbow=np.zeros((n, 2)),
        qdd_elbow=np.zeros((n, 2)),
    )


def elevation_deg(q: np.ndarray) -> np.ndarray:
    """Angle between the humeral long axis and the downward vertical [deg], from YXY angles.

    The humeral axis is body -y, so cos(elevation) = cos(theta) whatever phi and psi.

    Args:
        q: (phi, theta, psi), shape (..., 3) [rad].
    """
    return np.degrees(np.arccos(np.clip(np.cos(np.asarray(q)[..., 1]), -1.0, 1.0)))


def motion_slice(motion: Motion, start: int, stop: int) -> Motion:
    """Frames start..stop-1 of a motion, as a motion of its own (same name and metadata)."""
    return Motion(
        name=motion.name,
        time_s=motion.time_s[start:stop],
        q=motion.q[start:stop],
        qd=motion.qd[start:stop],
        qdd=motion.qdd[start:stop],
        metadata={**motion.metadata, "frames": [start, stop]},
        **{
            f: None if getattr(motion, f) is None else getattr(motion, f)[start:stop]
            for f in ELBOW_FIELDS
        },
    )
