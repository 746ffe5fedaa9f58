"""The ``[muscles]`` section of a parameter file: one :class:`MuscleParameters` per muscle.

Points are written in Table 1's axes (X lateral, Y anterior, Z superior) and millimetres; the
reader maps them once onto the model frame (x anterior, y superior, z lateral) with
:data:`TABLE_TO_MODEL` and converts to SI.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from shoulder_pin.errors import ParameterError
from shoulder_pin.model.parameter_fields import check_keys, point, ranged

MUSCLE_NAMES: tuple[str, ...] = ("MD", "AD", "PD", "SS", "SC", "IS")
"""The six muscles of the paper, in the paper's order."""

# Table axes (X lateral, Y anterior, Z superior) -> model axes (x anterior, y superior, z lateral).
TABLE_TO_MODEL = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
"""Rotation matrix p_model = TABLE_TO_MODEL @ p_table (a proper rotation, det = +1)."""

_MUSCLE_SCALARS: dict[str, tuple[float, float, str]] = {
    "pcsa_cm2": (0.1, 200.0, "cm^2"),
    "wrap_radius_mm": (1.0, 200.0, "mm"),
}
_MUSCLE_KEYS = ("long_name", "pcsa_cm2", "insertion_mm", "origin_mm", "wrap_radius_mm")


@dataclasses.dataclass(frozen=True)
class MuscleParameters:
    """One muscle of Table 1, in the model frame and SI units.

    Attributes:
        name: short name (MD, AD, PD, SS, SC, IS).
        long_name: anatomical name.
        pcsa_m2: physiological cross-section area [m^2].
        origin_scapula_m: origin in the scapula frame (equal to the fixed frame at the initial
            pose), shape (3,) [m].
        insertion_humerus_m: insertion in the humerus frame, shape (3,) [m].
        wrap_radius_m: radius of the wrapping sphere centred on the joint [m].
    """

    name: str
    long_name: str
    pcsa_m2: float
    origin_scapula_m: tuple[float, float, float]
    insertion_humerus_m: tuple[float, float, float]
    wrap_radius_m: float


def muscles_from_dict(muscles_raw: Mapping[str, Any]) -> tuple[MuscleParameters, ...]:
    """Validate the ``[muscles]`` table (file units, Table 1 axes) and convert it.

    Args:
        muscles_raw: muscle name -> table of its keys.

    Returns:
        The muscles in the paper's order, model frame, SI units.

    Raises:
        ParameterError: names the muscle key at fault.
    """
    missing = [m for m in MUSCLE_NAMES if m not in muscles_raw]
    if missing:
        raise ParameterError(
            f"missing muscle(s) {', '.join(missing)} in [muscles] (the model needs"
            f" {', '.join(MUSCLE_NAMES)})"
        )
    check_keys(muscles_raw, MUSCLE_NAMES, "muscles")
    muscles = []
    for name in MUSCLE_NAMES:
        node = muscles_raw[name]
        where = f"muscles.{name}"
        if not isinstance(node, Mapping):
            raise ParameterError(f"[{where}] must be a table")
        check_keys(node, _MUSCLE_KEYS, where)
        pcsa = ranged(node, f"{where}.pcsa_cm2", *_MUSCLE_SCALARS["pcsa_cm2"])
        radius = ranged(node, f"{where}.wrap_radius_mm", *_MUSCLE_SCALARS["wrap_radius_mm"])
        points = {}
        for key in ("origin_mm", "insertion_mm"):
            p = point(node, f"{where}.{key}")
            if np.linalg.norm(p) <= radius:
                raise ParameterError(
                    f"{where}.{key} = {[float(x) for x in p]}: {np.linalg.norm(p):.3g} mm from"
                    " the joint centre, inside its wrapping sphere of radius"
                    f" {where}.wrap_radius_mm = {radius:g} mm (a point must lie outside its sphere)"
                )
            points[key] = TABLE_TO_MODEL @ p * 1e-3
        long_name = node.get("long_name", name)
        if not isinstance(long_name, str):
            raise ParameterError(f"{where}.long_name = {long_name!r}: must be a string")
        muscles.append(
            MuscleParameters(
                name=name,
                long_name=long_name,
                pcsa_m2=pcsa * 1e-4,
                origin_scapula_m=tuple(float(x) for x in points["origin_mm"]),
                insertion_humerus_m=tuple(float(x) for x in points["insertion_mm"]),
                wrap_radius_m=radius * 1e-3,
            )
        )
    return tuple(muscles)
