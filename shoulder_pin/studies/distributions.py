"""The input distributions of a study, each a map from the unit interval to values.

Every design (Monte Carlo, Latin hypercube, Sobol') draws points ``u`` in the unit hypercube; a
distribution turns its coordinates into parameter values by its inverse CDF (``ppf``), so the same
four laws serve every design:

- ``uniform``: ``min``, ``max``.
- ``normal``: ``mean``, ``sd``, truncated to ``min``, ``max`` (both required).
- ``lognormal``: ``median``, ``sigma`` (the standard deviation of the log), optionally truncated to
  ``min``, ``max``.
- ``jitter``: an isotropic normal offset of a point, ``sd_mm`` on each of its three axes [mm].

Coordinates are clipped to [:data:`U_EPS`, 1 - :data:`U_EPS`] first, so an unbounded law never
returns an infinite value (the extreme values are about 4.75 standard deviations out).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy import special

from shoulder_pin.errors import StudySpecError

DISTRIBUTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "uniform": (("min", "max"), ()),
    "normal": (("mean", "sd", "min", "max"), ()),
    "lognormal": (("median", "sigma"), ("min", "max")),
    "jitter": (("sd_mm",), ()),
}
"""Distribution -> (required keys, optional keys), besides ``distribution`` and ``relative``."""

U_EPS = 1e-6
"""Unit-interval coordinates are clipped to [U_EPS, 1 - U_EPS] before the inverse CDF."""


@dataclasses.dataclass(frozen=True)
class Distribution:
    """One input law; :meth:`ppf` maps unit coordinates to values.

    Attributes:
        kind: one of :data:`DISTRIBUTIONS`.
        args: its numbers (e.g. ``{"mean": 750.0, "sd": 100.0, "min": 500.0, "max": 1000.0}``), in
            the parameter file's units (``sd_mm`` in mm).
    """

    kind: str
    args: Mapping[str, float]

    @property
    def dims(self) -> int:
        """Unit coordinates one draw takes: 3 for a point jitter, else 1."""
        return 3 if self.kind == "jitter" else 1

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values at unit coordinates ``u`` (any shape; a jitter's last axis has length 3).

        Returns:
            Same shape as ``u``, in the parameter's file units (a jitter: offsets in mm).
        """
        u = np.clip(np.asarray(u, dtype=float), U_EPS, 1.0 - U_EPS)
        a = self.args
        if self.kind == "uniform":
            return a["min"] + u * (a["max"] - a["min"])
        if self.kind == "jitter":
            return a["sd_mm"] * special.ndtri(u)
        if self.kind == "normal":
            mu, sd = a["mean"], a["sd"]
            return mu + sd * _truncated_standard_ppf(u, (a["min"] - mu) / sd, (a["max"] - mu) / sd)
        # lognormal: log x is normal(log median, sigma), truncated to [min, max] if given.
        mu, sd = math.log(a["median"]), a["sigma"]
        lo = (math.log(a["min"]) - mu) / sd if "min" in a else -math.inf
        hi = (math.log(a["max"]) - mu) / sd if "max" in a else math.inf
        return np.exp(mu + sd * _truncated_standard_ppf(u, lo, hi))

    def extremes(self) -> tuple[float, float]:
        """The smallest and largest value it can return (a jitter: the offset on one axis)."""
        lo, hi = self.ppf(np.array([0.0, 1.0]))
        return float(lo), float(hi)

    def describe(self) -> str:
        """A short text such as ``normal(mean=750, sd=100) in [500, 1000]``."""
        a = dict(self.args)
        bounds = f" in [{a.pop('min'):g}, {a.pop('max'):g}]" if "min" in a and "max" in a else ""
        inner = ", ".join(f"{k}={v:g}" for k, v in a.items())
        return f"{self.kind}({inner}){bounds}" if inner else f"{self.kind}{bounds}"


def _truncated_standard_ppf(u: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Inverse CDF of the standard normal truncated to [lo, hi] (lo, hi may be infinite)."""
    p_lo, p_hi = special.ndtr(lo), special.ndtr(hi)
    return np.clip(special.ndtri(p_lo + u * (p_hi - p_lo)), lo, hi)


def parse_distribution(node: Any, where: str) -> tuple[Distribution, bool]:
    """Validate one ``[parameters."KEY"]`` table.

    Args:
        node: the table, e.g. ``{"distribution": "uniform", "min": 0.3, "max": 0.5}``.
        where: its key in the spec, for messages (``parameters."rhythm.scapular_ratio"``).

    Returns:
        The distribution, and whether it is ``relative`` (the value multiplies the base value).

    Raises:
        StudySpecError: names ``where`` and the key at fault.
    """
    if not isinstance(node, Mapping):
        raise StudySpecError(
            f"{where} = {node!r}: must be a table such as"
            ' {distribution = "uniform", min = 0.3, max = 0.5}'
        )
    kind = node.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise StudySpecError(
            f"{where}.distribution = {kind!r}: must be one of {', '.join(DISTRIBUTIONS)}"
        )
    required, optional = DISTRIBUTIONS[kind]
    allowed = {"distribution", "relative", *required, *optional}
    unknown = sorted(set(node) - allowed)
    if unknown:
        raise StudySpecError(
            f"{where}.{unknown[0]}: unknown key for a {kind} distribution"
            f" (allowed: {', '.join(sorted(allowed))})"
        )
    missing = [k for k in required if k not in node]
    if missing:
        raise StudySpecError(
            f"{where}.{missing[0]}: missing (a {kind} needs {', '.join(required)})"
        )
    args: dict[str, float] = {}
    for key in (*required, *optional):
        if key in node:
            value = node[key]
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise StudySpecError(f"{where}.{key} = {value!r}: must be a number")
            if not math.isfinite(value):
                raise StudySpecError(f"{where}.{key} = {value!r}: must be finite")
            args[key] = float(value)
    relative = node.get("relative", False)
    if not isinstance(relative, bool):
        raise StudySpecError(f"{where}.relative = {relative!r}: must be true or false")
    if relative and kind == "jitter":
        raise StudySpecError(
            f"{where}.relative: a jitter is an offset in mm, it cannot be relative"
        )
    _check_args(kind, args, where)
    return Distribution(kind, args), relative


def _check_args(kind: str, a: dict[str, float], where: str) -> None:
    for key in ("sd", "sigma", "sd_mm", "median"):
        if key in a and a[key] <= 0:
            raise StudySpecError(f"{where}.{key} = {a[key]:g}: must be > 0")
    if kind == "lognormal":
        for key in ("min", "max"):
            if key in a and a[key] <= 0:
                raise StudySpecError(f"{where}.{key} = {a[key]:g}: a lognormal's bound must be > 0")
    if "min" in a and "max" in a and not a["min"] < a["max"]:
        raise StudySpecError(f"{where}.max = {a['max']:g}: must be above min = {a['min']:g}")
    if kind == "normal" and not a["min"] <= a["mean"] <= a["max"]:
        raise StudySpecError(
            f"{where}.mean = {a['mean']:g}: must lie within [min, max]"
            f" = [{a['min']:g}, {a['max']:g}]"
        )
    if kind == "lognormal":
        lo, hi = a.get("min", 0.0), a.get("max", math.inf)
        if not lo <= a["median"] <= hi:
            raise StudySpecError(
                f"{where}.median = {a['median']:g}: must lie within [min, max] = [{lo:g}, {hi:g}]"
            )
