"""Readers and checks for the fields of a parameter file (nested dicts in file units).

Each reader takes the table that holds a key and the key's full dotted name
(``"muscles.MD.pcsa_cm2"``), and raises :class:`ParameterError` naming that key when the value is
missing, of the wrong type, not finite or out of its plausible range. The sections of
:mod:`shoulder_pin.model.parameters` and :mod:`shoulder_pin.model.muscle_parameters` are built from
these readers, so every section reports a bad value the same way.
"""

from __future__ import annotations

import copy
import math
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from shoulder_pin.errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

POINT_NORM_MM = (1.0, 1000.0)
"""Plausible distance of a point of the file from the joint centre [mm] (catches metres)."""


def readonly(a: np.ndarray) -> np.ndarray:
    """Mark an array read-only and return it."""
    a.setflags(write=False)
    return a


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested tables -> {dotted file key: value}."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def set_key(raw: dict[str, Any], key: str, value: Any) -> None:
    """Set an existing dotted file key of ``raw`` in place.

    Raises:
        ParameterError: the key, or a section on its way, does not exist.
    """
    parts = key.split(".")
    node: Any = raw
    for i, part in enumerate(parts[:-1]):
        if not isinstance(node, dict):
            raise ParameterError(
                f"unknown parameter key {key!r}: {'.'.join(parts[:i])!r} is a value, not a section"
            )
        if part not in node:
            raise ParameterError(
                f"unknown parameter key {key!r}: no section {'.'.join(parts[: i + 1])!r}"
                f" (sections: {', '.join(sorted(node)) if isinstance(node, dict) else '-'})"
            )
        node = node[part]
    if not isinstance(node, dict):
        raise ParameterError(
            f"unknown parameter key {key!r}: {'.'.join(parts[:-1])!r} is a value, not a section"
        )
    if parts[-1] not in node:
        known = ", ".join(sorted(node))
        raise ParameterError(f"unknown parameter key {key!r} (known here: {known})")
    node[parts[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one ``KEY=VALUE`` override from the command line (VALUE as a TOML value or a string).

    Raises:
        ParameterError: no ``=`` in the text.
    """
    if "=" not in text:
        raise ParameterError(f"override {text!r} is not KEY=VALUE (e.g. rhythm.scapular_ratio=0.5)")
    key, _, value = text.partition("=")
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()
    return key.strip(), parsed


def number(raw: Mapping[str, Any], section: str, key: str) -> float:
    """The finite number ``raw[key]``, named ``section.key`` in errors."""
    name = f"{section}.{key}"
    if key not in raw:
        raise ParameterError(f"missing parameter {name!r}")
    value = raw[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} = {value!r}: must be a number")
    try:
        value = float(value)
    except OverflowError:
        raise ParameterError(
            f"{name} = an integer of {len(str(abs(value)))} digits: too large, must be a finite"
            " number"
        ) from None
    if not math.isfinite(value):
        raise ParameterError(f"{name} = {value}: must be finite")
    return value


def ranged(raw: Mapping[str, Any], name: str, lo: float, hi: float, unit: str) -> float:
    """The number at dotted key ``name`` (its last part read from ``raw``), within [lo, hi]."""
    section, _, key = name.rpartition(".")
    if key not in raw:
        raise ParameterError(
            f"missing parameter {name!r} (a number in {unit}, plausible range [{lo:g}, {hi:g}])"
        )
    value = number(raw, section, key)
    if not lo <= value <= hi:
        if unit == "-":  # a pure number: no unit to check
            raise ParameterError(f"{name} = {value:g}: out of the range [{lo:g}, {hi:g}]")
        raise ParameterError(
            f"{name} = {value:g} {unit}: out of the plausible range [{lo:g}, {hi:g}] {unit}"
            " (check the unit)"
        )
    return value


def point(
    raw: Mapping[str, Any], name: str, norm_mm: tuple[float, float] = POINT_NORM_MM
) -> np.ndarray:
    """The point [X, Y, Z] in mm at dotted key ``name``, shape (3,), its norm within ``norm_mm``."""
    key = name.rpartition(".")[2]
    if key not in raw:
        raise ParameterError(f"missing parameter {name!r}")
    value = raw[key]
    if (
        not isinstance(value, (list, tuple))
        or len(value) != 3
        or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
    ):
        raise ParameterError(f"{name} = {value!r}: must be a list of three numbers [X, Y, Z] in mm")
    p = np.array(value, dtype=float)
    if not np.all(np.isfinite(p)):
        raise ParameterError(f"{name} = {value!r}: must be finite")
    norm = float(np.linalg.norm(p))
    lo, hi = norm_mm
    if not lo <= norm <= hi:
        raise ParameterError(
            f"{name} = {value!r}: {norm:g} mm from the joint centre, outside [{lo:g}, {hi:g}] mm"
            " (millimetres are declared; were metres written?)"
        )
    return p


def check_keys(node: Mapping[str, Any], allowed: tuple[str, ...] | set[str], where: str) -> None:
    """Raise naming every key of ``node`` (the table at ``where``) that is not ``allowed``."""
    unknown = sorted(set(node) - set(allowed))
    if unknown:
        top = where == "<top level>"
        names = ", ".join(repr(k if top else f"{where}.{k}") for k in unknown)
        scope = "sections allowed at the top level" if top else f"allowed in [{where}]"
        raise ParameterError(
            f"unknown parameter key(s) {names} ({scope}: {', '.join(sorted(allowed))})"
        )


_IMMUTABLE = frozenset({str, int, float, bool, type(None)})


def copy_tree(tree: Any) -> Any:
    """A deep copy of a parameter tree: dicts and lists copied, immutable leaves shared.

    The same result as ``copy.deepcopy`` for what TOML gives (a few times faster, which counts in
    a population study: every sample copies its parameters); any other leaf is deep-copied.
    """
    kind = type(tree)
    if kind is dict or (kind not in _IMMUTABLE and isinstance(tree, Mapping)):
        return {k: copy_tree(v) for k, v in tree.items()}
    if kind is list:
        return [copy_tree(v) for v in tree]
    if kind in _IMMUTABLE:
        return tree
    return copy.deepcopy(tree)
