"""Movements: the paper's four (section 2.5) with analytic derivatives, and static poses.

A :class:`Motion` holds the YXY Euler angles q = (phi, theta, psi) [rad] of the humerus, with
their first and second time derivatives, on a time base [s]. Elevation in the scapular plane has
theta < 0 (the paper's convention); :func:`elevation_deg` gives the positive elevation angle used at
the edges (files, plots, CLI).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from shoulder_pin.errors import MotionError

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
    """

    name: str
    time_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    metadata: Mapping[str, Any] = dataclasses.field(default_factory=dict)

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

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.time_s.shape[0])

    def elevation_deg(self) -> np.ndarray:
        """Positive elevation of the humeral axis from the vertical, shape (n,) [deg]."""
        return elevation_deg(self.q)


def elevation_deg(q: np.ndarray) -> np.ndarray:
    """Angle between the humeral long axis and the downward vertical [deg], from YXY angles.

    The humeral axis is body -y, so cos(elevation) = cos(theta) whatever phi and psi.

    Args:
        q: (phi, theta, psi), shape (..., 3) [rad].
    """
    return np.degrees(np.arccos(np.clip(np.cos(np.asarray(q)[..., 1]), -1.0, 1.0)))


def _sampled(t_end: float, n_frames: int) -> np.ndarray:
    if n_frames < 2:
        raise MotionError(f"n_frames = {n_frames}: a movement needs at least 2 frames")
    return np.linspace(0.0, t_end, n_frames)


def _abduction_end_time(period_s: float, max_elevation_rad: float) -> float:
    # theta(t) = pi/2 (cos(2 pi t / T) - 1) = -max_elevation
    c = 1.0 - max_elevation_rad / (math.pi / 2.0)
    return period_s * math.acos(c) / (2.0 * math.pi)


def cosine_abduction(
    period_s: float,
    n_frames: int = 200,
    max_elevation_deg: float = 150.0,
    rotation_amplitude_rad: float = 0.0,
    name: str = "abduction",
) -> Motion:
    """Eq. 19 (and Eq. 20 with a conjunct rotation), from 0 to ``max_elevation_deg``.

    theta(t) = pi/2 (cos(2 pi t/T) - 1), psi(t) = a (cos(2 pi t/T) - 1), phi = 0, with analytic
    derivatives. The paper's a is pi/8 for Eq. 20.

    Args:
        period_s: T [s] (20 for the slow movements, 2 for the fast one).
        n_frames: number of samples, uniform in time.
        max_elevation_deg: where the movement stops, in (0, 180] [deg].
        rotation_amplitude_rad: a [rad]; psi < 0 is external rotation.
        name: the motion's label.
    """
    if not 0.0 < max_elevation_deg <= 180.0:
        raise MotionError(f"max_elevation_deg = {max_elevation_deg:g}: must be in (0, 180]")
    if period_s <= 0:
        raise MotionError(f"period_s = {period_s:g}: must be > 0")
    t_end = _abduction_end_time(period_s, math.radians(max_elevation_deg))
    t = _sampled(t_end, n_frames)
    w = 2.0 * math.pi / period_s
    c, s = np.cos(w * t), np.sin(w * t)
    shape = np.stack([c - 1.0, -w * s, -(w**2) * c])  # f, f', f'' of (cos(w t) - 1)
    q = np.zeros((3, n_frames, 3))
    q[:, :, 1] = math.pi / 2.0 * shape
    q[:, :, 2] = rotation_amplitude_rad * shape
    return Motion(
        name=name,
        time_s=t,
        q=q[0],
        qd=q[1],
        qdd=q[2],
        metadata={
            "kind": "analytic",
            "formula": "theta = pi/2 (cos(2 pi t/T) - 1), psi = a (cos(2 pi t/T) - 1), phi = 0",
            "period_s": period_s,
            "rotation_amplitude_rad": rotation_amplitude_rad,
            "max_elevation_deg": max_elevation_deg,
        },
    )


def minimum_jerk_abduction(
    duration_s: float = 1.0,
    n_frames: int = 200,
    max_elevation_deg: float = 150.0,
    name: str = "invivo-abduction",
) -> Motion:
    """A smooth scapular-plane elevation from rest to ``max_elevation_deg`` (minimum jerk).

    theta(t) = -max * (10 s^3 - 15 s^4 + 6 s^5), s = t / duration: zero velocity and acceleration
    at both ends. This is our documented substitute for the paper's in vivo recorded curve of
    movement 4, which was not published (the paper says it lasted about as long as the fast
    movement, with zero velocity and acceleration at zero abduction).
    """
    if duration_s <= 0:
        raise MotionError(f"duration_s = {duration_s:g}: must be > 0")
    t = _sampled(duration_s, n_frames)
    s = t / duration_s
    amp = -math.radians(max_elevation_deg)
    q = np.zeros((n_frames, 3))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    q[:, 1] = amp * (10 * s**3 - 15 * s**4 + 6 * s**5)
    qd[:, 1] = amp * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration_s
    qdd[:, 1] = amp * (60 * s - 180 * s**2 + 120 * s**3) / duration_s**2
    return Motion(
        name=name,
        time_s=t,
        q=q,
        qd=qd,
        qdd=qdd,
        metadata={
            "kind": "analytic substitute",
            "formula": "theta = -max (10 s^3 - 15 s^4 + 6 s^5), s = t / duration, phi = psi = 0",
            "duration_s": duration_s,
            "max_elevation_deg": max_elevation_deg,
            "note": "the paper's recorded curve was not published; this minimum-jerk curve stands"
            " in for it",
        },
    )


def static_pose(
    elevation_deg: float, plane_deg: float = 0.0, rotation_deg: float = 0.0, name: str = ""
) -> Motion:
    """One frame at rest: phi = plane, theta = -elevation, psi = rotation (degrees in)."""
    q = np.radians([[plane_deg, -elevation_deg, rotation_deg]])
    return Motion(
        name=name or f"static-{elevation_deg:g}deg",
        time_s=np.zeros(1),
        q=q,
        qd=np.zeros((1, 3)),
        qdd=np.zeros((1, 3)),
        metadata={"kind": "static", "elevation_deg": elevation_deg},
    )


BUILTIN_MOTIONS: dict[str, Callable[[int], Motion]] = {
    "slow-abduction": lambda n: cosine_abduction(20.0, n, name="slow-abduction"),
    "slow-abduction-rotation": lambda n: cosine_abduction(
        20.0, n, rotation_amplitude_rad=math.pi / 8.0, name="slow-abduction-rotation"
    ),
    "fast-abduction": lambda n: cosine_abduction(2.0, n, name="fast-abduction"),
    "invivo-abduction": lambda n: minimum_jerk_abduction(1.0, n, name="invivo-abduction"),
}
"""The paper's four movements (section 2.5), by the names the CLI uses; each takes n_frames."""


def builtin_motion(name: str, n_frames: int = 200) -> Motion:
    """One of :data:`BUILTIN_MOTIONS` by name.

    Raises:
        MotionError: unknown name (the message lists the valid ones).
    """
    try:
        factory = BUILTIN_MOTIONS[name]
    except KeyError:
        raise MotionError(
            f"unknown movement {name!r}: choose one of {', '.join(BUILTIN_MOTIONS)} or give a"
            " motion file (.mot, .sto, .csv)"
        ) from None
    return factory(n_frames)
