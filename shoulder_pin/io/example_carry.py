"""The shipped segmented-arm example: a lift with the elbow bending, and a 1 kg weight in the hand.

``shoulder_pin/data/example_carry.mot`` is the example recording of
:func:`~shoulder_pin.io.motion_files.make_example_recording` (synthetic, not a measurement)
scaled to a lift to shoulder height: the elevation from 10 to 80 deg (the recording's 10 to 130
deg, noise included, scaled by 70/120), the conjunct external rotation to 10 deg (halved), and
MoBL-ARMS's ``elbow_flexion`` rising from 10 to 70 deg along the same minimum-jerk curve
(``pro_sup`` 0). With 2 kg in the hand instead, the six muscles of the paper cannot hold the
flexed forearm near 80 deg of elevation (infeasible frames, reported as such); 1 kg they can.
``shoulder_pin/data/example_hand_load.xml`` (OpenSim ExternalLoads) and its data file
``example_hand_load.mot`` hold the weight of 1 kg, (0, -9.81, 0) N in ground, at the hand's
centre of mass for the shipped segmented arm (0.0684 m from the wrist), over the same times.
Regenerate them with ``python -c "import shoulder_pin.io.example_carry as e;
e.write_example_carry(force=True)"``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from shoulder_pin.io.atomic import atomic_writer
from shoulder_pin.io.motion_writing import make_example_recording, write_motion_file
from shoulder_pin.io.storage import write_sto
from shoulder_pin.model.motion import Motion

DATA = Path(__file__).resolve().parents[1] / "data"
CARRY_NAME, LOAD_XML_NAME, LOAD_MOT_NAME = (
    "example_carry.mot",
    "example_hand_load.xml",
    "example_hand_load.mot",
)
HAND_GRIP_M = 0.0684
"""Distance of the load from the wrist, down the hand (the shipped arm's hand COM) [m]."""

_XML = """<?xml version="1.0" encoding="UTF-8" ?>
<!-- A 1 kg weight in the hand, for shoulder_pin's segmented arm: written by
     shoulder_pin.io.example_carry.write_example_carry (synthetic example). -->
<OpenSimDocument Version="40000">
  <ExternalLoads name="example_hand_load">
    <objects>
      <ExternalForce name="weight_1kg">
        <applied_to_body>hand</applied_to_body>
        <force_expressed_in_body>ground</force_expressed_in_body>
        <point_expressed_in_body>hand</point_expressed_in_body>
        <force_identifier>hand_force_v</force_identifier>
        <point_identifier>hand_force_p</point_identifier>
        <torque_identifier>hand_torque_</torque_identifier>
        <data_source_name>Unassigned</data_source_name>
      </ExternalForce>
    </objects>
    <groups />
    <datafile>{datafile}</datafile>
  </ExternalLoads>
</OpenSimDocument>
"""


def make_example_carry() -> Motion:
    """The example recording with the elbow flexing from 10 to 70 deg (see the module docstring)."""
    base = make_example_recording()
    scale = np.array([1.0, 70.0 / 120.0, 0.5])
    start = np.array([0.0, -math.radians(10.0), 0.0])
    base = dataclasses.replace(
        base, q=start + (base.q - start) * scale, qd=base.qd * scale, qdd=base.qdd * scale
    )
    t = base.time_s
    s = np.clip((t - 0.25) / 2.0, 0.0, 1.0)
    moving = (t > 0.25) & (t < 2.25)
    amp = math.radians(60.0)
    q = np.zeros((t.size, 2))
    qd, qdd = np.zeros_like(q), np.zeros_like(q)
    q[:, 0] = math.radians(10.0) + amp * (10 * s**3 - 15 * s**4 + 6 * s**5)
    qd[:, 0] = np.where(moving, amp * (30 * s**2 - 60 * s**3 + 30 * s**4) / 2.0, 0.0)
    qdd[:, 0] = np.where(moving, amp * (60 * s - 180 * s**2 + 120 * s**3) / 4.0, 0.0)
    return dataclasses.replace(
        base,
        name="example-carry",
        metadata={
            **base.metadata,
            "kind": "synthetic recording (scaled)",
            "formula": "theta = -(10 deg + 70 deg mj(s)), psi = -10 deg mj(s), phi = 0,"
            " elbow_flexion = 10 deg + 60 deg mj(s), pro_sup = 0,"
            " mj(s) = 10 s^3 - 15 s^4 + 6 s^5, s = (t - 0.25 s) / 2 s clipped to [0, 1]",
            "noise": base.metadata["noise"] + ", scaled with the curve (not on the elbow)",
        },
        q_elbow=q,
        qd_elbow=qd,
        qdd_elbow=qdd,
    )


def write_example_carry(directory: str | Path | None = None, *, force: bool = False) -> list[Path]:
    """Write the example motion, the loads' data and the ExternalLoads file (default: data/)."""
    out = DATA if directory is None else Path(directory)
    motion = make_example_carry()
    t = motion.time_s
    zero = np.zeros_like(t)
    cols = {"time": t}
    for axis, value in zip("xyz", (zero, zero - 1.0 * 9.81, zero), strict=True):
        cols[f"hand_force_v{axis}"] = value
    for axis, value in zip("xyz", (zero, zero - HAND_GRIP_M, zero), strict=True):
        cols[f"hand_force_p{axis}"] = value
    for axis in "xyz":
        cols[f"hand_torque_{axis}"] = zero
    paths = [
        write_motion_file(out / CARRY_NAME, motion, force=force),
        write_sto(
            out / LOAD_MOT_NAME, cols, name="example_hand_load", in_degrees=False, force=force
        ),
    ]
    with atomic_writer(out / LOAD_XML_NAME, force=force) as fh:
        fh.write(_XML.format(datafile=LOAD_MOT_NAME))
    return [*paths, out / LOAD_XML_NAME]
