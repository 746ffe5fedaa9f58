"""The paper's movements (section 2.5) with analytic derivatives, and static poses.

Eq. 19 (scapular-plane abduction, slow T = 20 s and fast T = 2 s), Eq. 20 (the same with a
conjunct rotation), our documented stand-in for the unpublished in vivo curve of movement 4, and
static poses.
:data:`BUILTIN_MOTIONS` is the movement list, used by the CLI, the reproduction and the benchmark.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from shoulder_pin.errors import MotionError
from shoulder_pin.model.motion import Motion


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
