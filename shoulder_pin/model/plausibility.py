"""Plausibility of a motion and of the parameters: what no arm does, what no body weighs.

Two kinds of findings, each a sentence naming the quantity, the frame or key and the limit:

* **refusals** (:func:`motion_refusals`): elevations outside [0, 180] deg and angular speeds that no
  arm reaches. The command line stops with exit 2 unless ``--allow-implausible`` is given (then
  they are warnings). Typical causes: degrees read as radians, the wrong column, a glitch.
* **warnings** (:func:`parameter_warnings`; the recording's own in
  :mod:`shoulder_pin.io.recording_checks`): segment masses outside anthropometric ranges, e.g.
  ``body.weight_N = 75`` (a mass in kg typed as a weight in N).

The limits are data (:data:`ELEVATION_RANGE_DEG`, :data:`MAX_SPEED_DEG_S`,
:data:`ARM_FRACTION_RANGE`), listed in the README's section on errors.
"""

from __future__ import annotations

import numpy as np

from shoulder_pin.model.motion import Motion
from shoulder_pin.model.parameters import ModelParameters

ELEVATION_RANGE_DEG: tuple[float, float] = (0.0, 180.0)
"""Thoraco-humeral elevation a shoulder can take [deg] (``-theta``; 0 arm down, 180 overhead)."""

ELEVATION_TOLERANCE_DEG = 5.0
"""Measurement noise allowed beyond :data:`ELEVATION_RANGE_DEG` (e.g. -2 deg at rest) [deg]."""

MAX_SPEED_DEG_S: dict[str, float] = {
    "plane of elevation (phi)": 3000.0,
    "elevation (theta)": 3000.0,
    "axial rotation (psi)": 10000.0,
}
"""Angular speeds beyond any arm [deg/s]: baseball pitching, the fastest human shoulder motion,
reaches about 7000 deg/s of internal rotation and well under 3000 deg/s of elevation."""

ARM_FRACTION_RANGE: tuple[float, float] = (0.025, 0.10)
"""Plausible arm weight / body weight (Dempster, Winter: whole arm about 5 %)."""

BODY_WEIGHT_RANGE_N: tuple[float, float] = (250.0, 2500.0)
"""Plausible adult body weight [N] (25-250 kg)."""


def motion_refusals(motion: Motion) -> list[str]:
    """What no arm does in ``motion``: elevations out of range, speeds no arm reaches.

    Returns:
        One sentence per finding (empty if the motion is plausible), naming the motion, the
        angle, the frame and time, and the limit.
    """
    found = []
    elevation = -np.degrees(motion.q[:, 1])
    lo, hi = ELEVATION_RANGE_DEG
    tol = ELEVATION_TOLERANCE_DEG
    bad = (elevation < lo - tol) | (elevation > hi + tol)
    if bad.any():
        k = int(np.argmax(np.abs(np.where(bad, elevation - np.clip(elevation, lo, hi), 0.0))))
        found.append(
            f"{motion.name}: elevation {elevation[k]:.0f} deg at frame {k} (t = "
            f"{motion.time_s[k]:.3g} s), {int(bad.sum())} frame(s) outside [{lo:.0f}, {hi:.0f}]"
            " deg: degrees read as radians, another column, or a sign convention?"
        )
    speeds = np.degrees(np.abs(motion.qd))
    for j, (what, limit) in enumerate(MAX_SPEED_DEG_S.items()):
        k = int(np.argmax(speeds[:, j]))
        if speeds[k, j] > limit:
            found.append(
                f"{motion.name}: {what} speed {speeds[k, j]:.0f} deg/s at frame {k} (t ="
                f" {motion.time_s[k]:.3g} s) is beyond any arm (limit {limit:.0f} deg/s): a"
                " glitch, a unit error, or time in the wrong unit?"
            )
    return found


def parameter_warnings(params: ModelParameters) -> list[str]:
    """Parameters outside anthropometric ranges (each finding names the key and a likely cause)."""
    found = []
    bw = params.body_weight_N
    lo, hi = BODY_WEIGHT_RANGE_N
    if not lo <= bw <= hi:
        hint = f" (a mass in kg? {bw:g} kg weighs {bw * 9.81:.0f} N)" if bw < lo else ""
        found.append(
            f"body.weight_N = {bw:g} N is outside the adult range [{lo:.0f}, {hi:.0f}] N{hint};"
            " every % BW depends on it"
        )
    fraction = params.arm_weight_N / bw
    lo_f, hi_f = ARM_FRACTION_RANGE
    if not lo_f <= fraction <= hi_f:
        found.append(
            f"the arm (arm.weight_N = {params.arm_weight_N:g} N) is {100 * fraction:.1f} % of the"
            f" body weight (body.weight_N = {bw:g} N); anthropometric tables give"
            f" {100 * lo_f:.1f}-{100 * hi_f:.0f} % (about 5 %)"
        )
    return found
