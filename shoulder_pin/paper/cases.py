"""The paper's cases computed with the model: the movements, the 45 deg cases, the moment arms.

Each function takes the parameters and returns plain numbers or :class:`Results`; the report, the
sensitivity study and ``reproduce`` are built from them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.paper.literature import PAPER, moment_arm_bands
from shoulder_pin.paper.movements import (
    BUILTIN_MOTIONS,
    MAX_ELEVATION_DEG,
    MOVEMENTS,
    builtin_motion,
    minimum_jerk_abduction,
    static_pose,
    time_at_elevation,
)
from shoulder_pin.pipeline import analyze
from shoulder_pin.results import Results, Summary, frame_ranges
from shoulder_pin.solve.recruitment import INFEASIBLE, SOLVED

MOVEMENT_NAMES: tuple[str, ...] = tuple(BUILTIN_MOTIONS)
"""The four movements of section 2.5, by their CLI names."""


def run_movements(
    params: ModelParameters, n_frames: int, movements: tuple[str, ...] = MOVEMENT_NAMES
) -> dict[str, Results]:
    """Analyze the paper's movements (no load in the hand) with ``n_frames`` frames each."""
    arm = ArmModel(params.with_overrides({"load.mass_kg": 0.0}))
    return {
        name: analyze(builtin_motion(name, n_frames), arm.params, arm=arm) for name in movements
    }


@dataclasses.dataclass(frozen=True)
class Case45:
    """The reaction at the paper's 45 deg case, moving (slow abduction) and static.

    Attributes:
        load_mass_kg: mass in the hand [kg]; load_distance_m: its distance from the joint [m].
        moving_R_bw_pct: at the 45 deg frame of the slow abduction, arm moving, load's mass and
            inertia included (the paper's case) [% BW]; moving_status its status.
        static_R_bw_pct: the static pose at 45 deg [% BW]; static_status its status.
        time_s: the time of the 45 deg frame in the slow abduction [s].
    """

    load_mass_kg: float
    load_distance_m: float
    moving_R_bw_pct: float
    moving_status: str
    static_R_bw_pct: float
    static_status: str
    time_s: float


CASE_MOVEMENT = "slow-abduction"
"""The movement in which the paper evaluates its 45 deg cases."""


def case_45(params: ModelParameters, load_mass_kg: float) -> Case45:
    """The 45 deg case with ``load_mass_kg`` in the hand, moving and static."""
    p = params.with_overrides({"load.mass_kg": load_mass_kg})
    t = time_at_elevation(CASE_MOVEMENT, PAPER.case_elevation_deg)
    moving = analyze(MOVEMENTS[CASE_MOVEMENT].at(np.array([t])), p)
    static = analyze(static_pose(PAPER.case_elevation_deg), p)
    return Case45(
        load_mass_kg=load_mass_kg,
        load_distance_m=p.load_distance_m,
        moving_R_bw_pct=float(moving.R_bw_pct[0]),
        moving_status=str(moving.status[0]),
        static_R_bw_pct=float(static.R_bw_pct[0]),
        static_status=str(static.status[0]),
        time_s=t,
    )


def cases_45(params: ModelParameters) -> tuple[Case45, Case45]:
    """The paper's two 45 deg cases: no load, and :attr:`PaperNumbers.load_mass_kg` in the hand."""
    return case_45(params, 0.0), case_45(params, PAPER.load_mass_kg)


def load_distance_for(params: ModelParameters, target_bw_pct: float) -> float | None:
    """The load distance [m] at which the loaded 45 deg case (moving) gives ``target_bw_pct``.

    Bisection on [0.05, 1] m; None if the target is outside what that range gives.
    """

    def f(d: float) -> float:
        p = params.with_overrides({"load.distance_m": d})
        return case_45(p, PAPER.load_mass_kg).moving_R_bw_pct - target_bw_pct

    lo, hi = 0.05, 1.0
    if f(lo) > 0 or f(hi) < 0:
        return None
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@dataclasses.dataclass(frozen=True)
class Crossing:
    """Where a muscle's elevation moment arm changes sign in scapular-plane abduction.

    Attributes:
        muscle: its name.
        elevation_deg: humerothoracic elevation from which it elevates [deg] (None: never).
        glenohumeral_deg: the same, relative to the scapula: elevation (1 - k) [deg].
        paper_deg: where the paper's Fig. 3 puts it [deg].
    """

    muscle: str
    elevation_deg: float | None
    glenohumeral_deg: float | None
    paper_deg: float


def moment_arm_crossings(params: ModelParameters) -> tuple[Crossing, ...]:
    """The elevation [deg] from which AD and PD elevate (W_theta < 0), to about 1e-3 deg.

    Muscles the paper names but the parameter file lacks are left out.
    """
    elev = np.arange(0.0, 180.0 + 1e-9, 0.05)
    q = np.zeros((elev.size, 3))
    q[:, 1] = -np.radians(elev)
    W = moment_arms(muscle_paths(params, q)).W[:, 1, :]
    out = []
    for name, paper_deg in PAPER.elevating_from_deg.items():
        if name not in params.muscle_names:
            continue
        col = W[:, params.muscle_names.index(name)]
        neg = np.flatnonzero((col[1:] < 0) & (col[:-1] >= 0))
        at = None
        if neg.size:
            j = int(neg[0])
            at = float(elev[j] + (elev[j + 1] - elev[j]) * col[j] / (col[j] - col[j + 1]))
        gh = None if at is None else at * (1.0 - params.scapular_ratio)
        out.append(Crossing(name, at, gh, paper_deg))
    return tuple(out)


@dataclasses.dataclass(frozen=True)
class BandEdge:
    """The edge of a band of infeasible frames, located by bisection in time.

    Attributes:
        time_s: the last feasible time next to the band [s] (within ``EDGE_TOL_S``).
        elevation_deg: the elevation there [deg].
        R_bw_pct: the reaction there: the limit of the feasible reaction at the edge [% BW].
        side: ``"start"`` (the band begins after it) or ``"end"`` (the band ends before it).
    """

    time_s: float
    elevation_deg: float
    R_bw_pct: float
    side: str


EDGE_TOL_S = 1e-9
"""Bisection tolerance on the time of a band's edge [s]."""


@dataclasses.dataclass(frozen=True)
class Headline:
    """A movement's headline numbers, independent of the sampling.

    Attributes:
        name: the movement.
        summary: the sampled run's :class:`~shoulder_pin.results.Summary`.
        max_R_bw_pct: the maximum reaction over the feasible part of the movement: over the
            solved frames and the edges of the infeasible bands [% BW] (None if nothing solves).
        elevation_at_max_deg: where that maximum is [deg].
        at_band_edge: whether the maximum is the limit at a band's edge.
        edges: the located edges of the infeasible bands.
        bands_deg: each infeasible band's elevation range, from its located edges [deg].
    """

    name: str
    summary: Summary
    max_R_bw_pct: float | None
    elevation_at_max_deg: float | None
    at_band_edge: bool
    edges: tuple[BandEdge, ...]
    bands_deg: tuple[tuple[float, float], ...]


def _edge(
    name: str, params: ModelParameters, arm: ArmModel, t_ok: float, t_bad: float, side: str
) -> BandEdge:
    movement = MOVEMENTS[name]
    r_ok = None
    while abs(t_bad - t_ok) > EDGE_TOL_S:
        mid = 0.5 * (t_ok + t_bad)
        res = analyze(movement.at(np.array([mid])), params, arm=arm)
        if res.status[0] == SOLVED:
            t_ok, r_ok = mid, float(res.R_bw_pct[0])
        else:
            t_bad = mid
    if r_ok is None:
        r_ok = float(analyze(movement.at(np.array([t_ok])), params, arm=arm).R_bw_pct[0])
    elev = float(movement.at(np.array([t_ok])).elevation_deg()[0])
    return BandEdge(t_ok, elev, r_ok, side)


def headline(name: str, res: Results, arm: ArmModel | None = None) -> Headline:
    """The headline of movement ``name`` run as ``res``: band edges located by bisection."""
    params = res.params
    arm = arm if arm is not None else ArmModel(params)
    t, status = res.motion.time_s, res.status
    solved = status == SOLVED
    edges: list[BandEdge] = []
    bands = []
    for first, last in frame_ranges(np.flatnonzero(status == INFEASIBLE)):
        lo = hi = None
        if first > 0 and solved[first - 1]:
            lo = _edge(name, params, arm, t[first - 1], t[first], "start")
            edges.append(lo)
        if last < len(t) - 1 and solved[last + 1]:
            hi = _edge(name, params, arm, t[last + 1], t[last], "end")
            edges.append(hi)
        e = res.motion.elevation_deg()
        bands.append(
            (
                lo.elevation_deg if lo else float(e[first]),
                hi.elevation_deg if hi else float(e[last]),
            )
        )
    s = res.summary()
    best, where, at_edge = s.max_R_bw_pct_solved, s.elevation_at_max_solved_deg, False
    for edge in edges:
        if best is None or edge.R_bw_pct > best:
            best, where, at_edge = edge.R_bw_pct, edge.elevation_deg, True
    return Headline(name, s, best, where, at_edge, tuple(edges), tuple(bands))


def headlines(runs: Mapping[str, Results]) -> dict[str, Headline]:
    """:func:`headline` of every run (one arm model per parameter set)."""
    arms: dict[int, ArmModel] = {}
    out = {}
    for name, res in runs.items():
        arm = arms.setdefault(id(res.params), ArmModel(res.params))
        out[name] = headline(name, res, arm)
    return out


INVIVO_DURATIONS_S: tuple[float, ...] = (0.73, 1.0, 1.5, 2.0)
"""Durations of the in vivo stand-in tried by :func:`invivo_duration_study` [s]."""


def invivo_duration_study(
    params: ModelParameters, n_frames: int, durations_s: tuple[float, ...] = INVIVO_DURATIONS_S
) -> list[tuple[float, Headline]]:
    """The in vivo stand-in's headline for each duration (the paper gives only "about 0.73 s")."""
    p = params.with_overrides({"load.mass_kg": 0.0})
    arm = ArmModel(p)
    out = []
    for d in durations_s:
        motion = minimum_jerk_abduction(d, n_frames, MAX_ELEVATION_DEG)
        res = analyze(motion, p, arm=arm)
        # Band edges need the movement at any time: only the packaged duration has one.
        s = res.summary()
        out.append(
            (
                d,
                Headline(
                    "invivo-abduction",
                    s,
                    s.max_R_bw_pct_solved,
                    s.elevation_at_max_solved_deg,
                    False,
                    (),
                    (),
                ),
            )
        )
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
