"""The study spec: a TOML file (or its dict) validated into a frozen :class:`StudySpec`.

``shoulder-pin study --example`` prints a commented spec (``shoulder_pin/data/study_example.toml``).
Its sections: ``[study]`` (samples, design, seed, chunk size, parameter file, angles, grid),
``[base]`` (fixed overrides of the parameter file), ``[[movements]]`` (built-in or recorded, with a
load) and ``[parameters."KEY"]`` (a distribution per parameter key of the parameter file).
``muscles.*.KEY`` gives every muscle its own independent draw of the same law; ``muscles.all.KEY``
one common draw for all muscles (with ``relative = true``, a common scale factor, e.g. of the PCSA).

Every error is one line naming the file and the key at fault (:class:`StudySpecError`).
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin.errors import ParameterError, ShoulderPinError, StudySpecError
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.parameters import ModelParameters, load_parameters
from shoulder_pin.paper.movements import BUILTIN_MOTIONS, builtin_motion
from shoulder_pin.studies.variables import Variable, parse_variables

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DESIGNS: tuple[str, ...] = ("monte-carlo", "latin-hypercube", "sobol")
"""Sampling designs: independent draws, Latin hypercube (SALib), Saltelli/Sobol' (SALib)."""

_STUDY_KEYS = {
    "name": "a string",
    "samples": "an integer >= 1",
    "design": " or ".join(repr(d) for d in DESIGNS),
    "seed": "an integer >= 0",
    "chunk_size": "an integer >= 1",
    "parameters_file": "a path",
    "angles_deg": "a list of elevations [deg]",
    "grid_step_deg": "a number > 0 [deg]",
}
_MOVEMENT_KEYS = ("name", "file", "label", "frames", "load_kg", "load_distance_m")


@dataclasses.dataclass(frozen=True)
class MovementSpec:
    """One movement of the study: a built-in one or a recorded file, with its load.

    Attributes:
        label: its name in the tables' columns (``label/quantity``).
        name: a built-in movement (:data:`~shoulder_pin.paper.movements.BUILTIN_MOTIONS`), or None.
        file: a recorded motion file (.mot, .sto, .csv), or None.
        frames: frames of a built-in movement.
        load_kg: mass in the hand [kg], None to keep the parameter file's.
        load_distance_m: its distance from the joint centre [m], None to keep the file's.
    """

    label: str
    name: str | None
    file: Path | None
    frames: int | None
    load_kg: float | None
    load_distance_m: float | None

    def motion(self) -> Motion:
        """The movement's motion (built-in, or read and smoothed from its file)."""
        if self.name is not None:
            return builtin_motion(self.name, int(self.frames or 150))
        from shoulder_pin.io.motion_files import read_motion_file

        return read_motion_file(self.file)

    def overrides(self) -> dict[str, float]:
        """The parameter overrides of its load."""
        out = {}
        if self.load_kg is not None:
            out["load.mass_kg"] = self.load_kg
        if self.load_distance_m is not None:
            out["load.distance_m"] = self.load_distance_m
        return out


@dataclasses.dataclass(frozen=True)
class StudySpec:
    """A validated study.

    Attributes:
        name: the study's name (reports).
        samples: samples (for ``sobol``: the base sample count N of Saltelli's scheme).
        design: one of :data:`DESIGNS`.
        seed: the design's seed; a sample's inputs depend only on it and the sample's index
            (and, for the Latin hypercube and Sobol' designs, on ``samples``).
        chunk_size: samples per chunk, the unit of work and of resumption.
        params: the base parameters (the parameter file with ``[base]`` applied).
        base_overrides: the ``[base]`` overrides, file key -> value.
        movements: the movements, in spec order.
        variables: the random inputs, in spec order (``muscles.*`` expanded in muscle order).
        angles_deg: elevations where the reaction is reported per sample [deg].
        grid_step_deg: step of the elevation grid of the curves [deg].
        source: the spec's file, or ``"<dict>"``.
    """

    name: str
    samples: int
    design: str
    seed: int
    chunk_size: int
    params: ModelParameters
    base_overrides: Mapping[str, Any]
    movements: tuple[MovementSpec, ...]
    variables: tuple[Variable, ...]
    angles_deg: tuple[float, ...]
    grid_step_deg: float
    source: str = "<dict>"

    @property
    def n_dims(self) -> int:
        """Unit coordinates per run (a point jitter takes 3)."""
        return sum(v.dims for v in self.variables)

    @property
    def n_runs(self) -> int:
        """Model evaluations: ``samples``, or N (variables + 2) for ``sobol``."""
        if self.design == "sobol":
            return self.samples * (len(self.variables) + 2)
        return self.samples

    def with_samples(self, samples: int) -> StudySpec:
        """The same study with another sample count (``--samples``), validated."""
        _check_samples(samples, self.design, f"{self.source}: --samples")
        return dataclasses.replace(self, samples=samples)

    def describe(self) -> dict[str, Any]:
        """The spec as plain data (for summary.json and the study's fingerprint)."""
        return {
            "name": self.name,
            "samples": self.samples,
            "n_runs": self.n_runs,
            "design": self.design,
            "seed": self.seed,
            "chunk_size": self.chunk_size,
            "base_overrides": dict(self.base_overrides),
            "movements": [
                {k: str(v) if isinstance(v, Path) else v for k, v in vars(m).items()}
                for m in self.movements
            ],
            "variables": [
                {
                    "name": v.name,
                    "targets": list(v.targets),
                    "distribution": v.distribution.kind,
                    "args": dict(v.distribution.args),
                    "relative": v.relative,
                }
                for v in self.variables
            ],
            "angles_deg": list(self.angles_deg),
            "grid_step_deg": self.grid_step_deg,
        }


def example_spec_text() -> str:
    """The commented example spec that ``shoulder-pin study --example`` prints."""
    return (resources.files("shoulder_pin") / "data" / "study_example.toml").read_text("utf-8")


def load_spec(path: str | Path) -> StudySpec:
    """Read and validate a study spec file (TOML); relative paths in it are from its folder.

    Raises:
        StudySpecError: the file cannot be read or parsed, or a key is bad (named, one line).
    """
    file = Path(path)
    try:
        raw = tomllib.loads(file.read_text(encoding="utf-8"))
    except OSError as exc:
        raise StudySpecError(f"{file}: cannot read the study spec: {exc.strerror}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise StudySpecError(f"{file}: not a valid TOML file: {exc}") from None
    return spec_from_dict(raw, base_dir=file.parent, source=str(file))


def spec_from_dict(
    raw: Mapping[str, Any], *, base_dir: str | Path = ".", source: str = "<dict>"
) -> StudySpec:
    """Validate a parsed spec (the TOML's dict); see the module docstring for its keys.

    Raises:
        StudySpecError: ``"SOURCE: KEY ...: what is wrong"``, one line.
    """
    try:
        return _build(raw, Path(base_dir), source)
    except StudySpecError as exc:
        raise StudySpecError(f"{source}: {exc}") from None


def _build(raw: Mapping[str, Any], base_dir: Path, source: str) -> StudySpec:
    unknown = sorted(set(raw) - {"study", "base", "movements", "parameters"})
    if unknown:
        raise StudySpecError(
            f"{unknown[0]}: unknown section (allowed: study, base, movements, parameters)"
        )
    study = _table(raw.get("study", {}), "study")
    bad = sorted(set(study) - set(_STUDY_KEYS))
    if bad:
        raise StudySpecError(f"study.{bad[0]}: unknown key (allowed: {', '.join(_STUDY_KEYS)})")
    design = study.get("design", "monte-carlo")
    if design not in DESIGNS:
        raise StudySpecError(f"study.design = {design!r}: must be {_STUDY_KEYS['design']}")
    samples = _integer(study, "samples", 1, required=True)
    _check_samples(samples, design, "study.samples")
    seed = _integer(study, "seed", 0, default=0)
    chunk_size = _integer(study, "chunk_size", 1, default=25)
    name = study.get("name", Path(source).stem if source != "<dict>" else "study")
    if not isinstance(name, str):
        raise StudySpecError(f"study.name = {name!r}: must be a string")
    step = study.get("grid_step_deg", 5.0)
    if isinstance(step, bool) or not isinstance(step, int | float) or not 0 < step <= 90:
        raise StudySpecError(f"study.grid_step_deg = {step!r}: must be a number in (0, 90] [deg]")
    angles = study.get("angles_deg", [45.0, 90.0])
    if not isinstance(angles, list) or not all(
        isinstance(a, int | float) and not isinstance(a, bool) and 0 <= a <= 180 for a in angles
    ):
        raise StudySpecError(
            f"study.angles_deg = {angles!r}: must be a list of numbers in [0, 180]"
        )

    pfile = study.get("parameters_file")
    if pfile is not None and not isinstance(pfile, str):
        raise StudySpecError(f"study.parameters_file = {pfile!r}: must be a path (string)")
    base_over = dict(_table(raw.get("base", {}), "base"))
    try:
        params = load_parameters(base_dir / pfile if pfile else None)
    except ParameterError as exc:
        raise StudySpecError(f"study.parameters_file: {exc}") from None
    for key, value in base_over.items():
        try:
            params = params.with_overrides({key: value})
        except ParameterError as exc:
            raise StudySpecError(f"base.{key}: {exc}") from None

    movements = _movements(raw.get("movements"), base_dir, params)
    variables = parse_variables(_table(raw.get("parameters", {}), "parameters"), params)
    if not variables:
        raise StudySpecError("parameters: no distribution given (nothing varies between samples)")
    if any("load.mass_kg" in v.targets for v in variables):
        with_load = [m.label for m in movements if m.load_kg is not None]
        if with_load:
            raise StudySpecError(
                f'parameters."load.mass_kg": movement {with_load[0]!r} sets load_kg too (give the'
                " load either per movement or as a distribution, not both)"
            )
    spec = StudySpec(
        name=name,
        samples=samples,
        design=design,
        seed=seed,
        chunk_size=chunk_size,
        params=params,
        base_overrides=base_over,
        movements=movements,
        variables=variables,
        angles_deg=tuple(float(a) for a in angles),
        grid_step_deg=float(step),
        source=source,
    )
    _check_extremes(spec)
    return spec


def _table(node: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(node, Mapping):
        raise StudySpecError(f"{where} = {node!r}: must be a table ([{where}])")
    return node


def _integer(
    node: Mapping[str, Any], key: str, lo: int, *, default: int = 0, required: bool = False
) -> int:
    if key not in node:
        if required:
            raise StudySpecError(f"study.{key}: missing ({_STUDY_KEYS[key]})")
        return default
    value = node[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise StudySpecError(f"study.{key} = {value!r}: must be {_STUDY_KEYS[key]}")
    return value


def _check_samples(samples: int, design: str, where: str) -> None:
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise StudySpecError(f"{where} = {samples!r}: must be an integer >= 1")
    if design == "sobol" and samples & (samples - 1):
        raise StudySpecError(
            f"{where} = {samples}: the sobol design needs a power of 2 (Sobol' sequence balance),"
            f" e.g. {1 << samples.bit_length()}"
        )


def _movements(node: Any, base_dir: Path, params: ModelParameters) -> tuple[MovementSpec, ...]:
    if not isinstance(node, list) or not node:
        raise StudySpecError(
            'movements: missing; give at least one [[movements]] table (name = "slow-abduction",'
            " or file = PATH)"
        )
    out: list[MovementSpec] = []
    for i, m in enumerate(node):
        where = f"movements[{i}]"
        m = _table(m, where)
        bad = sorted(set(m) - set(_MOVEMENT_KEYS))
        if bad:
            raise StudySpecError(
                f"{where}.{bad[0]}: unknown key (allowed: {', '.join(_MOVEMENT_KEYS)})"
            )
        if ("name" in m) == ("file" in m):
            raise StudySpecError(f"{where}: give exactly one of name (built-in) or file (recorded)")
        name, file = m.get("name"), m.get("file")
        if name is not None and name not in BUILTIN_MOTIONS:
            raise StudySpecError(f"{where}.name = {name!r}: one of {', '.join(BUILTIN_MOTIONS)}")
        if file is not None and not isinstance(file, str):
            raise StudySpecError(f"{where}.file = {file!r}: must be a path (string)")
        frames = m.get("frames", 150 if name else None)
        if file is not None and "frames" in m:
            raise StudySpecError(f"{where}.frames: a recorded file has its own frames")
        if frames is not None and (
            isinstance(frames, bool) or not isinstance(frames, int) or frames < 2
        ):
            raise StudySpecError(f"{where}.frames = {frames!r}: must be an integer >= 2")
        loads = {}
        for key in ("load_kg", "load_distance_m"):
            v = m.get(key)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int | float)):
                raise StudySpecError(f"{where}.{key} = {v!r}: must be a number")
            loads[key] = None if v is None else float(v)
        label = m.get("label", name if name else Path(file).stem)
        if not isinstance(label, str) or not label or "/" in label:
            raise StudySpecError(f"{where}.label = {label!r}: must be a non-empty string without /")
        if label in (o.label for o in out):
            raise StudySpecError(f"{where}.label = {label!r}: used twice (give each a label)")
        mov = MovementSpec(label, name, base_dir / file if file else None, frames, **loads)
        try:
            params.with_overrides(mov.overrides())
            mov.motion()
        except ShoulderPinError as exc:
            raise StudySpecError(f"{where}: {exc}") from None
        out.append(mov)
    return tuple(out)


def _check_extremes(spec: StudySpec) -> None:
    """Each variable at its extreme values (the others at base) must give valid parameters."""
    for var in spec.variables:
        lo, hi = var.distribution.extremes()
        draws = [np.zeros(3)] if var.dims == 3 else [np.array([lo]), np.array([hi])]
        for x in draws:
            for mov in spec.movements:
                try:
                    spec.params.with_overrides({**mov.overrides(), **var.overrides(x, spec.params)})
                except ParameterError as exc:
                    value = "its base point" if var.dims == 3 else f"{float(x[0]):g}"
                    raise StudySpecError(
                        f'parameters."{var.name}": at {value} (an extreme of'
                        f" {var.distribution.describe()}): {exc}"
                    ) from None
