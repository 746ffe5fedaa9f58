"""What a worker does with a chunk of samples: parameters -> pipeline -> per-sample metrics.

A worker process keeps, per study, the motions and one :class:`ArmModel` per set of arm parameters
(mass, centre of mass, inertia, load, gravity): a sample that changes only muscle parameters, the
rhythm, the body weight or the recruitment reuses the Pinocchio models built for the first one; a
sample that changes the arm rebuilds them (about 2 ms). Every movement runs through
:func:`shoulder_pin.pipeline.analyze`, batched over its frames. A sample whose parameters are
invalid (e.g. a jittered point inside its sphere) is recorded with its error, never dropped.

The functions here import neither Dask nor pyarrow: they run the same in a Dask worker and in a
plain loop (the serial path), which is what makes both give identical numbers.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from typing import Any

import numpy as np

from shoulder_pin.errors import ShoulderPinError
from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.pipeline import analyze
from shoulder_pin.solve.problem import FAILED, INFEASIBLE, SOLVED
from shoulder_pin.studies.design import input_values
from shoulder_pin.studies.spec import StudySpec

logger = logging.getLogger(__name__)

_NOT_ARM_SECTIONS = ("model", "muscles", "rhythm", "recruitment", "reaction")
"""Parameter file sections that the Pinocchio models do not depend on (nor body.weight_N)."""


@dataclasses.dataclass(frozen=True)
class Plan:
    """Everything a worker needs for any chunk of one study (small, sent with each chunk).

    Attributes:
        key: the study's fingerprint (workers cache their models under it).
        spec: the validated spec.
        motions: one motion per movement, built by the client (recorded files are read once).
        grids_deg: one elevation grid per movement [deg], shape (G_m,).
    """

    key: str
    spec: StudySpec
    motions: tuple[Motion, ...]
    grids_deg: tuple[np.ndarray, ...]


@dataclasses.dataclass
class ChunkResult:
    """The rows of one chunk.

    Attributes:
        start: index of its first sample.
        columns: scalar columns (``sample``, inputs, metrics), each shape (n,).
        curves: curve columns, each shape (n, G_m) (values on the movement's elevation grid).
        errors: per sample, None or the message of the error that made it invalid.
    """

    start: int
    columns: dict[str, np.ndarray]
    curves: dict[str, np.ndarray]
    errors: list[str | None]


class _WorkerState:
    """Per worker process and study: the Pinocchio models, built once per arm."""

    def __init__(self) -> None:
        self.arms: dict[str, ArmModel] = {}
        self.arm_builds = 0

    def arm(self, params: ModelParameters) -> ArmModel:
        raw = {k: v for k, v in params.raw.items() if k not in _NOT_ARM_SECTIONS}
        raw["body"] = {k: v for k, v in raw.get("body", {}).items() if k != "weight_N"}
        key = json.dumps(raw, sort_keys=True, default=str)
        arm = self.arms.get(key)
        if arm is None:
            if len(self.arms) >= 16:
                self.arms.clear()
            arm = self.arms[key] = ArmModel(params)
            self.arm_builds += 1
        return arm


_STATES: dict[str, _WorkerState] = {}


def worker_state(key: str) -> _WorkerState:
    """This process's state for the study ``key`` (other studies' states are dropped)."""
    if key not in _STATES:
        _STATES.clear()
        _STATES[key] = _WorkerState()
    return _STATES[key]


def metric_names(plan: Plan) -> tuple[list[str], list[str]]:
    """The scalar metric columns and the curve columns, in table order."""
    spec = plan.spec
    muscles = spec.params.muscle_names
    scalars, curves = [], []
    for mov in spec.movements:
        p = f"{mov.label}/"
        scalars += [p + "peak_R_bw_pct", p + "peak_R_N", p + "peak_elevation_deg"]
        scalars += [p + f"R_bw_pct_at_{a:g}deg" for a in spec.angles_deg]
        scalars += [p + f"peak_F_{m}_N" for m in muscles]
        scalars += [p + "n_infeasible", p + "n_failed", p + "max_residual_Nm"]
        curves += [p + "curve_R_bw_pct", *(p + f"curve_F_{m}_N" for m in muscles)]
        curves += [p + "curve_unsolved"]
    return scalars, curves


def run_chunk(plan: Plan, start: int, u: np.ndarray) -> ChunkResult:
    """Run the samples ``start, ..., start + len(u) - 1`` at unit design points ``u``.

    Args:
        plan: the study.
        start: index of the first sample.
        u: their rows of the design, shape (n, n_dims).

    Returns:
        The chunk's rows; a sample's numbers depend only on its row of ``u``.
    """
    spec = plan.spec
    state = worker_state(plan.key)
    n = u.shape[0]
    inputs = input_values(spec, u)
    columns, curves = _empty(plan, n)
    columns = {"sample": np.arange(start, start + n, dtype=np.int64), **inputs, **columns}
    errors: list[str | None] = [None] * n
    for i in range(n):
        overrides: dict[str, Any] = {}
        for var in spec.variables:
            overrides.update(var.overrides(u_values(inputs, var.columns, i), spec.params))
        try:
            _evaluate(plan, state, overrides, i, columns, curves)
        except ShoulderPinError as exc:
            errors[i] = f"{type(exc).__name__}: {exc}"
            logger.info("sample %d: %s", start + i, errors[i])
    return ChunkResult(start, columns, curves, errors)


def nominal(plan: Plan) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The metrics and curves at the base parameters (no variable drawn), one row."""
    columns, curves = _empty(plan, 1)
    _evaluate(plan, _WorkerState(), {}, 0, columns, curves)
    return columns, curves


def _empty(plan: Plan, n: int) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    scalar_names, curve_names = metric_names(plan)
    columns = {name: np.zeros(n) for name in scalar_names}
    labels = [m.label for m in plan.spec.movements]
    curves = {}
    for name in curve_names:
        g = plan.grids_deg[labels.index(name.split("/")[0])].size
        curves[name] = np.zeros((n, g), dtype=bool if name.endswith("unsolved") else float)
    return columns, curves


def _evaluate(plan: Plan, state: _WorkerState, overrides, i: int, columns, curves) -> None:
    spec = plan.spec
    for mov, motion, grid in zip(spec.movements, plan.motions, plan.grids_deg, strict=True):
        params = spec.params.with_overrides({**mov.overrides(), **overrides})
        res = analyze(motion, params, arm=state.arm(params))
        _metrics(res, mov.label, spec.angles_deg, grid, i, columns, curves)


def u_values(inputs: dict[str, np.ndarray], cols: tuple[str, ...], i: int) -> np.ndarray:
    """The values of one variable (its columns) for sample row ``i``."""
    return np.array([inputs[c][i] for c in cols])


def rising_phase(elevation_deg: np.ndarray) -> np.ndarray:
    """Frames up to the first peak of elevation, with the elevation made non-decreasing.

    Returns:
        The elevation of frames 0..argmax [deg], running maximum (the curves' abscissa).
    """
    k = int(np.argmax(elevation_deg))
    return np.maximum.accumulate(elevation_deg[: k + 1])


def _metrics(res, label, angles, grid, i, columns, curves) -> None:
    p = f"{label}/"
    R = res.R_bw_pct
    elev = res.motion.elevation_deg()
    k = int(np.argmax(R))
    columns[p + "peak_R_bw_pct"][i] = R[k]
    columns[p + "peak_R_N"][i] = np.linalg.norm(res.R[k])
    columns[p + "peak_elevation_deg"][i] = elev[k]
    e = rising_phase(elev)
    m = e.size
    for a in angles:
        columns[p + f"R_bw_pct_at_{a:g}deg"][i] = np.interp(a, e, R[:m])
    F = res.F
    unsolved = res.status != SOLVED
    for j, name in enumerate(res.params.muscle_names):
        columns[p + f"peak_F_{name}_N"][i] = F[:, j].max()
        curves[p + f"curve_F_{name}_N"][i] = np.interp(grid, e, F[:m, j])
    columns[p + "n_infeasible"][i] = np.sum(res.status == INFEASIBLE)
    columns[p + "n_failed"][i] = np.sum(res.status == FAILED)
    columns[p + "max_residual_Nm"][i] = res.recruitment.residual_norm_Nm.max()
    curves[p + "curve_R_bw_pct"][i] = np.interp(grid, e, R[:m])
    hi = np.clip(np.searchsorted(e, grid), 0, m - 1)
    lo = np.clip(hi - 1, 0, m - 1)
    curves[p + "curve_unsolved"][i] = unsolved[:m][hi] | unsolved[:m][lo]
