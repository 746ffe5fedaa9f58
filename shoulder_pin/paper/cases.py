"""The paper's cases computed with the model: the movements, the 45 deg cases, the moment arms.

Each function takes the parameters and returns plain numbers or :class:`Results`; the report, the
sensitivity study and ``reproduce`` are built from them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.paper.literature import moment_arm_bands
from shoulder_pin.paper.movements import BUILTIN_MOTIONS, builtin_motion, static_pose
from shoulder_pin.pipeline import analyze
from shoulder_pin.results import Results

MOVEMENTS: tuple[str, ...] = tuple(BUILTIN_MOTIONS)
"""The four movements of section 2.5, by their CLI names."""


def run_movements(
    params: ModelParameters, n_frames: int, movements: tuple[str, ...] = MOVEMENTS
) -> dict[str, Results]:
    """Analyze the paper's movements (no load in the hand) with ``n_frames`` frames each."""
    arm = ArmModel(params.with_overrides({"load.mass_kg": 0.0}))
    return {
        name: analyze(builtin_motion(name, n_frames), arm.params, arm=arm) for name in movements
    }


def static_45(params: ModelParameters) -> dict[str, Any]:
    """The 45 deg static comparison of section 3.2: no load, and 2 kg in the hand."""
    out: dict[str, Any] = {}
    for key, mass in (("no_load", 0.0), ("load_2kg", 2.0)):
        res = analyze(static_pose(45.0), params.with_overrides({"load.mass_kg": mass}))
        out[f"{key}_R_bw_pct"] = float(res.R_bw_pct[0])
        out[f"{key}_status"] = str(res.status[0])
    out["load_distance_m"] = params.load_distance_m
    return out


def load_distance_for(params: ModelParameters, target_bw_pct: float) -> float | None:
    """The load distance at which 2 kg at 45 deg gives ``target_bw_pct`` (bisection), or None."""

    def f(d: float) -> float:
        p = params.with_overrides({"load.mass_kg": 2.0, "load.distance_m": d})
        res = analyze(static_pose(45.0), p)
        return float(res.R_bw_pct[0]) - target_bw_pct

    lo, hi = 0.05, 1.0
    f_lo, f_hi = f(lo), f(hi)
    if f_lo > 0 or f_hi < 0:
        return None
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def moment_arm_crossings(params: ModelParameters) -> dict[str, float | None]:
    """Elevation [deg] where AD and PD start elevating (W_theta < 0) in scapular-plane abduction.

    None where the muscle never elevates, or where the model has no muscle of that name.
    """
    elev = np.arange(0.0, 180.0 + 1e-9, 0.5)
    q = np.zeros((elev.size, 3))
    q[:, 1] = -np.radians(elev)
    W = moment_arms(muscle_paths(params, q)).W[:, 1, :]
    out: dict[str, float | None] = {}
    for name in ("AD", "PD"):
        if name not in params.muscle_names:
            out[f"{name}_elevating_from_deg"] = None
            continue
        col = W[:, params.muscle_names.index(name)]
        neg = np.flatnonzero(col < 0)
        out[f"{name}_elevating_from_deg"] = float(elev[neg[0]]) if neg.size else None
    return out


def literature_comparison(params: ModelParameters) -> list[dict[str, Any]]:
    """Our elevation moment arms (abductor positive, mm) at the literature's glenohumeral angles.

    Only for the model's muscles that the literature names (by name); the others have no row.
    """
    bands = moment_arm_bands()
    k = params.scapular_ratio
    rows = []
    for name, ang, lo, hi in zip(
        bands["muscle"], bands["angle_deg"], bands["low_mm"], bands["high_mm"], strict=True
    ):
        if name not in params.muscle_names:
            continue
        elev = ang / (1.0 - k)
        q = np.array([[0.0, -math.radians(elev), 0.0]])
        w = -1e3 * moment_arms(muscle_paths(params, q)).W[0, 1, params.muscle_names.index(name)]
        rows.append(
            {
                "muscle": str(name),
                "glenohumeral_deg": float(ang),
                "elevation_deg": float(elev),
                "ours_mm": float(w),
                "low_mm": float(lo),
                "high_mm": float(hi),
                "within_2mm": bool(lo - 2.0 <= w <= hi + 2.0),
            }
        )
    return rows
