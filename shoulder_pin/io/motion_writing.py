"""Recorded movements out: a :class:`~shoulder_pin.model.motion.Motion` as an OpenSim ``.mot``.

Also the shipped example recording (synthetic, regenerable). The column mapping is documented in
:mod:`shoulder_pin.io.motion_files`.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin.io.motion_files import ELBOW_COLUMNS, EXAMPLE_RECORDING_NAME, MOBL_MAPPING
from shoulder_pin.io.storage import write_sto
from shoulder_pin.model.motion import Motion

# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------


def motion_to_mobl_deg(motion: Motion, plane_offset_deg: float = 0.0) -> dict[str, np.ndarray]:
    """The MoBL-ARMS columns of a motion (the inverse of the reading mapping).

    Returns:
        ``time`` [s] and ``elv_angle``, ``shoulder_elv``, ``shoulder_rot`` [deg], each shape (n,);
        also ``elbow_flexion`` and ``pro_sup`` [deg] if the motion has the elbow's angles.
    """
    phi, theta, psi = motion.q.T
    elv_angle = phi + math.radians(plane_offset_deg)
    return {
        "time": np.array(motion.time_s),
        "elv_angle": np.degrees(elv_angle),
        "shoulder_elv": np.degrees(-theta) + 0.0,  # + 0.0: no "-0.0" in the file
        "shoulder_rot": np.degrees(psi + elv_angle),
        **(
            {}
            if motion.q_elbow is None
            else {name: np.degrees(motion.q_elbow[:, j]) for j, name in enumerate(ELBOW_COLUMNS)}
        ),
    }


def write_motion_file(
    path: str | os.PathLike[str],
    motion: Motion,
    *,
    force: bool = False,
    plane_offset_deg: float = 0.0,
) -> Path:
    """Write a motion as an OpenSim ``.mot`` for MoBL-ARMS (``inDegrees=yes``), atomically.

    Columns: ``time`` [s], ``elv_angle``, ``shoulder_elv``, ``shoulder_rot`` [deg], by the inverse
    of the reading mapping (elv_angle = phi + offset, shoulder_elv = -theta, shoulder_rot = psi +
    elv_angle); :func:`read_motion_file` with the same offset gives q back. The motion's metadata
    goes into the header as ``key=value`` lines (not the derivatives: OpenSim recomputes them).

    Args:
        path: the file to write (parents are created).
        motion: the movement.
        force: overwrite an existing file.
        plane_offset_deg: see :func:`read_motion_file` [deg].

    Returns:
        The path written.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is false.
    """
    meta: dict[str, Any] = {
        "written_by": "shoulder_pin.io.motion_writing.write_motion_file",
        "mapping": MOBL_MAPPING,
        "plane_offset_deg": plane_offset_deg,
    }
    meta.update({f"motion_{k}": v for k, v in motion.metadata.items()})
    return write_sto(
        path,
        motion_to_mobl_deg(motion, plane_offset_deg),
        name=motion.name,
        in_degrees=True,
        metadata=meta,
        force=force,
    )


# --------------------------------------------------------------------------------------------
# The shipped example
# --------------------------------------------------------------------------------------------


def example_recording_path() -> Path:
    """Path of the packaged example file ``data/example_recorded_abduction.mot``."""
    return Path(__file__).resolve().parents[1] / "data" / EXAMPLE_RECORDING_NAME


def _lcg_uniform(n: int, seed: int) -> np.ndarray:
    """``n`` numbers in [-1, 1) from a 32-bit linear congruential generator (Numerical Recipes).

    Pure integer arithmetic, so the same on every platform and NumPy version.
    """
    out = np.empty(n)
    state = seed
    for i in range(n):
        state = (1664525 * state + 1013904223) % 2**32
        out[i] = state / 2**31 - 1.0
    return out


def make_example_recording() -> Motion:
    """A synthetic "recorded" scapular-plane abduction: a smooth curve plus deterministic noise.

    0.25 s at rest at 10 deg elevation, a 2 s minimum-jerk elevation to 130 deg with a conjunct
    external rotation of 20 deg (psi from 0 to -20 deg), 0.25 s at rest; phi = 0; 100 Hz (251
    frames). Noise: uniform, +-0.1 deg, on each angle, from a fixed integer generator. q holds the
    noisy angles; qd and qdd are the analytic derivatives of the smooth curve (the truth a smoother
    should recover). This is not a measurement.
    """
    rate_hz, rest_s, move_s = 100.0, 0.25, 2.0
    n = round((2 * rest_s + move_s) * rate_hz) + 1
    t = np.arange(n) / rate_hz
    s = np.clip((t - rest_s) / move_s, 0.0, 1.0)
    moving = (t > rest_s) & (t < rest_s + move_s)
    shape = np.stack(
        [
            10 * s**3 - 15 * s**4 + 6 * s**5,
            np.where(moving, (30 * s**2 - 60 * s**3 + 30 * s**4) / move_s, 0.0),
            np.where(moving, (60 * s - 180 * s**2 + 120 * s**3) / move_s**2, 0.0),
        ]
    )
    start, amplitude, rotation = math.radians(10.0), math.radians(120.0), math.radians(-20.0)
    q = np.zeros((3, n, 3))
    q[:, :, 1] = -amplitude * shape
    q[0, :, 1] -= start
    q[:, :, 2] = rotation * shape
    noise_rad = math.radians(0.1) * _lcg_uniform(3 * n, seed=20050).reshape(n, 3)
    return Motion(
        name="example-recorded-abduction",
        time_s=t,
        q=q[0] + noise_rad,
        qd=q[1],
        qdd=q[2],
        metadata={
            "kind": "synthetic recording",
            "note": "generated by shoulder_pin.io.motion_writing.make_example_recording() from a"
            " smooth curve plus deterministic noise; not a measurement",
            "formula": "theta = -(10 deg + 120 deg mj(s)), psi = -20 deg mj(s), phi = 0,"
            " mj(s) = 10 s^3 - 15 s^4 + 6 s^5, s = (t - 0.25 s) / 2 s clipped to [0, 1]",
            "noise": "uniform +-0.1 deg per angle, 32-bit LCG (1664525, 1013904223), seed 20050",
            "qd_qdd": "analytic derivatives of the smooth curve (without the noise)",
            "rate_hz": rate_hz,
        },
    )


def write_example_recording(
    path: str | os.PathLike[str] | None = None, *, force: bool = False
) -> Path:
    """Write :func:`make_example_recording` as a ``.mot`` (default: the packaged file).

    Regenerate the shipped file with ``python -c "import shoulder_pin.io.motion_writing as m;
    m.write_example_recording(force=True)"``.
    """
    return write_motion_file(
        example_recording_path() if path is None else path, make_example_recording(), force=force
    )
