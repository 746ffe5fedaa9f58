"""The random inputs of a study: a distribution on one or more keys of the parameter file.

``[parameters."KEY"]`` in the spec puts a distribution on KEY; ``muscles.*.KEY`` expands to one
independent variable per muscle (in the parameter file's muscle order), ``muscles.all.KEY`` to one
variable on every muscle's KEY (with ``relative = true``: a common scale factor). A point (a list
of three numbers in mm) takes a ``jitter``; any other numeric key any other law.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from shoulder_pin.errors import StudySpecError
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.studies.distributions import Distribution, parse_distribution

_POINT_AXES = ("dX", "dY", "dZ")
"""Offset columns of a point jitter, in the parameter file's axes (X lateral, Y anterior, Z up)."""


@dataclasses.dataclass(frozen=True)
class Variable:
    """One random input of the study (after ``muscles.*`` expansion).

    Attributes:
        name: its spec key, e.g. ``"body.weight_N"``, ``"muscles.MD.origin_mm"``,
            ``"muscles.all.pcsa_cm2"``.
        targets: the parameter file keys it sets (several for ``muscles.all``).
        distribution: its law.
        relative: the drawn value multiplies each target's base value.
    """

    name: str
    targets: tuple[str, ...]
    distribution: Distribution
    relative: bool

    @property
    def dims(self) -> int:
        """Unit coordinates per draw (3 for a point jitter)."""
        return self.distribution.dims

    @property
    def columns(self) -> tuple[str, ...]:
        """Its columns in the samples table: the value, or the offsets dX, dY, dZ [mm]."""
        if self.dims == 1:
            return (self.name,)
        return tuple(f"{self.name}.{axis}" for axis in _POINT_AXES)

    def overrides(self, x: np.ndarray, base: ModelParameters) -> dict[str, Any]:
        """Parameter overrides for one draw ``x`` (shape (dims,), file units)."""
        out: dict[str, Any] = {}
        for key in self.targets:
            value = _lookup(base.raw, key)
            if self.dims == 3:
                out[key] = [float(v) + float(d) for v, d in zip(value, x, strict=True)]
            else:
                out[key] = float(value) * float(x[0]) if self.relative else float(x[0])
        return out


def _lookup(raw: Mapping[str, Any], key: str) -> Any:
    node: Any = raw
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise KeyError(key)
        node = node[part]
    return node


def parse_variables(node: Mapping[str, Any], params: ModelParameters) -> tuple[Variable, ...]:
    """Expand and validate the ``[parameters]`` table into variables, in spec order.

    Raises:
        StudySpecError: names the ``parameters."KEY"`` at fault.
    """
    out: list[Variable] = []
    seen: dict[str, str] = {}
    for key, table in node.items():
        where = f'parameters."{key}"'
        dist, relative = parse_distribution(table, where)
        parts = key.split(".")
        if len(parts) == 3 and parts[0] == "muscles" and parts[1] in ("*", "all"):
            targets = [f"muscles.{m}.{parts[2]}" for m in params.muscle_names]
            if parts[1] == "*":
                groups = [(t, (t,)) for t in targets]
            else:
                groups = [(key, tuple(targets))]
        else:
            groups = [(key, (key,))]
        for name, tg in groups:
            for t in tg:
                _check_target(params, t, dist, where)
                if t in seen:
                    raise StudySpecError(f"{where}: sets {t!r}, which {seen[t]} sets already")
                seen[t] = where
            out.append(Variable(name, tg, dist, relative))
    return tuple(out)


def _check_target(params: ModelParameters, key: str, dist: Distribution, where: str) -> None:
    try:
        value = _lookup(params.raw, key)
    except KeyError:
        raise StudySpecError(f"{where}: {key!r} is not a key of the parameter file") from None
    is_point = isinstance(value, list) and len(value) == 3
    if dist.kind == "jitter" and not is_point:
        raise StudySpecError(f"{where}: a jitter needs a point [X, Y, Z] in mm; {key!r} is not one")
    if dist.kind != "jitter" and (isinstance(value, bool) or not isinstance(value, int | float)):
        what = "a point: use a jitter" if is_point else f"{type(value).__name__}, not a number"
        raise StudySpecError(f"{where}: {key!r} is {what}")
