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
