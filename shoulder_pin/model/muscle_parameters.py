"""The ``[muscles]`` section of a parameter file: one :class:`MuscleParameters` per muscle.

A file defines any number of muscles, with any names, one table each, in the order of the columns
of B, W and every output::

    [muscles.MD]
    long_name = "middle deltoid"      # optional (default: the name)
    pcsa_cm2 = 10.0                   # physiological cross-section area [cm^2]
    origin_mm = [2.0, 0.0, 33.0]      # on the scapula [mm]
    insertion_mm = [20.0, 0.0, -90.0] # on the humerus [mm]
    wrap_radius_mm = 30.0             # radius of the wrapping sphere [mm]
    wrap_centre_mm = [0.0, 0.0, 0.0]  # optional: its centre on the humerus (default: joint centre)

Points are written in Table 1's axes (X lateral, Y anterior, Z superior) and millimetres, from
the joint centre; the reader maps them once onto the model frame (x anterior, y superior,
z lateral) with :data:`TABLE_TO_MODEL` and converts to SI. The sphere belongs to the humerus (it
fits the humeral head and tuberosities), so an off-centre sphere turns with the humerus.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from shoulder_pin.errors import ParameterError
from shoulder_pin.model.parameter_fields import check_keys, point, ranged

MUSCLE_NAMES: tuple[str, ...] = ("MD", "AD", "PD", "SS", "SC", "IS")
"""The six muscles of the paper (Table 1), in the paper's order (the default file's muscle set)."""

# Table axes (X lateral, Y anterior, Z superior) -> model axes (x anterior, y superior, z lateral).
TABLE_TO_MODEL = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
"""Rotation matrix p_model = TABLE_TO_MODEL @ p_table (a proper rotation, det = +1)."""

NAME_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")
"""A muscle name: a letter, then letters, digits or ``_`` (it becomes part of column names)."""

_MUSCLE_SCALARS: dict[str, tuple[float, float, str]] = {
    "pcsa_cm2": (0.1, 200.0, "cm^2"),
    "wrap_radius_mm": (1.0, 200.0, "mm"),
}
_REQUIRED_KEYS = ("pcsa_cm2", "origin_mm", "insertion_mm", "wrap_radius_mm")
_MUSCLE_KEYS = ("long_name", *_REQUIRED_KEYS, "wrap_centre_mm")
_CENTRE_OFFSET_MM = (0.0, 200.0)  # plausible distance of a sphere centre from the joint


@dataclasses.dataclass(frozen=True)
class MuscleParameters:
    """One muscle, in the model frame and SI units.

    Attributes:
        name: short name (a column label: ``F_<name>_N``).
        long_name: anatomical name.
        pcsa_m2: physiological cross-section area [m^2].
        origin_scapula_m: origin in the scapula frame (equal to the fixed frame at the initial
            pose), shape (3,) [m].
        insertion_humerus_m: insertion in the humerus frame, shape (3,) [m].
        wrap_radius_m: radius of the wrapping sphere [m].
        wrap_centre_humerus_m: centre of the wrapping sphere in the humerus frame, shape (3,) [m];
            (0, 0, 0) is the joint centre.
    """

    name: str
    long_name: str
    pcsa_m2: float
    origin_scapula_m: tuple[float, float, float]
    insertion_humerus_m: tuple[float, float, float]
    wrap_radius_m: float
    wrap_centre_humerus_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _centre(node: Mapping[str, Any], where: str) -> np.ndarray:
    """The sphere centre [mm] in Table 1 axes; absent means the joint centre."""
    if "wrap_centre_mm" not in node:
        return np.zeros(3)
    return point(node, f"{where}.wrap_centre_mm", norm_mm=_CENTRE_OFFSET_MM)


def _one_muscle(name: Any, node: Any) -> MuscleParameters:
    where = f"muscles.{name}"
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise ParameterError(
            f"[{where}]: muscle name {name!r} must be a letter followed by at most 31 letters,"
            " digits or '_' (it becomes part of the column names, e.g. F_<name>_N)"
        )
    if not isinstance(node, Mapping):
        raise ParameterError(f"[{where}] must be a table of keys ({', '.join(_MUSCLE_KEYS)})")
    check_keys(node, _MUSCLE_KEYS, where)
    missing = [k for k in _REQUIRED_KEYS if k not in node]
    if missing:
        raise ParameterError(
            f"missing parameter(s) {', '.join(repr(f'{where}.{k}') for k in missing)} (a muscle"
            f" needs {', '.join(_REQUIRED_KEYS)}; long_name and wrap_centre_mm are optional)"
        )
    pcsa = ranged(node, f"{where}.pcsa_cm2", *_MUSCLE_SCALARS["pcsa_cm2"])
    radius = ranged(node, f"{where}.wrap_radius_mm", *_MUSCLE_SCALARS["wrap_radius_mm"])
    centre = _centre(node, where)
    if centre.any():
        sphere = f"the centre of its wrapping sphere, {where}.wrap_centre_mm = {centre.tolist()}"
    else:
        sphere = "the joint centre"
    points = {}
    for key in ("origin_mm", "insertion_mm"):
        p = point(node, f"{where}.{key}")
        dist = float(np.linalg.norm(p - centre))
        if dist <= radius:
            raise ParameterError(
                f"{where}.{key} = {p.tolist()}: {dist:.3g} mm from {sphere}, inside its wrapping"
                f" sphere of radius {where}.wrap_radius_mm = {radius:g} mm (a point must lie"
                " outside its sphere, checked at the initial pose)"
            )
        points[key] = TABLE_TO_MODEL @ p * 1e-3
    long_name = node.get("long_name", name)
    if not isinstance(long_name, str):
        raise ParameterError(f"{where}.long_name = {long_name!r}: must be a string")
    return MuscleParameters(
        name=name,
        long_name=long_name,
        pcsa_m2=pcsa * 1e-4,
        origin_scapula_m=_tuple3(points["origin_mm"]),
        insertion_humerus_m=_tuple3(points["insertion_mm"]),
        wrap_radius_m=radius * 1e-3,
        wrap_centre_humerus_m=_tuple3(TABLE_TO_MODEL @ centre * 1e-3),
    )


def _tuple3(p: np.ndarray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


def muscles_from_dict(muscles_raw: Mapping[str, Any]) -> tuple[MuscleParameters, ...]:
    """Validate the ``[muscles]`` table (file units, Table 1 axes) and convert it.

    Args:
        muscles_raw: muscle name -> table of its keys, in column order.

    Returns:
        The muscles in the file's order, model frame, SI units.

    Raises:
        ParameterError: no muscle, a bad or duplicate name (names differing only by case count as
            duplicates: they would collide in case-insensitive file systems and tools), or a bad
            muscle key; the message names the key at fault.
    """
    if not muscles_raw:
        raise ParameterError("[muscles] defines no muscle (give at least one [muscles.<name>])")
    seen: dict[str, str] = {}
    for name in muscles_raw:
        folded = str(name).casefold()
        if folded in seen:
            raise ParameterError(
                f"[muscles.{name}]: duplicate muscle name (same as [muscles.{seen[folded]}] up to"
                " case); every muscle needs its own name"
            )
        seen[folded] = str(name)
    return tuple(_one_muscle(name, node) for name, node in muscles_raw.items())
