"""Model parameters: one TOML data file, loaded into frozen dataclasses and validated.

The file (``shoulder_pin/data/default.toml``) keeps Table 1 of the paper in the table's own axes
and units; the loader maps it once onto the model frame (x anterior, y superior, z lateral, origin
at the glenohumeral centre: ``x = Y_table, y = Z_table, z = X_table``) and converts to SI.

Every field is addressed by its file key (``"muscles.MD.pcsa_cm2"``, ``"rhythm.scapular_ratio"``),
which is also how overrides are written, from Python and from the command line
(``--set rhythm.scapular_ratio=0.5``). A bad value raises :class:`ParameterError` naming that key.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from functools import cache, cached_property
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin.errors import ParameterError
from shoulder_pin.model.muscle_parameters import (
    MUSCLE_NAMES,
    TABLE_TO_MODEL,
    MuscleParameters,
    muscles_from_dict,
)
from shoulder_pin.model.parameter_fields import (
    check_keys,
    copy_tree,
    flatten,
    parse_override,
    ranged,
    readonly,
    set_key,
    tomllib,
)
from shoulder_pin.model.segments import SegmentedArm, with_segments
from shoulder_pin.model.stability_parameters import StabilityParameters, stability_from_dict

__all__ = [
    "COST_WEIGHTINGS",
    "FORCE_SIDES",
    "MUSCLE_NAMES",
    "TABLE_TO_MODEL",
    "ModelParameters",
    "MuscleParameters",
    "default_parameters_path",
    "load_parameters",
    "parameters_from_dict",
    "parse_override",
]

COST_WEIGHTINGS: tuple[str, ...] = ("stress", "force_per_pcsa", "force")
"""E = diag(1/PCSA^2) (Eq. 7), diag(1/PCSA), identity (both named in the Discussion)."""

FORCE_SIDES: tuple[str, ...] = ("origin", "insertion")
"""Which segment of a wrapped muscle gives the direction of its force in Eq. 18."""

# (lo, hi) plausible ranges, in file units. Out of range is an error that names the key; the ranges
# are wide enough for any human shoulder but catch unit mix-ups (metres written as millimetres).
_SCALARS: dict[str, tuple[float, float, str]] = {
    "arm.weight_N": (1.0, 500.0, "N"),
    "arm.com_distance_m": (0.01, 1.5, "m"),
    "arm.inertia_longitudinal_kgm2": (0.0, 5.0, "kg m^2"),
    "arm.inertia_transverse_kgm2": (0.0, 5.0, "kg m^2"),
    "body.weight_N": (50.0, 5000.0, "N"),
    "body.gravity_mps2": (0.1, 100.0, "m/s^2"),
    "rhythm.scapular_ratio": (0.0, 0.95, "-"),
    "recruitment.fick_k_N_per_cm2": (1.0, 500.0, "N/cm^2"),
    "recruitment.f_min_N": (0.0, 1000.0, "N"),
    "reaction.glenoid_inferior_tilt_deg": (-45.0, 45.0, "deg"),
    "reaction.glenoid_posterior_tilt_deg": (-45.0, 45.0, "deg"),
    "load.mass_kg": (0.0, 200.0, "kg"),
    "load.distance_m": (0.0, 2.0, "m"),
}
_STRINGS: dict[str, tuple[str, ...] | None] = {
    "model.name": None,
    "model.table_axes": None,
    "model.table_to_model": ("x=Y, y=Z, z=X",),
    "recruitment.cost_weighting": COST_WEIGHTINGS,
    "reaction.force_side": FORCE_SIDES,
}


@dataclasses.dataclass(frozen=True)
class ModelParameters:
    """All parameters of the model, SI units, model frame (x anterior, y superior, z lateral).

    Build it with :func:`load_parameters`; change it with :meth:`with_overrides`, which validates
    the result as a file would be.

    Attributes:
        name: a label for the parameter set.
        muscles: the muscles, in the order of the columns of B and W.
        arm_mass_kg: arm mass m = weight / g [kg].
        com_distance_m: distance d of the arm's centre of mass from the joint centre [m].
        inertia_longitudinal_kgm2: I_l, about the humeral long axis, at the centre of mass [kg m^2].
        inertia_transverse_kgm2: I_t, about a transverse axis, at the centre of mass [kg m^2].
        body_weight_N: body weight BW used for % BW [N].
        gravity_mps2: magnitude of gravity, acting along -y [m/s^2].
        scapular_ratio: rhythm k; the scapula turns by k * theta about x [-].
        fick_k_N_per_m2: Fick's law constant, F_max = k * PCSA [N/m^2].
        f_min_N: lower bound of every muscle force [N].
        cost_weighting: one of :data:`COST_WEIGHTINGS`.
        force_side: one of :data:`FORCE_SIDES`.
        glenoid_inferior_tilt_rad: inferior inclination of the glenoid normal [rad].
        glenoid_posterior_tilt_rad: posterior inclination of the glenoid normal [rad].
        load_mass_kg: point mass in the hand [kg].
        load_distance_m: its distance from the joint centre along the humeral axis [m].
        stability: the ``[stability]`` section (glenoid border, constraint or penalty).
        source: where the parameters came from (file path or "default").
        segments: the segmented arm (humerus, forearm, hand) of a file with ``[segments]``, or
            None for the paper's rigid arm. With segments, the arm and load fields above describe
            the straight arm (see :func:`shoulder_pin.model.segments.with_segments`).
    """

    name: str
    muscles: tuple[MuscleParameters, ...]
    arm_mass_kg: float
    com_distance_m: float
    inertia_longitudinal_kgm2: float
    inertia_transverse_kgm2: float
    body_weight_N: float
    gravity_mps2: float
    scapular_ratio: float
    fick_k_N_per_m2: float
    f_min_N: float
    cost_weighting: str
    force_side: str
    glenoid_inferior_tilt_rad: float
    glenoid_posterior_tilt_rad: float
    load_mass_kg: float
    load_distance_m: float
    stability: StabilityParameters
    source: str = "default"
    raw: Mapping[str, Any] = dataclasses.field(default_factory=dict, repr=False, compare=False)
    segments: SegmentedArm | None = None

    @property
    def muscle_names(self) -> tuple[str, ...]:
        """Muscle names in column order."""
        return tuple(m.name for m in self.muscles)

    @property
    def n_muscles(self) -> int:
        """Number of muscles."""
        return len(self.muscles)

    @cached_property
    def origins_scapula_m(self) -> np.ndarray:
        """Origins in the scapula frame, shape (n_muscles, 3) [m], read-only."""
        return readonly(np.array([m.origin_scapula_m for m in self.muscles]))

    @cached_property
    def insertions_humerus_m(self) -> np.ndarray:
        """Insertions in the humerus frame, shape (n_muscles, 3) [m], read-only."""
        return readonly(np.array([m.insertion_humerus_m for m in self.muscles]))

    @cached_property
    def wrap_radii_m(self) -> np.ndarray:
        """Wrapping sphere radii, shape (n_muscles,) [m], read-only."""
        return readonly(np.array([m.wrap_radius_m for m in self.muscles]))

    @cached_property
    def wrap_centres_humerus_m(self) -> np.ndarray:
        """Wrapping sphere centres in the humerus frame, shape (n_muscles, 3) [m], read-only."""
        return readonly(np.array([m.wrap_centre_humerus_m for m in self.muscles]))

    @cached_property
    def pcsa_m2(self) -> np.ndarray:
        """PCSA, shape (n_muscles,) [m^2], read-only."""
        return readonly(np.array([m.pcsa_m2 for m in self.muscles]))

    @cached_property
    def f_max_N(self) -> np.ndarray:
        """Maximal forces F_max = k * PCSA (Fick's law), shape (n_muscles,) [N], read-only."""
        return readonly(self.fick_k_N_per_m2 * self.pcsa_m2)

    @cached_property
    def f_min_vector_N(self) -> np.ndarray:
        """Lower force bounds, shape (n_muscles,) [N], read-only."""
        return readonly(np.full(self.n_muscles, self.f_min_N))

    @cached_property
    def cost_diagonal(self) -> np.ndarray:
        """Diagonal of the cost weight E, shape (n_muscles,), in the PCSA's cm^2 units.

        ``stress``: 1/PCSA^2 [cm^-4]; ``force_per_pcsa``: 1/PCSA [cm^-2]; ``force``: 1. Only the
        ratios matter to the optimum; cm^2 keeps the entries near 1 for the solver.
        """
        pcsa_cm2 = self.pcsa_m2 * 1e4
        exponent = {"stress": 2.0, "force_per_pcsa": 1.0, "force": 0.0}[self.cost_weighting]
        return readonly(pcsa_cm2**-exponent)

    @property
    def arm_weight_N(self) -> float:
        """Arm weight m g [N]."""
        return self.arm_mass_kg * self.gravity_mps2

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravity in the fixed frame, (0, -g, 0) [m/s^2]."""
        return np.array([0.0, -self.gravity_mps2, 0.0])

    def with_overrides(self, overrides: Mapping[str, Any]) -> ModelParameters:
        """Return a copy with some file keys changed, validated as a file would be.

        Args:
            overrides: file key -> value in the file's units, e.g.
                ``{"rhythm.scapular_ratio": 0.5, "muscles.MD.pcsa_cm2": 12.0}``.

        Returns:
            The new parameters; ``self`` is unchanged.

        Raises:
            ParameterError: an unknown key or a bad value, named.
        """
        raw = copy_tree(dict(self.raw))
        for key, value in overrides.items():
            set_key(raw, key, value)
        try:
            return parameters_from_dict(raw, source=f"{self.source} + overrides")
        except ParameterError as exc:
            keys = ", ".join(str(k) for k in overrides)
            raise ParameterError(f"with the override(s) of {keys}: {exc}") from exc

    def summary(self) -> dict[str, Any]:
        """Every choice in force, as file keys and file units (for reports and JSON)."""
        return flatten(self.raw)


def default_parameters_path() -> Path:
    """Path of the packaged default parameter file."""
    return Path(str(resources.files("shoulder_pin") / "data" / "default.toml"))


def load_parameters(
    path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
) -> ModelParameters:
    """Load, validate and convert a parameter file.

    Args:
        path: a TOML file in the format of ``shoulder_pin/data/default.toml``; None for the default.
        overrides: file key -> value, applied after loading (as
            :meth:`ModelParameters.with_overrides`).

    Returns:
        The validated parameters.

    Raises:
        ParameterError: the file cannot be read or parsed, or a key or value is bad; the message
            names the file and the key.
    """
    file = Path(path) if path is not None else default_parameters_path()
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"{file}: cannot read parameter file: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise ParameterError(
            f"{file}: not a UTF-8 text file (byte {exc.start}: {exc.reason}); a parameter file is"
            " TOML text"
        ) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{file}: not valid TOML: {exc}") from exc
    source = "default" if path is None else str(file)
    try:
        params = parameters_from_dict(_extended(raw), source=source)
    except ParameterError as exc:
        if path is None:
            raise
        raise ParameterError(f"{file}: {exc}") from exc
    # An error here is the override's, not the file's: with_overrides names the key(s).
    return params.with_overrides(overrides) if overrides else params


@cache
def _default_section(name: str) -> dict[str, Any]:
    """A section of the packaged default file (for the optional sections a file may omit)."""
    return tomllib.loads(default_parameters_path().read_text(encoding="utf-8"))[name]


def _merged(base: Mapping[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        old = out.get(key)
        both = isinstance(old, Mapping) and isinstance(value, Mapping)
        out[key] = _merged(old, value) if both else value
    return out


def _extended(raw: Mapping[str, Any]) -> Mapping[str, Any]:
    """A file with ``extends = "default"``: its keys over the packaged default file's.

    Over a file with ``[segments]``, the default's ``[arm]`` and ``load.distance_m`` are dropped
    (the segments replace them).
    """
    if "extends" not in raw:
        return raw
    if raw["extends"] != "default":
        raise ParameterError(
            f'extends = {raw["extends"]!r}: only "default" (the packaged parameters) is known'
        )
    base = tomllib.loads(default_parameters_path().read_text(encoding="utf-8"))
    if "segments" in raw:
        base.pop("arm", None)
        base.get("load", {}).pop("distance_m", None)
    return _merged(base, {k: v for k, v in raw.items() if k != "extends"})


def parameters_from_dict(raw: Mapping[str, Any], source: str = "dict") -> ModelParameters:
    """Validate a parsed parameter file (nested dict in file units) and convert it to SI.

    The ``[stability]`` section is optional: without it, the packaged default's applies (and is
    written into ``raw``, so that overrides can address it).

    Raises:
        ParameterError: names the key at fault.
    """
    original = raw
    segments, raw = with_segments(raw)
    sections = {name.split(".")[0] for name in (*_SCALARS, *_STRINGS)} | {"muscles"}
    check_keys(raw, sections | {"stability"}, "<top level>")
    raw = {**raw, "stability": raw.get("stability", copy_tree(_default_section("stability")))}
    stability = stability_from_dict(raw["stability"])
    for section in sorted(sections):
        if section not in raw:
            raise ParameterError(f"missing section [{section}]")
        if not isinstance(raw[section], Mapping):
            raise ParameterError(f"[{section}] must be a table of keys, got {raw[section]!r}")
    for section in sections - {"muscles"}:
        allowed = {
            n.split(".", 1)[1] for n in (*_SCALARS, *_STRINGS) if n.startswith(section + ".")
        }
        check_keys(raw[section], allowed, section)

    v = {name: ranged(raw[name.split(".")[0]], name, *spec) for name, spec in _SCALARS.items()}
    s: dict[str, str] = {}
    for name, choices in _STRINGS.items():
        section, key = name.split(".")
        if key not in raw[section]:
            raise ParameterError(f"missing parameter {name!r}")
        value = raw[section][key]
        if not isinstance(value, str) or (choices is not None and value not in choices):
            expected = "a string" if choices is None else " or ".join(repr(c) for c in choices)
            raise ParameterError(f"{name} = {value!r}: must be {expected}")
        s[name] = value

    muscles = muscles_from_dict(raw["muscles"])

    g = v["body.gravity_mps2"]
    f_max_min = v["recruitment.fick_k_N_per_cm2"] * min(m.pcsa_m2 * 1e4 for m in muscles)
    if v["recruitment.f_min_N"] >= f_max_min:
        raise ParameterError(
            f"recruitment.f_min_N = {v['recruitment.f_min_N']:g} N: must be below the smallest"
            f" F_max = {f_max_min:g} N"
        )
    return ModelParameters(
        name=s["model.name"],
        muscles=muscles,
        arm_mass_kg=v["arm.weight_N"] / g,
        com_distance_m=v["arm.com_distance_m"],
        inertia_longitudinal_kgm2=v["arm.inertia_longitudinal_kgm2"],
        inertia_transverse_kgm2=v["arm.inertia_transverse_kgm2"],
        body_weight_N=v["body.weight_N"],
        gravity_mps2=g,
        scapular_ratio=v["rhythm.scapular_ratio"],
        fick_k_N_per_m2=v["recruitment.fick_k_N_per_cm2"] * 1e4,
        f_min_N=v["recruitment.f_min_N"],
        cost_weighting=s["recruitment.cost_weighting"],
        force_side=s["reaction.force_side"],
        glenoid_inferior_tilt_rad=math.radians(v["reaction.glenoid_inferior_tilt_deg"]),
        glenoid_posterior_tilt_rad=math.radians(v["reaction.glenoid_posterior_tilt_deg"]),
        load_mass_kg=v["load.mass_kg"],
        load_distance_m=v["load.distance_m"],
        stability=stability,
        source=source,
        raw=copy_tree({**original, "stability": raw["stability"]}),
        segments=segments,
    )
