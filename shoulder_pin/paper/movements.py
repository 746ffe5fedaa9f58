"""The paper's movements (section 2.5) with analytic derivatives, and static poses.

Eq. 19 (scapular-plane abduction, slow T = 20 s and fast T = 2 s), Eq. 20 (the same with a
conjunct rotation), our documented stand-in for the unpublished in vivo curve of movement 4, and
static poses.
:data:`BUILTIN_MOTIONS` is the movement list, used by the CLI, the reproduction and the benchmark.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from shoulder_pin.errors import MotionError
from shoulder_pin.model.motion import Motion


def _sampled(t_end: float, n_frames: int, times: np.ndarray | None = None) -> np.ndarray:
    if times is not None:
        t = np.array(times, dtype=float, ndmin=1)
        if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any(t < 0.0) or np.any(t > t_end):
            raise MotionError(f"times must be a 1-D array within [0, {t_end:g}] s")
        return t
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
    *,
    times: np.ndarray | None = None,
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
        times: sample at these times [s] (in [0, end]) instead of ``n_frames`` uniform ones.
    """
    if not 0.0 < max_elevation_deg <= 180.0:
        raise MotionError(f"max_elevation_deg = {max_elevation_deg:g}: must be in (0, 180]")
    if period_s <= 0:
        raise MotionError(f"period_s = {period_s:g}: must be > 0")
    t_end = _abduction_end_time(period_s, math.radians(max_elevation_deg))
    t = _sampled(t_end, n_frames, times)
    n_frames = t.size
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
    *,
    times: np.ndarray | None = None,
) -> Motion:
    """A smooth scapular-plane elevation from rest to ``max_elevation_deg`` (minimum jerk).

    theta(t) = -max * (10 s^3 - 15 s^4 + 6 s^5), s = t / duration: zero velocity and acceleration
    at both ends. This is our documented substitute for the paper's in vivo recorded curve of
    movement 4, which was not published (the paper says it lasted about as long as the fast
    movement, with zero velocity and acceleration at zero abduction).
    """
    if duration_s <= 0:
        raise MotionError(f"duration_s = {duration_s:g}: must be > 0")
    t = _sampled(duration_s, n_frames, times)
    n_frames = t.size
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


SLOW_PERIOD_S = 20.0
"""T of Eq. 19 and 20 for the slow movements [s] (section 2.5)."""
FAST_PERIOD_S = 2.0
"""T of Eq. 19 for the fast movement [s] (section 2.5)."""
ROTATION_AMPLITUDE_RAD = math.pi / 8.0
"""a of Eq. 20: the conjunct (external) rotation's amplitude [rad]."""
MAX_ELEVATION_DEG = 150.0
"""Where the paper's movements stop [deg] (section 2.5)."""
INVIVO_DURATION_S = 1.0
"""Duration of our in vivo stand-in [s]. The paper gives only "about that of the fast movement"
(0.73 s to 150 deg with T = 2 s). A minimum-jerk rise in 0.73 s needs more moment than the muscles
can give at its start (23 of 100 frames infeasible with the packaged parameters), and the paper
reports no infeasible frame; 1 s is the shortest duration we tabulate that is feasible on every
frame (``reproduce`` tabulates the headline against the duration, see
:func:`shoulder_pin.paper.cases.invivo_duration_study`)."""


@dataclasses.dataclass(frozen=True)
class Movement:
    """One of the paper's movements, as data.

    Attributes:
        name: the name the CLI and the files use.
        label: a short label for tables.
        source: where it comes from in the paper (equation, section).
        build: ``build(n_frames=..., times=...)`` returns the motion sampled uniformly or at the
            given times [s].
        end_time_s: the time the movement ends [s].
    """

    name: str
    label: str
    source: str
    build: Callable[..., Motion]
    end_time_s: float

    def motion(self, n_frames: int = 200) -> Motion:
        """The movement sampled at ``n_frames`` uniform times."""
        return self.build(n_frames=n_frames)

    def at(self, times: np.ndarray) -> Motion:
        """The movement sampled at ``times`` [s], in [0, end_time_s]."""
        return self.build(times=times)


def _cosine(name: str, period_s: float, rotation_rad: float = 0.0) -> Callable[..., Motion]:
    def build(n_frames: int = 200, times: np.ndarray | None = None) -> Motion:
        return cosine_abduction(
            period_s, n_frames, MAX_ELEVATION_DEG, rotation_rad, name, times=times
        )

    return build


def _invivo(n_frames: int = 200, times: np.ndarray | None = None) -> Motion:
    return minimum_jerk_abduction(
        INVIVO_DURATION_S, n_frames, MAX_ELEVATION_DEG, "invivo-abduction", times=times
    )


_END_SLOW = _abduction_end_time(SLOW_PERIOD_S, math.radians(MAX_ELEVATION_DEG))
MOVEMENTS: dict[str, Movement] = {
    m.name: m
    for m in (
        Movement(
            "slow-abduction",
            "slow",
            "Eq. 19, T = 20 s",
            _cosine("slow-abduction", SLOW_PERIOD_S),
            _END_SLOW,
        ),
        Movement(
            "slow-abduction-rotation",
            "slow + rotation",
            "Eq. 20, T = 20 s, a = pi/8",
            _cosine("slow-abduction-rotation", SLOW_PERIOD_S, ROTATION_AMPLITUDE_RAD),
            _END_SLOW,
        ),
        Movement(
            "fast-abduction",
            "fast",
            "Eq. 19, T = 2 s",
            _cosine("fast-abduction", FAST_PERIOD_S),
            _abduction_end_time(FAST_PERIOD_S, math.radians(MAX_ELEVATION_DEG)),
        ),
        Movement(
            "invivo-abduction",
            "in vivo-like",
            "our stand-in for the unpublished recording of section 2.5",
            _invivo,
            INVIVO_DURATION_S,
        ),
    )
}
"""The paper's four movements (section 2.5), by the names the CLI uses: the movement list."""

BUILTIN_MOTIONS: dict[str, Callable[[int], Motion]] = {
    name: m.motion for name, m in MOVEMENTS.items()
}
"""The paper's four movements by name; each takes n_frames."""


def time_at_elevation(name: str, elevation_deg: float) -> float:
    """The time [s] at which movement ``name`` reaches ``elevation_deg`` (bisection, 1e-12 s)."""
    m = MOVEMENTS[name]
    lo, hi = 0.0, m.end_time_s
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if m.at(np.array([mid])).elevation_deg()[0] < elevation_deg:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12:
            break
    return 0.5 * (lo + hi)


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
