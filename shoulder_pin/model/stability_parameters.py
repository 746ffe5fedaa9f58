"""The ``[stability]`` section of the parameter file: how the glenoid keeps the head in place.

Optional in a file: a file without it gets the packaged default's section (``mode = "off"``, the
paper), so that ``--set stability.mode=constraint`` works on any file. See
``shoulder_pin/data/default.toml`` for the provenance of the default border.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from shoulder_pin.errors import ParameterError
from shoulder_pin.model.parameter_fields import check_keys, ranged

STABILITY_MODES: tuple[str, ...] = ("off", "constraint", "penalty")
"""``off``: the paper (the direction is only measured); ``constraint``: the reaction is kept inside
the border; ``penalty``: a quadratic penalty on the shear in the glenoid frame."""

STABILITY_SHAPES: tuple[str, ...] = ("circle", "ellipse")
"""``circle``: one half angle about the normal; ``ellipse``: superior-inferior and
anterior-posterior half angles."""

_SCALARS: dict[str, tuple[float, float, str]] = {
    "half_angle_deg": (0.1, 89.0, "deg"),
    "half_angle_si_deg": (0.1, 89.0, "deg"),
    "half_angle_ap_deg": (0.1, 89.0, "deg"),
    "penalty_weight": (0.0, 1e12, "-"),
    "glenoid_distance_mm": (1.0, 200.0, "mm"),
}
_CHOICES: dict[str, tuple[str, ...]] = {"mode": STABILITY_MODES, "shape": STABILITY_SHAPES}
KEYS: tuple[str, ...] = (*_CHOICES, *_SCALARS)
"""The keys of the section."""


@dataclasses.dataclass(frozen=True)
class StabilityParameters:
    """The ``[stability]`` section, in SI units.

    Attributes:
        mode: one of :data:`STABILITY_MODES`.
        shape: one of :data:`STABILITY_SHAPES`.
        half_angle_rad: half angle of the circular border about the glenoid normal [rad].
        half_angle_si_rad: superior-inferior half angle of the elliptic border [rad].
        half_angle_ap_rad: anterior-posterior half angle of the elliptic border [rad].
        penalty_weight: in ``penalty`` mode, the cost of the shear relative to the muscles':
            ``penalty_weight * mean(E) * |R_t|^2`` is added to F^T E F, with |R_t| the shear [N]
            and mean(E) the mean muscle cost weight (a newton of shear then costs
            ``penalty_weight`` times what a newton of an average muscle's force costs) [-].
        glenoid_distance_m: distance of the glenoid plane from the joint centre, where the border
            is drawn and the reaction's line meets the glenoid [m].
    """

    mode: str
    shape: str
    half_angle_rad: float
    half_angle_si_rad: float
    half_angle_ap_rad: float
    penalty_weight: float
    glenoid_distance_m: float

    @property
    def half_angles_rad(self) -> tuple[float, float]:
        """The border's (superior-inferior, anterior-posterior) half angles of ``shape`` [rad]."""
        if self.shape == "circle":
            return self.half_angle_rad, self.half_angle_rad
        return self.half_angle_si_rad, self.half_angle_ap_rad

    @property
    def border_ratios(self) -> np.ndarray:
        """The border's stability ratios (si, ap): tangents of the half angles, shape (2,)."""
        return np.tan(np.array(self.half_angles_rad))


def stability_from_dict(node: Any) -> StabilityParameters:
    """Validate the ``[stability]`` table (file units) and convert it to SI.

    Raises:
        ParameterError: an unknown or missing key, or a bad value, named ``stability.<key>``.
    """
    if not isinstance(node, Mapping):
        raise ParameterError(f"[stability] must be a table of keys, got {node!r}")
    check_keys(node, KEYS, "stability")
    s: dict[str, str] = {}
    for key, choices in _CHOICES.items():
        if key not in node:
            raise ParameterError(f"missing parameter 'stability.{key}'")
        if node[key] not in choices:
            raise ParameterError(
                f"stability.{key} = {node[key]!r}: must be {' or '.join(map(repr, choices))}"
            )
        s[key] = node[key]
    v = {key: ranged(node, f"stability.{key}", *spec) for key, spec in _SCALARS.items()}
    return StabilityParameters(
        mode=s["mode"],
        shape=s["shape"],
        half_angle_rad=math.radians(v["half_angle_deg"]),
        half_angle_si_rad=math.radians(v["half_angle_si_deg"]),
        half_angle_ap_rad=math.radians(v["half_angle_ap_deg"]),
        penalty_weight=v["penalty_weight"],
        glenoid_distance_m=v["glenoid_distance_mm"] * 1e-3,
    )
