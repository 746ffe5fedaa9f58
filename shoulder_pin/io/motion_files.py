"""Recorded movements in and out: OpenSim ``.mot``/``.sto`` and CSV files, smoothing, derivatives.

Reading gives a :class:`~shoulder_pin.model.motion.Motion` (YXY angles q = (phi, theta, psi)
[rad] and their first and second time derivatives on a uniform time base [s]); writing gives a
``.mot`` that OpenSim's upper-extremity model (Holzbaur et al. 2005, MoBL-ARMS) plays directly.

Column mapping (MoBL-ARMS coordinates <-> our Euler angles)
-----------------------------------------------------------
MoBL-ARMS builds the humerus orientation from three coordinates in degrees: ``elv_angle`` (plane
of elevation), ``shoulder_elv`` (elevation, >= 0 up) and ``shoulder_rot`` (axial rotation), plus a
hidden coordinate ``shoulder1_r2`` coupled to ``elv_angle`` with coefficient -1. The humerus
orientation relative to the thorax is therefore::

    R = Ry(elv_angle) R_{-x}(shoulder_elv) Ry(-elv_angle) Ry(shoulder_rot)
      = Ry(elv_angle) Rx(-shoulder_elv) Ry(shoulder_rot - elv_angle)

(thorax frame: x anterior, y superior, z lateral for the right arm, as ours). Comparing with ours,
R = Ry(phi) Rx(theta) Ry(psi), the mapping is exact, not an approximation::

    phi   = elv_angle - plane_offset
    theta = -shoulder_elv                    (elevation > 0  <=>  theta < 0, the paper's sign)
    psi   = shoulder_rot - elv_angle         (and back: shoulder_rot = psi + elv_angle)

Evidence, from the model files (the MuJoCo conversion of MoBL_ARMS in the user-in-the-box project,
``uitb/bm_models/mobl_arms/bm_model.xml``, which carries OpenSim's joint axes and couplings over):
``elv_angle`` axis (0.0048, 0.9991, 0.0424) ~ +y, range -90..130 deg; ``shoulder_elv`` axis
(-0.9983, 0.0023, 0.0589) ~ -x, range 0..180 deg, so a positive elevation swings the humeral axis
(-y) to +z, lateral: abduction, like theta < 0 here; ``shoulder1_r2`` axis ~ +y with the equality
``shoulder1_r2 = -1 * elv_angle``; ``shoulder_rot`` axis ~ +y (the humeral long axis, pointing
proximally), range -90..20 deg. Positive ``shoulder_rot`` turns a forearm pointing anterior (+x,
elbow at 90 deg) towards -z, medially: it is **internal** rotation, the same sense as our psi
(psi < 0 external). Other code that converts to MoBL coordinates uses the same product
``Ry(e) R_x(se) Ry(-e) R_rot(sr)``. The sternoclavicular/acromioclavicular rotations are undone by
the ``unrotscap``/``unrothum`` phantom joints, so the three coordinates are thoraco-humeral, like
our theta (the scapulohumeral rhythm is applied by our model, not read from the file).

Plane of elevation: MoBL's ``elv_angle = 0`` is the coronal plane (abduction), 90 deg forward
flexion; our phi = 0 is the scapular plane, positive forwards too. The scapular plane lies roughly
:data:`SCAPULAR_PLANE_ELV_ANGLE_DEG` = 30 deg forward of the coronal plane, but that angle is
subject-specific and not in the file, so the default ``plane_offset_deg`` is **0**: phi =
``elv_angle`` (a recorded coronal abduction is then simulated as a scapular-plane one). Pass
``plane_offset_deg=30`` to put the recording's coronal plane 30 deg behind our scapular plane.
The offset only moves phi; psi uses the full ``elv_angle`` (the coupling above).

``columns=("PLANE", "ELEVATION", "ROTATION")`` reads other column names with the same mapping;
``convention="yxy"`` instead takes the three columns as our (phi, theta, psi) themselves (ISB
YXY, theta < 0 for elevation). A column name ``"-"`` means "absent, 0". With the default names, a
file without ``elv_angle`` or ``shoulder_rot`` reads them as 0 (logged, and listed in the
metadata); a missing elevation column, or a missing explicitly named column, is an error.

The elbow: MoBL-ARMS's ``elbow_flexion`` (0 = straight, > 0 flexed) and ``pro_sup`` columns are
read when present, in the unit of the shoulder's columns, smoothed and differentiated with them,
into ``Motion.q_elbow`` (an absent one of the two reads as 0); a segmented arm uses them. Without
either column the elbow is straight, and ``metadata["elbow"]`` says so.

Units: ``.mot``/``.sto`` files say ``inDegrees=yes|no``; without it, the SIMM text "Angles are in
degrees" counts as yes; otherwise ``degrees`` must be given. CSV files take the units from the
``degrees`` argument, or from the column names if they all end in ``_deg`` or all in ``_rad``
(``elv_angle_deg`` etc. are found for the default names). An explicit ``degrees`` overrides the
header (logged). Radians beyond +-2 pi are refused as "values look like degrees".

Time base and smoothing
-----------------------
The time column is ``time`` (``.mot``/``.sto``, CSV) or ``time_s`` (CSV), strictly increasing. If
its steps vary by more than :data:`UNIFORM_RTOL` (relative), the angles are resampled onto a
uniform grid with the median step (or ``SmoothingOptions.dt_s``) by a cubic interpolating spline
(``scipy.interpolate.make_interp_spline``, k = 3), and the metadata says so. Then q, qd and qdd
come from one smoother (:class:`SmoothingOptions`):

* ``"savgol"`` (default): ``scipy.signal.savgol_filter`` with ``deriv`` = 0, 1, 2, a window of
  ``window_s`` = 0.25 s (rounded to an odd number of frames, at least ``polyorder + 2``) and
  ``polyorder`` = 3, ``mode="interp"`` (the last window's polynomial at the ends). One local cubic
  fit gives all three, so qd and qdd are consistent with q.
* ``"spline"``: ``scipy.interpolate.make_smoothing_spline`` (cubic, ``lam`` or GCV when ``None``)
  and its derivatives; natural end conditions force qdd -> 0 at both ends.
* ``"none"``: no smoothing, second-order central differences (``numpy.gradient``); for exact data.

The method and its settings go into ``Motion.metadata["smoothing"]``.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from shoulder_pin.errors import MotionError, MotionFileError
from shoulder_pin.io.csv_table import parse_csv_text
from shoulder_pin.io.recording_checks import recording_warnings
from shoulder_pin.io.storage import parse_sto_text
from shoulder_pin.io.text_table import TextTable
from shoulder_pin.model.motion import MAX_ABS_ANGLE_RAD, Motion
from shoulder_pin.model.smoothing import (  # noqa: F401 (MAX_POLYORDER, UNIFORM_RTOL re-exported)
    MAX_POLYORDER,
    UNIFORM_RTOL,
    SmoothingOptions,
    smooth_and_differentiate,
    uniform_grid,
)

logger = logging.getLogger(__name__)

DEFAULT_COLUMNS: tuple[str, str, str] = ("elv_angle", "shoulder_elv", "shoulder_rot")
"""MoBL-ARMS coordinate names: plane of elevation, elevation, axial rotation."""

ELBOW_COLUMNS: tuple[str, str] = ("elbow_flexion", "pro_sup")
"""MoBL-ARMS's elbow coordinates, read when present (a segmented arm uses them): elbow flexion
(0 straight) and forearm pronation-supination, same unit as the shoulder's columns."""

NO_COLUMN = "-"
"""A column name meaning "not in the file: 0"."""

SCAPULAR_PLANE_ELV_ANGLE_DEG = 30.0
"""Approximate ``elv_angle`` of the scapular plane [deg] (subject-specific; not a default)."""

MOBL_MAPPING = (
    "phi = elv_angle - plane_offset, theta = -shoulder_elv, psi = shoulder_rot - elv_angle"
)
YXY_MAPPING = "phi = PLANE, theta = ELEVATION, psi = ROTATION (our YXY angles as given)"

EXAMPLE_RECORDING_NAME = "example_recorded_abduction.mot"

_ROLES = ("plane", "elevation", "rotation")
_MOTION_SUFFIXES = (".mot", ".sto", ".csv")


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------


def state_labels(labels: Sequence[str], coordinate: str) -> list[str]:
    """OpenSim 4 / Moco state labels of a coordinate's value (``/jointset/J/<coordinate>/value``).

    Args:
        labels: a table's column labels.
        coordinate: a coordinate name, e.g. ``shoulder_elv``.
    """
    return [
        lab
        for lab in labels
        if lab.startswith("/") and lab.rstrip("/").split("/")[-2:] == [coordinate, "value"]
    ]


def _resolve_columns(
    table: TextTable, columns: Sequence[str] | None, is_csv: bool
) -> tuple[list[str | None], list[str]]:
    """Labels for (plane, elevation, rotation), None where absent; and the roles set to 0."""
    names = list(DEFAULT_COLUMNS if columns is None else columns)
    if len(names) != 3:
        raise MotionError(f"columns = {columns!r}: give three names (PLANE, ELEVATION, ROTATION)")
    resolved: list[str | None] = []
    zeroed: list[str] = []
    for role, name in zip(_ROLES, names, strict=True):
        name = name.strip()
        if name == NO_COLUMN:
            if role == "elevation":
                raise MotionError("the elevation column cannot be '-': it is the movement")
            resolved.append(None)
            zeroed.append(role)
            continue
        candidates = [name, *state_labels(table.labels, name)]
        if is_csv and columns is None:
            candidates += [name + "_deg", name + "_rad"]
        found = next((c for c in candidates if c in table.labels), None)
        if found is None and columns is None and role != "elevation":
            logger.warning("%s: no %r column: %s angle set to 0", table.path, name, role)
            resolved.append(None)
            zeroed.append(role)
            continue
        if found is None:
            raise MotionFileError(
                f"{table.path}: no column {name!r} for the {role} angle (line"
                f" {table.label_line} has the columns: {', '.join(table.labels)}); choose with"
                " --columns PLANE,ELEVATION,ROTATION ('-' for an absent one)"
            )
        resolved.append(found)
    return resolved, zeroed


def _elbow_columns(table: TextTable, is_csv: bool) -> list[str | None]:
    """Labels of the elbow's columns (:data:`ELBOW_COLUMNS`), None where absent."""
    found: list[str | None] = []
    for name in ELBOW_COLUMNS:
        candidates = [name, name + "_deg", name + "_rad"] if is_csv else [name]
        candidates += state_labels(table.labels, name)
        found.append(next((c for c in candidates if c in table.labels), None))
    return found


def _resolve_degrees(
    table: TextTable, labels: list[str | None], degrees: bool | None, is_csv: bool
) -> tuple[bool, str]:
    from_names: bool | None = None
    if is_csv:
        kinds = {
            "deg" if lab.endswith("_deg") else "rad" if lab.endswith("_rad") else ""
            for lab in labels
            if lab is not None
        }
        if kinds == {"deg"}:
            from_names = True
        elif kinds == {"rad"}:
            from_names = False
        elif len(kinds) > 1 and kinds & {"deg", "rad"}:
            raise MotionFileError(
                f"{table.path}: the angle columns {[x for x in labels if x]} mix units"
                " (_deg, _rad or no suffix); use one unit for all three"
            )
    if degrees is not None:
        if from_names is not None and from_names != degrees:
            raise MotionFileError(
                f"{table.path}: the column names say {'degrees' if from_names else 'radians'}"
                f" but {'degrees' if degrees else 'radians'} were asked for"
            )
        declared = table.header.get("inDegrees") if not is_csv else None
        if declared is not None and (str(declared).lower() == "yes") != degrees:
            logger.warning(
                "%s: header inDegrees=%s overridden: reading %s",
                table.path,
                declared,
                "degrees" if degrees else "radians",
            )
        return degrees, "argument"
    if from_names is not None:
        return from_names, "column names"
    if not is_csv:
        declared = table.header.get("inDegrees")
        if declared is not None:
            value = str(declared).strip().lower()
            if value not in ("yes", "no"):
                raise MotionFileError(
                    f"{table.path}: header inDegrees={declared!r}: expected 'yes' or 'no'"
                )
            return value == "yes", "inDegrees header"
        if "angles are in degrees" in str(table.header.get("comments", "")).lower():
            return True, "header text 'Angles are in degrees'"
        raise MotionFileError(
            f"{table.path}: the header has no inDegrees=yes|no line; say whether the angles are"
            " in degrees or radians (--degrees or --radians)"
        )
    raise MotionFileError(
        f"{table.path}: a CSV file does not say its angle unit; give --degrees or --radians, or"
        " name the columns *_deg or *_rad"
    )


def _check_time(table: TextTable, t: np.ndarray) -> None:
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        i = int(bad[0])
        raise MotionFileError(
            f"{table.path}, line {table.line_numbers[i + 1]}: time {t[i + 1]:.10g} s does not"
            f" increase (line {table.line_numbers[i]} has {t[i]:.10g} s); time must be strictly"
            " increasing"
        )


def _check_range(
    table: TextTable, labels: list[str | None], values: list[np.ndarray], in_degrees: bool
) -> None:
    limit = 360.0 if in_degrees else MAX_ABS_ANGLE_RAD
    for label, v in zip(labels, values, strict=True):
        if label is None:
            continue
        big = np.flatnonzero(np.abs(v) > limit)
        if big.size:
            i = int(big[0])
            hint = (
                "values look like degrees: the file says radians (inDegrees=no or --radians);"
                " use --degrees or correct the header"
                if not in_degrees
                else "beyond +-360 deg: not a joint angle"
            )
            raise MotionFileError(
                f"{table.path}, line {table.line_numbers[i]}, column {label!r}: {v[i]:g}"
                f" {'deg' if in_degrees else 'rad'}: {hint}"
            )
    if in_degrees:
        peak = max((float(np.max(np.abs(v))) for v in values), default=0.0)
        if 0.0 < peak <= MAX_ABS_ANGLE_RAD:
            logger.warning(
                "%s: read as degrees but no angle exceeds %.3g: are these radians?",
                table.path,
                peak,
            )


def read_motion_file(
    path: str | os.PathLike[str],
    *,
    columns: tuple[str, str, str] | None = None,
    degrees: bool | None = None,
    smoothing: SmoothingOptions | None = None,
    plane_offset_deg: float = 0.0,
    convention: Literal["mobl", "yxy"] = "mobl",
) -> Motion:
    """Read a recorded movement (``.mot``, ``.sto`` or ``.csv``) into a smoothed :class:`Motion`.

    Args:
        path: the file; its suffix chooses the format.
        columns: the (PLANE, ELEVATION, ROTATION) column names; default MoBL-ARMS's
            ``("elv_angle", "shoulder_elv", "shoulder_rot")``; ``"-"`` for an absent one (0).
        degrees: the angle unit; None takes it from the header (``inDegrees``) or, for CSV, from
            ``_deg``/``_rad`` column suffixes.
        smoothing: the smoother; default :class:`SmoothingOptions` ().
        plane_offset_deg: subtracted from the plane column [deg] (``"mobl"`` only): the file's
            plane-of-elevation angle of our scapular plane (see the module docstring).
        convention: ``"mobl"`` (MoBL-ARMS coordinates, the mapping of the module docstring) or
            ``"yxy"`` (the columns are phi, theta, psi).

    Returns:
        The motion: time_s (n,) [s] uniform, q, qd, qdd (n, 3) [rad, rad/s, rad/s^2]; metadata
        records the file, columns, units, mapping, resampling and smoothing.

    Raises:
        MotionFileError: the file is missing, empty or malformed; the message names the file and
            the line or column at fault (see :mod:`shoulder_pin.io.storage` and
            :mod:`shoulder_pin.io.csv_table` for the parsing errors).
        MotionError: bad arguments (columns, smoothing options).
    """
    p = Path(path)
    options = smoothing if smoothing is not None else SmoothingOptions()
    if convention not in ("mobl", "yxy"):
        raise MotionError(f"convention {convention!r}: choose 'mobl' or 'yxy'")
    suffix = p.suffix.lower()
    if p.exists() and suffix not in _MOTION_SUFFIXES:
        raise MotionFileError(
            f"{p}: unknown motion file type {suffix!r}: use {', '.join(_MOTION_SUFFIXES)}"
        )
    is_csv = suffix == ".csv"
    table = parse_csv_text(p) if is_csv else parse_sto_text(p)

    if is_csv:
        time_label = next((c for c in ("time", "time_s") if c in table.labels), None)
        if time_label is None:
            raise MotionFileError(
                f"{p}: no time column 'time' or 'time_s' (line {table.label_line} has the"
                f" columns: {', '.join(table.labels)})"
            )
    else:
        time_label = "time"
    labels, zeroed = _resolve_columns(table, columns, is_csv)
    in_degrees, units_source = _resolve_degrees(table, labels, degrees, is_csv)

    t = table.numeric_column(time_label, finite=True)
    values = [
        table.numeric_column(lab, finite=True) if lab is not None else np.zeros(table.n_rows)
        for lab in labels
    ]
    _check_time(table, t)
    _check_range(table, labels, values, in_degrees)
    elbow_labels = _elbow_columns(table, is_csv)
    elbow_values = [
        table.numeric_column(lab, finite=True) if lab is not None else np.zeros(table.n_rows)
        for lab in elbow_labels
    ]
    _check_range(table, elbow_labels, elbow_values, in_degrees)

    warnings = recording_warnings(
        p, t, np.column_stack(values) * (1.0 if in_degrees else 180 / math.pi)
    )
    for text in warnings:
        logger.info("%s", text)
    scale = math.pi / 180.0 if in_degrees else 1.0
    plane, elevation, rotation = (v * scale for v in values)
    if convention == "mobl":
        q_raw = np.column_stack(
            [plane - math.radians(plane_offset_deg), -elevation, rotation - plane]
        )
    else:
        q_raw = np.column_stack([plane, elevation, rotation])

    if t.size < 2:
        raise MotionFileError(
            f"{p}: 1 frame; the smoother ({options.method}) needs at least"
            f" {options.frames_needed(math.inf)} frames (more for a window longer than that)"
        )
    if any(elbow_labels):
        q_raw = np.column_stack([q_raw, *(v * scale for v in elbow_values)])
    t_u, q_u, dt, resampling = uniform_grid(t, q_raw, options)
    need = options.frames_needed(dt)
    if t_u.size < need:
        raise MotionFileError(
            f"{p}: {t_u.size} frames at dt = {dt:.6g} s; the smoother ({options.method}"
            + (
                f", window {options.window_s:g} s, polyorder {options.polyorder}"
                if options.method == "savgol"
                else ""
            )
            + f") needs at least {need} frames: give a longer recording or a shorter window"
        )
    q, qd, qdd = smooth_and_differentiate(q_u, dt, options)
    elbow = {}
    if any(elbow_labels):
        elbow = {"q_elbow": q[:, 3:], "qd_elbow": qd[:, 3:], "qdd_elbow": qdd[:, 3:]}
        q, qd, qdd = q[:, :3], qd[:, :3], qdd[:, :3]

    metadata: dict[str, Any] = {
        "kind": "recorded",
        "source_file": str(p),
        "format": suffix.lstrip("."),
        "file_name_field": table.header.get("name", ""),
        "columns": dict(zip(_ROLES, labels, strict=True)),
        "zero_columns": zeroed,
        "time_column": time_label,
        "convention": convention,
        "mapping": MOBL_MAPPING if convention == "mobl" else YXY_MAPPING,
        "plane_offset_deg": plane_offset_deg if convention == "mobl" else 0.0,
        "angles_in_file": "degrees" if in_degrees else "radians",
        "units_source": units_source,
        "file_frames": int(table.n_rows),
        "resampled": resampling is not None,
        "resampling": resampling,
        "smoothing": options.describe(dt),
        "source_header": {k: v for k, v in table.header.items() if k != "comments"},
        "warnings": warnings,
        "elbow": (
            f"columns {', '.join(lab or '- (0)' for lab in elbow_labels)}"
            if any(elbow_labels)
            else f"no {' or '.join(ELBOW_COLUMNS)} column: elbow straight, forearm at 0"
        ),
    }
    try:
        return Motion(name=p.name, time_s=t_u, q=q, qd=qd, qdd=qdd, metadata=metadata, **elbow)
    except MotionError as exc:
        raise MotionFileError(f"{p}: {exc}") from exc
