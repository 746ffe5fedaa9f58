"""The pipeline over a motion: dynamics -> muscle paths -> moment arms -> recruitment -> reaction.

This is the one place that strings the steps together (see the data flow in the README).

Everything is vectorized over frames: RNEA in one ``pin.rneaInParallel`` call, the muscle geometry
(compiled by numba where installed), the batched recruitment of :mod:`shoulder_pin.solve` (PIQP
only on frames its proposers leave, or on every QP frame with ``solver="piqp"``). Memory is linear
in frames; :func:`analyze_chunks` and :func:`analyze_to_csv` process long inputs in chunks (a
collinear frame at a chunk boundary takes the previous chunk's plane), as one :func:`analyze` call.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin.errors import MotionError, ParameterError
from shoulder_pin.io.atomic import atomic_writer, check_targets
from shoulder_pin.io.csv_table import CsvTableStream
from shoulder_pin.io.sidecar import sidecar_path, with_sidecars, write_sidecars
from shoulder_pin.io.storage import StoTableStream
from shoulder_pin.model.arm import ArmDynamics, ArmModel
from shoulder_pin.model.external_loads import ExternalLoad, spatial_forces
from shoulder_pin.model.frame_kinematics import frame_kinematics
from shoulder_pin.model.glenoid import cone_map, glenoid_measures, shear_map
from shoulder_pin.model.kinematics import singularity_measure
from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.motion import Motion, motion_slice
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters, load_parameters
from shoulder_pin.model.wrapping import WrapState
from shoulder_pin.results import TEXT_COLUMN_VALUES, Results, Summary, summarize
from shoulder_pin.solve.cone import solve_in_cone
from shoulder_pin.solve.penalty import solve_with_penalty
from shoulder_pin.solve.problem import RecruitmentProblem
from shoulder_pin.solve.recruitment import RecruitmentOptions, recruit

logger = logging.getLogger(__name__)

FORMULATIONS: tuple[str, ...] = ("body", "euler")
"""``body``: B F = M (spherical joint, no gimbal lock; default). ``euler``: W F = Q (the paper's
literal Eq. 5), switched to the body form on frames within :data:`EULER_SINGULAR_TOL` of gimbal
lock, where W F = Q loses an equation. Both give the same forces wherever P is invertible."""

EULER_SINGULAR_TOL = 1e-3
"""|sin(theta)| below which the ``euler`` formulation uses the body form (cond(P) > 1e3)."""

STAGES: tuple[str, ...] = ("dynamics", "geometry", "recruitment", "reaction")
"""Keys of the ``timings`` that :func:`analyze` fills: RNEA and the centre-of-mass acceleration;
muscle paths and moment arms; recruitment; joint reaction and glenoid angle [s]."""


def analyze(
    motion: Motion,
    params: ModelParameters | None = None,
    *,
    formulation: str = "body",
    arm: ArmModel | None = None,
    continuous: bool = True,
    options: RecruitmentOptions | None = None,
    timings: dict[str, float] | None = None,
    wrap_state: WrapState | None = None,
    strict: bool = False,
    loads: Sequence[ExternalLoad] = (),
    kernel: str = "auto",
) -> Results:
    """Muscle forces and joint reaction along a motion.

    Args:
        motion: the movement (angles, velocities, accelerations).
        params: the model; None loads the packaged defaults.
        formulation: one of :data:`FORMULATIONS`.
        arm: a prebuilt :class:`ArmModel` for these parameters (reused across calls).
        continuous: break the ties of collinear frames with the neighbouring frame's plane
            (the paths are the shortest at every frame either way).
        options: recruitment tolerances and solver settings.
        timings: if given, filled with the seconds spent in each of :data:`STAGES` (added to).
        wrap_state: the muscle paths' state at the frame before this motion's first one
            (``results.wrap_end_state`` of the previous chunk), to continue a sequence.
        strict: raise instead of returning when a frame is not solved.
        loads: external loads (forces at a point of a segment, moments), constant or with one
            row per frame of the motion; applied through RNEA's external forces.
        kernel: "auto" (``options.kernel``), "numpy" or "numba": geometry and recruitment.

    Returns:
        The results table and its parts; frames that are not solved carry their status
        (``infeasible``: best effort with its residual; ``failed``).

    Raises:
        ParameterError: an unknown formulation.
        MotionError: the motion's dynamics are not finite (velocities or accelerations too large);
            names the frame.
        WrappingError: a muscle point inside its sphere (names the muscle and frame).
        InfeasibleRecruitmentError: ``strict`` and some frames are not solved (names them).
    """
    if formulation not in FORMULATIONS:
        raise ParameterError(
            f"formulation {formulation!r}: must be one of {', '.join(FORMULATIONS)}"
        )
    if not isinstance(motion, Motion):
        raise MotionError(f"motion must be a Motion, not {type(motion).__name__}")
    if params is not None and not isinstance(params, ModelParameters):
        raise ParameterError(
            f"params must be ModelParameters (see load_parameters), not {type(params).__name__}"
        )
    params = params if params is not None else load_parameters()
    arm = arm if arm is not None else ArmModel(params)
    options = options or RecruitmentOptions()
    if kernel != "auto":  # one knob for the geometry's and the recruitment's kernels
        options = dataclasses.replace(options, kernel=kernel)
    clock = _Clock(timings)
    q, qd, qdd = motion.q, motion.qd, motion.qdd
    # Dynamics: the spherical RNEA gives M; Q = P M (tested in test_arm_model) in the body form,
    # RNEA on the Euler chain in the Euler form (where Q is the constraint).
    com = arm.com_humerus_m if arm.n_distal == 0 else None  # the rigid arm's
    kin = frame_kinematics(params, com, q, qd, qdd)  # each sine and cosine once
    chain = _chain_dynamics(motion, arm, formulation, loads)
    if chain is None:  # the paper's rigid arm without external loads
        M = arm.spherical_moments(kin.quat, kin.w, kin.dw)
        Q = arm.generalized_forces(q, qd, qdd) if formulation == "euler" else None
    else:
        M, Q = chain.dynamics.M, chain.dynamics.Q
    _check_finite(motion, M if Q is None else np.concatenate([M, Q], axis=1))
    clock.lap("dynamics")
    paths = muscle_paths(
        params, q, continuous=continuous, previous=wrap_state, kernel=options.kernel, R=kin.R
    )
    arms = moment_arms(paths, P=kin.P)
    if Q is None:
        Q = np.einsum("nij,nj->ni", arms.P, M)
    clock.lap("geometry")
    if formulation == "body":
        A, b = arms.B, M
        form = np.full(motion.n_frames, "body")
    else:
        lock = singularity_measure(q) < EULER_SINGULAR_TOL
        A = np.where(lock[:, None, None], arms.B, arms.W)
        b = np.where(lock[:, None], M, Q)
        form = np.where(lock, "body", "euler")
    directions = paths.force_directions(params.force_side)
    if chain is None:
        acc = kin.com_acceleration
        r0 = arm.mass_kg * (acc - params.gravity_vector)  # Eq. 18 with every muscle force zero
    else:
        r0 = chain.dynamics.joint_force_N
        acc = (r0 + chain.external_force_N) / arm.mass_kg + params.gravity_vector
    clock.lap("dynamics")
    frame = kin.glenoid
    rec, cone = _recruit(params, A, b, directions, frame, r0, options)
    clock.lap("recruitment")
    R = r0 - np.einsum("nm,nmi->ni", rec.F, directions)
    glenoid = glenoid_measures(R, frame, params.stability)
    n_bad = int(np.sum(rec.status != "solved"))
    if n_bad:
        logger.info("%s: %d of %d frame(s) not solved", motion.name, n_bad, motion.n_frames)
    results = Results(
        motion=motion,
        params=params,
        formulation=formulation,
        Q=Q,
        M=M,
        W=arms.W,
        B=arms.B,
        lengths_m=paths.lengths_m,
        wrapped=paths.wrapped,
        recruitment=rec,
        R=R,
        glenoid_angle_deg=np.degrees(glenoid.angle_rad),
        glenoid=glenoid,
        cone=cone,
        com_acceleration=acc,
        constraint_form=form,
        wrap_end_state=paths.end_state() if continuous else None,
        tau_elbow=None if chain is None or arm.n_distal == 0 else chain.dynamics.tau_distal,
        arm_notes=() if chain is None else chain.notes,
    )
    clock.lap("reaction")
    error = results.unsolved_error() if strict else None
    if error is not None:
        raise error
    return results


@dataclasses.dataclass(frozen=True)
class _Chain:
    dynamics: ArmDynamics
    external_force_N: np.ndarray
    notes: tuple[str, ...]


def _chain_dynamics(
    motion: Motion, arm: ArmModel, formulation: str, loads: Sequence[ExternalLoad]
) -> _Chain | None:
    """RNEA over the segmented chain and/or with external forces; None for the rigid, unloaded arm.

    The rigid arm without loads keeps the closed-form path (the paper's numbers, unchanged).
    """
    loads = tuple(loads)
    for load in loads:
        if not isinstance(load, ExternalLoad):
            raise ParameterError(f"loads must be ExternalLoad objects, not {type(load).__name__}")
        if load.n_frames not in (None, motion.n_frames):
            raise ParameterError(
                f"external load {load.name!r} has {load.n_frames} frames, the motion"
                f" {motion.name!r} {motion.n_frames}"
            )
    if arm.n_distal == 0 and not loads:
        return None
    distal = None
    if arm.n_distal and motion.has_elbow:
        distal = (motion.q_elbow, motion.qd_elbow, motion.qdd_elbow)
    q_elbow = None if distal is None else distal[0]
    fext, total = spatial_forces(arm, motion.q, q_elbow, loads)
    dyn = arm.dynamics(
        motion.q, motion.qd, motion.qdd, distal, fext if loads else None, formulation == "euler"
    )
    notes = arm_notes(motion, arm.params, loads)
    return _Chain(dynamics=dyn, external_force_N=total, notes=notes)


def arm_notes(
    motion: Motion, params: ModelParameters, loads: Sequence[ExternalLoad] = ()
) -> tuple[str, ...]:
    """How the arm's dynamics are computed, for the results' metadata (empty for the paper's arm).

    The segmented arm: its elbow torques are not balanced by the model's muscles, and the elbow is
    straight where the motion has no elbow angles; each external load, by name and segment.
    """
    notes: list[str] = []
    if params.segments is not None:
        notes.append(
            "the elbow's torques (tau_elbow_flexion_Nm, tau_pro_sup_Nm) are those the elbow's"
            " muscles must provide: the model's muscles do not cross the elbow"
        )
        if not motion.has_elbow:
            notes.append(f"motion {motion.name!r} has no elbow angles: elbow straight, forearm 0")
    notes += [f"external load {load.name!r} on the {load.body}" for load in loads]
    return tuple(notes)


def _recruit(params, A, b, directions, frame, r0, options):
    """Recruitment with the stability of ``params.stability.mode``: off, constraint or penalty.

    R = r0 - sum_i F_i d_i (Eq. 18; r0 = m (a - g), or the chain's joint force): the border is
    a second-order cone and the shear an affine map of F
    (:func:`shoulder_pin.model.glenoid.cone_map`, ``shear_map``).

    Returns:
        The recruitment, and the cutting planes' report in ``constraint`` mode (else None).
    """
    stability = params.stability
    e, lo, hi = params.cost_diagonal, params.f_min_vector_N, params.f_max_N
    if stability.mode == "off":
        return recruit(A, b, e, lo, hi, options), None
    problem = RecruitmentProblem.create(A, b, e, lo, hi)
    if stability.mode == "constraint":
        C, d = cone_map(frame, directions, r0, stability)
        return solve_in_cone(problem, C, d, options)
    S, s0 = shear_map(frame, directions, r0)
    weight = stability.penalty_weight * float(np.mean(e))
    return solve_with_penalty(problem, S, s0, weight, options), None


def _check_finite(motion: Motion, moments: np.ndarray) -> None:
    """Finite angles can still give infinite moments (huge velocities): name the first frame.

    ``moments`` has a row per frame (M, and Q where RNEA computed it; Q = P M is finite with M).
    """
    bad = ~np.all(np.isfinite(moments), axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise MotionError(
            f"motion {motion.name!r}: the joint moments are not finite at frame {k}"
            f" (t = {motion.time_s[k]:g} s; |qd| = {np.abs(motion.qd[k]).max():.3g} rad/s,"
            f" |qdd| = {np.abs(motion.qdd[k]).max():.3g} rad/s^2): velocities or accelerations"
            " beyond any physical movement"
        )


class _Clock:
    """Accumulates perf_counter laps into a dict (no-op without one)."""

    def __init__(self, timings: dict[str, float] | None) -> None:
        self.timings = timings
        self.t = time.perf_counter()

    def lap(self, stage: str) -> None:
        if self.timings is None:
            return
        now = time.perf_counter()
        self.timings[stage] = self.timings.get(stage, 0.0) + now - self.t
        self.t = now


def analyze_chunks(
    motion: Motion,
    params: ModelParameters | None = None,
    *,
    chunk_frames: int = 10_000,
    formulation: str = "body",
    arm: ArmModel | None = None,
    continuous: bool = True,
    options: RecruitmentOptions | None = None,
    timings: dict[str, float] | None = None,
    loads: Sequence[ExternalLoad] = (),
) -> Iterator[Results]:
    """:func:`analyze` chunk by chunk (memory bounded by ``chunk_frames``), same numbers.

    The muscle paths' wrap state is carried from each chunk into the next, so the side kept on
    each sphere is the one a single call would keep; every other step is frame by frame.

    Yields:
        The results of frames [0, chunk), [chunk, 2 chunk), ... in order.
    """
    if chunk_frames < 1:
        raise ValueError(f"chunk_frames = {chunk_frames}: must be >= 1")
    params = params if params is not None else load_parameters()
    arm = arm if arm is not None else ArmModel(params)
    state = None
    for start in range(0, motion.n_frames, chunk_frames):
        stop = min(start + chunk_frames, motion.n_frames)
        part = motion_slice(motion, start, stop)
        res = analyze(
            part,
            params,
            formulation=formulation,
            arm=arm,
            continuous=continuous,
            options=options,
            timings=timings,
            wrap_state=state,
            loads=[load.frames(start, stop) for load in loads],
        )
        state = res.wrap_end_state
        yield res


def analyze_to_files(
    motion: Motion,
    csv_path: str | os.PathLike[str],
    params: ModelParameters | None = None,
    *,
    sto_path: str | os.PathLike[str] | None = None,
    chunk_frames: int = 10_000,
    force: bool = False,
    metadata: Mapping[str, Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
    **kwargs,
) -> Summary:
    """Stream the results table of :meth:`Results.columns` to a CSV (and a .sto), chunk by chunk.

    Memory is bounded by ``chunk_frames``: no chunk's results or file text outlive it (only five
    numbers per frame are kept, for the summary). Each file is written atomically (it appears
    complete or not at all); floats as ``repr``. The numbers are those of one :func:`analyze`.

    Args:
        motion: the movement.
        csv_path: the results table to write.
        params: the model; None loads the packaged defaults.
        sto_path: also write the table as an OpenSim Storage file (radians; ``status`` as codes).
        chunk_frames: frames analyzed and written at a time.
        force: overwrite existing files.
        metadata: the provenance (:func:`~.results.run_metadata`), to ``<table>.json``; or None.
        progress: called as ``progress(done, total)`` [frames] after each chunk.
        **kwargs: passed to :func:`analyze_chunks` (formulation, arm, options, ...).

    Returns:
        The :class:`~shoulder_pin.results.Summary` of the whole run.
    """
    params = params if params is not None else load_parameters()
    keep: dict[str, list[np.ndarray]] = {k: [] for k in ("R", "elev", "time", "status", "res")}
    n_qp = done = 0
    check_targets(with_sidecars([csv_path, sto_path], metadata), force=force)
    with contextlib.ExitStack() as stack:
        table = CsvTableStream(stack.enter_context(atomic_writer(Path(csv_path), force=force)))
        sto = None
        if sto_path is not None:
            sto = StoTableStream(
                stack.enter_context(atomic_writer(Path(sto_path), force=force)),
                name=Path(sto_path).stem,
                in_degrees=False,
                n_rows=motion.n_frames,
                metadata=metadata,
                levels=TEXT_COLUMN_VALUES,
                sidecar_name=sidecar_path(sto_path).name,
            )
        for res in analyze_chunks(motion, params, chunk_frames=chunk_frames, **kwargs):
            cols = res.columns()
            table.write(cols)
            if sto is not None:
                sto.write(cols)
            keep["R"].append(res.R_bw_pct)
            keep["elev"].append(res.motion.elevation_deg())
            keep["time"].append(res.motion.time_s)
            keep["status"].append(res.status)
            keep["res"].append(res.recruitment.residual_norm_Nm)
            n_qp += res.recruitment.n_qp
            done += res.n_frames
            del res, cols
            if progress is not None:
                progress(done, motion.n_frames)
    write_sidecars([csv_path, sto_path], metadata, TEXT_COLUMN_VALUES, force=force)  # provenance
    joined = {k: np.concatenate(v) for k, v in keep.items()}
    return summarize(
        joined["R"], joined["elev"], joined["time"], joined["status"], joined["res"], n_qp
    )


def analyze_to_csv(
    motion: Motion,
    path: str | os.PathLike[str],
    params: ModelParameters | None = None,
    *,
    chunk_frames: int = 10_000,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
    **kwargs,
) -> dict[str, int]:
    """Stream the results table to a CSV file without metadata (see :func:`analyze_to_files`).

    Returns:
        Counts: ``n_frames``, ``n_solved``, ``n_infeasible``, ``n_failed``.
    """
    s = analyze_to_files(
        motion, path, params, chunk_frames=chunk_frames, force=force, progress=progress, **kwargs
    )
    return {k: getattr(s, k) for k in ("n_frames", "n_solved", "n_infeasible", "n_failed")}
