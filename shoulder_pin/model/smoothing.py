"""Smoothing and differentiation of sampled angles, and resampling onto a uniform time base.

Used by the recorded-motion reader (:mod:`shoulder_pin.io.motion_files`) and by anything else that
turns sampled angles into a :class:`~shoulder_pin.model.motion.Motion` (q, qd, qdd).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import Any, Literal

import numpy as np

from shoulder_pin.errors import MotionError

logger = logging.getLogger(__name__)

MAX_POLYORDER = 6
"""Highest Savitzky-Golay polynomial order accepted (higher orders follow the noise)."""

UNIFORM_RTOL = 1e-3
"""Time steps within this relative spread of their mean count as uniform (no resampling)."""


@dataclasses.dataclass(frozen=True)
class SmoothingOptions:
    """How q is smoothed and differentiated (see the module docstring).

    Attributes:
        method: ``"savgol"`` (Savitzky-Golay), ``"spline"`` (smoothing spline) or ``"none"``
            (central differences, no smoothing).
        window_s: Savitzky-Golay window [s]; rounded to an odd number of frames.
        polyorder: Savitzky-Golay polynomial order, 2 (so that qdd is not identically 0) to
            :data:`MAX_POLYORDER`.
        lam: smoothing-spline weight of the curvature penalty, SciPy's ``lam`` [s^3]; None
            chooses it by generalized cross-validation.
        dt_s: resample onto this uniform step [s]; None keeps a uniform input as is and resamples
            a non-uniform one with its median step.
    """

    method: Literal["savgol", "spline", "none"] = "savgol"
    window_s: float = 0.25
    polyorder: int = 3
    lam: float | None = None
    dt_s: float | None = None

    def __post_init__(self) -> None:
        if self.method not in ("savgol", "spline", "none"):
            raise MotionError(
                f"smoothing method {self.method!r}: choose 'savgol', 'spline' or 'none'"
            )
        if not (math.isfinite(self.window_s) and self.window_s > 0):
            raise MotionError(f"window_s = {self.window_s!r}: must be > 0 [s]")
        if int(self.polyorder) != self.polyorder or not 2 <= self.polyorder <= MAX_POLYORDER:
            raise MotionError(
                f"polyorder = {self.polyorder!r}: must be an integer in [2, {MAX_POLYORDER}]"
            )
        if self.lam is not None and not (math.isfinite(self.lam) and self.lam >= 0):
            raise MotionError(f"lam = {self.lam!r}: must be >= 0 or None (GCV)")
        if self.dt_s is not None and not (math.isfinite(self.dt_s) and self.dt_s > 0):
            raise MotionError(f"dt_s = {self.dt_s!r}: must be > 0 [s] or None")

    def window_frames(self, dt_s: float) -> int:
        """Savitzky-Golay window in frames for a step ``dt_s`` [s]: odd, >= polyorder + 2."""
        n = round(self.window_s / dt_s)
        n = max(n, self.polyorder + 2)
        return n if n % 2 else n + 1

    def frames_needed(self, dt_s: float) -> int:
        """Fewest frames this smoother can work on at step ``dt_s`` [s]."""
        if self.method == "savgol":
            return self.window_frames(dt_s)
        if self.method == "spline":
            return 5
        return 3

    def describe(self, dt_s: float) -> dict[str, Any]:
        """The settings actually used at step ``dt_s`` [s], for the metadata."""
        if self.method == "savgol":
            n = self.window_frames(dt_s)
            return {
                "method": "savgol",
                "function": "scipy.signal.savgol_filter(mode='interp', deriv=0, 1, 2)",
                "window_s": self.window_s,
                "window_frames": n,
                "window_span_s": (n - 1) * dt_s,
                "polyorder": self.polyorder,
                "dt_s": dt_s,
            }
        if self.method == "spline":
            return {
                "method": "spline",
                "function": "scipy.interpolate.make_smoothing_spline (cubic), derivatives",
                "lam": "GCV" if self.lam is None else self.lam,
                "dt_s": dt_s,
            }
        return {"method": "none", "function": "numpy.gradient(edge_order=2), twice", "dt_s": dt_s}


def smooth_and_differentiate(
    q: np.ndarray, dt_s: float, options: SmoothingOptions
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed q and its first two time derivatives on a uniform time base.

    Args:
        q: angles, shape (n, k) [rad], sampled every ``dt_s``.
        dt_s: the time step [s].
        options: the smoother.

    Returns:
        q, qd, qdd, each shape (n, k) [rad], [rad/s], [rad/s^2].

    Raises:
        MotionError: fewer frames than the smoother needs.
    """
    q = np.asarray(q, dtype=float)
    n = q.shape[0]
    need = options.frames_needed(dt_s)
    if n < need:
        raise MotionError(f"{n} frames: the smoother ({options.method}) needs at least {need}")
    if options.method == "savgol":
        from scipy.signal import savgol_filter  # here: importing scipy.signal takes seconds

        w = options.window_frames(dt_s)
        out = [
            savgol_filter(q, w, options.polyorder, deriv=d, delta=dt_s, axis=0, mode="interp")
            for d in (0, 1, 2)
        ]
        return out[0], out[1], out[2]
    if options.method == "spline":
        from scipy.interpolate import make_smoothing_spline

        t = dt_s * np.arange(n)
        qs, qd, qdd = (np.empty_like(q) for _ in range(3))
        for j in range(q.shape[1]):
            spl = make_smoothing_spline(t, q[:, j], lam=options.lam)
            qs[:, j], qd[:, j], qdd[:, j] = spl(t), spl.derivative(1)(t), spl.derivative(2)(t)
        return qs, qd, qdd
    qd = np.gradient(q, dt_s, axis=0, edge_order=2)
    return q.copy(), qd, np.gradient(qd, dt_s, axis=0, edge_order=2)


def uniform_grid(
    t: np.ndarray, q: np.ndarray, options: SmoothingOptions
) -> tuple[np.ndarray, np.ndarray, float, dict[str, Any] | None]:
    """Uniform time base: the input if uniform (and no dt_s asked), else cubic resampling."""
    dt = np.diff(t)
    mean_dt = (t[-1] - t[0]) / (t.size - 1)
    uniform = bool(np.max(np.abs(dt - mean_dt)) <= UNIFORM_RTOL * mean_dt)
    if uniform and options.dt_s is None:
        return t, q, float(mean_dt), None
    step = float(options.dt_s if options.dt_s is not None else np.median(dt))
    n_new = math.floor((t[-1] - t[0]) / step * (1 + 1e-12)) + 1
    t_new = t[0] + step * np.arange(n_new)
    k = min(3, t.size - 1)
    from scipy.interpolate import make_interp_spline

    q_new = make_interp_spline(t, q, k=k, axis=0)(t_new)
    info = {
        "resampled": True,
        "reason": "dt_s requested" if uniform else "non-uniform time steps",
        "method": f"scipy.interpolate.make_interp_spline(k={k})",
        "input_frames": int(t.size),
        "input_dt_min_s": float(dt.min()),
        "input_dt_max_s": float(dt.max()),
        "dt_s": step,
        "output_frames": int(n_new),
    }
    logger.info("resampled %d frames onto %d uniform frames (dt = %g s)", t.size, n_new, step)
    return t_new, q_new, step, info
