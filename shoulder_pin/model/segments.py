"""The segmented arm: humerus, forearm and hand from an anthropometric table, scaled to a body.

A parameter file may hold a ``[segments]`` section (``shoulder_pin/data/segmented_arm.toml``): the
table's fractions per segment (mass of body mass, length of body height, centre of mass along the
segment from its proximal joint, radii of gyration of the segment length) and the body height. The
loader scales them by the body weight (``body.weight_N``) and height into :class:`SegmentedArm`.

Segment frames (each at its proximal joint centre, axes of the model frame when the arm hangs with
the elbow straight): x anterior, y superior (the segment's long axis is -y), z lateral. The elbow
flexes about z (a positive angle brings the forearm of a hanging arm forwards, +x); the forearm
turns (pronation-supination) about its long axis y, carrying the hand. The centres of mass lie on
the long axes; the inertia tensors are diagonal in the segment frames, with the radii of gyration
about the sagittal axis (anteroposterior, x), the longitudinal axis (y) and the transverse axis
(mediolateral, z).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from shoulder_pin.errors import ParameterError

SEGMENT_NAMES: tuple[str, ...] = ("upper_arm", "forearm", "hand")
"""The segments of the chain, proximal to distal."""

DISTAL_JOINTS: tuple[str, ...] = ("elbow_flexion", "pro_sup")
"""The joints beyond the shoulder, MoBL-ARMS's coordinate names: elbow flexion (about the
humerus' z at the elbow) and pronation-supination (about the forearm's long axis y, at the
wrist, carrying the hand)."""

_FRACTIONS: dict[str, tuple[float, float]] = {
    "mass_fraction": (1e-4, 0.2),
    "length_fraction": (0.01, 0.5),
    "com_fraction": (0.0, 1.0),
}
_GYRATION_RANGE = (0.0, 1.0)
_HEIGHT_RANGE_M = (0.5, 2.5)
_SEGMENT_KEYS = (*_FRACTIONS, "gyration_fractions", "length_note")
_TOP_KEYS = ("table", "body_height_m", *SEGMENT_NAMES)


@dataclasses.dataclass(frozen=True)
class Segment:
    """One rigid segment, SI units, in its own frame (origin at its proximal joint).

    Attributes:
        name: one of :data:`SEGMENT_NAMES`.
        mass_kg: mass [kg].
        length_m: proximal to distal joint centre (the hand: wrist to its reference point) [m].
        com_m: distance of the centre of mass from the proximal joint, along -y [m].
        inertia_com_kgm2: diagonal of the inertia at the centre of mass, about (x, y, z)
            [kg m^2].
    """

    name: str
    mass_kg: float
    length_m: float
    com_m: float
    inertia_com_kgm2: tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class SegmentedArm:
    """Humerus, forearm and hand scaled to one body.

    Attributes:
        segments: upper arm, forearm, hand (in :data:`SEGMENT_NAMES` order).
        table: the source table, as the file names it.
        body_height_m: the body height used for the lengths [m].
    """

    segments: tuple[Segment, ...]
    table: str
    body_height_m: float

    def segment(self, name: str) -> Segment:
        """The segment called ``name`` (one of :data:`SEGMENT_NAMES`)."""
        for s in self.segments:
            if s.name == name:
                return s
        raise ParameterError(f"no segment {name!r}: choose one of {', '.join(SEGMENT_NAMES)}")

    @property
    def mass_kg(self) -> float:
        """Mass of the whole arm [kg]."""
        return float(sum(s.mass_kg for s in self.segments))

    def straight_arm(self) -> tuple[float, float, np.ndarray]:
        """The arm as one rigid body with the elbow straight and the forearm at 0.

        Returns:
            mass [kg], distance of its centre of mass below the shoulder [m], and the diagonal of
            its inertia at that centre of mass, shape (3,), about (x, y, z) [kg m^2].
        """
        offsets = self.proximal_offsets_m()
        m = np.array([s.mass_kg for s in self.segments])
        y = np.array([o + s.com_m for o, s in zip(offsets, self.segments, strict=True)])
        mass = float(m.sum())
        com = float(m @ y / mass)
        inertia = np.sum([s.inertia_com_kgm2 for s in self.segments], axis=0)
        parallel = float(m @ (y - com) ** 2)  # about x and z, not about the long axis y
        return mass, com, inertia + np.array([parallel, 0.0, parallel])

    def proximal_offsets_m(self) -> tuple[float, float, float]:
        """Distance of each segment's proximal joint below the shoulder, elbow straight [m]."""
        upper, fore = self.segments[0].length_m, self.segments[1].length_m
        return (0.0, upper, upper + fore)


def _fraction(node: Mapping[str, Any], where: str, key: str, lo: float, hi: float) -> float:
    if key not in node:
        raise ParameterError(f"missing parameter '{where}.{key}'")
    value = node[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"{where}.{key} = {value!r}: must be a finite number")
    if not lo <= value <= hi:
        raise ParameterError(f"{where}.{key} = {value:g}: out of the plausible range [{lo}, {hi}]")
    return float(value)


def _check_keys(node: Mapping[str, Any], allowed: tuple[str, ...], where: str) -> None:
    unknown = sorted(set(node) - set(allowed))
    if unknown:
        raise ParameterError(
            f"unknown parameter key(s) {', '.join(repr(f'{where}.{k}') for k in unknown)}"
            f" (allowed in [{where}]: {', '.join(allowed)})"
        )


def segmented_arm_from_dict(
    raw: Mapping[str, Any], body_weight_N: float, gravity_mps2: float
) -> SegmentedArm:
    """Validate a ``[segments]`` section (file units: fractions, metres) and scale it.

    Args:
        raw: the section as parsed from TOML.
        body_weight_N: body weight [N]; the segment masses are fractions of weight / g.
        gravity_mps2: magnitude of gravity [m/s^2].

    Returns:
        The arm scaled to the body.

    Raises:
        ParameterError: a missing, unknown or implausible key, named (``segments.forearm.…``).
    """
    if not isinstance(raw, Mapping):
        raise ParameterError(f"[segments] must be a table of keys, got {raw!r}")
    _check_keys(raw, _TOP_KEYS, "segments")
    table = raw.get("table")
    if not isinstance(table, str) or not table.strip():
        raise ParameterError(
            "segments.table: missing or not a string (name the anthropometric table used)"
        )
    height = _fraction(raw, "segments", "body_height_m", *_HEIGHT_RANGE_M)
    body_mass = body_weight_N / gravity_mps2
    segments = []
    for name in SEGMENT_NAMES:
        where = f"segments.{name}"
        node = raw.get(name)
        if not isinstance(node, Mapping):
            raise ParameterError(f"missing section [{where}]")
        _check_keys(node, _SEGMENT_KEYS, where)
        f = {key: _fraction(node, where, key, *rng) for key, rng in _FRACTIONS.items()}
        gyr = node.get("gyration_fractions")
        if (
            not isinstance(gyr, (list, tuple))
            or len(gyr) != 3
            or any(isinstance(g, bool) or not isinstance(g, (int, float)) for g in gyr)
            or not all(_GYRATION_RANGE[0] <= g <= _GYRATION_RANGE[1] for g in gyr)
        ):
            raise ParameterError(
                f"{where}.gyration_fractions = {gyr!r}: must be three numbers in [0, 1], the radii"
                " of gyration about the sagittal (x), longitudinal (y) and transverse (z) axes as"
                " fractions of the segment length"
            )
        mass = f["mass_fraction"] * body_mass
        length = f["length_fraction"] * height
        inertia = tuple(float(mass * (g * length) ** 2) for g in gyr)
        segments.append(Segment(name, mass, length, f["com_fraction"] * length, inertia))
    return SegmentedArm(segments=tuple(segments), table=table, body_height_m=height)


def with_segments(raw: Mapping[str, Any]) -> tuple[SegmentedArm | None, Mapping[str, Any]]:
    """The segmented arm of a parsed parameter file, and the file as the rigid-arm parser reads it.

    Without ``[segments]``: (None, raw). With it, ``[arm]`` and ``load.distance_m`` must be
    absent: they are derived from the segments (the straight arm's weight, centre-of-mass
    distance and inertias, the transverse ones averaged over x and z; the hand's centre of mass
    with the elbow straight), so that every rigid-arm quantity of
    :class:`~shoulder_pin.model.parameters.ModelParameters` describes the straight arm.

    Raises:
        ParameterError: both ``[arm]`` and ``[segments]``, or a bad segment key (named).
    """
    from shoulder_pin.model.parameter_fields import ranged

    if "segments" not in raw:
        return None, raw
    if "arm" in raw:
        raise ParameterError(
            "[arm] and [segments] exclude each other: the segmented arm's mass, centre of mass and"
            " inertia come from [segments] (remove [arm])"
        )
    load = raw.get("load")
    if isinstance(load, Mapping) and "distance_m" in load:
        raise ParameterError(
            "load.distance_m: the segmented arm holds the load at the hand's centre of mass"
            " (remove load.distance_m)"
        )
    body = raw.get("body")
    if not isinstance(body, Mapping):
        raise ParameterError("missing section [body] (the segments scale with body.weight_N)")
    weight = ranged(body, "body.weight_N", 50.0, 5000.0, "N")
    g = ranged(body, "body.gravity_mps2", 0.1, 100.0, "m/s^2")
    arm = segmented_arm_from_dict(raw["segments"], weight, g)
    mass, com, inertia = arm.straight_arm()
    hand = arm.segment("hand")
    derived = {
        "weight_N": mass * g,
        "com_distance_m": com,
        "inertia_longitudinal_kgm2": float(inertia[1]),
        "inertia_transverse_kgm2": float(0.5 * (inertia[0] + inertia[2])),
    }
    load_out = {**(load if isinstance(load, Mapping) else {})}
    load_out["distance_m"] = arm.proximal_offsets_m()[2] + hand.com_m
    rest = {k: v for k, v in raw.items() if k != "segments"}
    return arm, {**rest, "arm": derived, "load": load_out}
