"""The pipeline over a motion: dynamics -> muscle paths -> moment arms -> recruitment -> reaction.

This is the one place that strings the steps together (see the data flow in the README).
"""

from __future__ import annotations

import logging

import numpy as np

from shoulder_pin.arm_model import ArmModel
from shoulder_pin.errors import MotionError, ParameterError
from shoulder_pin.euler import singularity_measure
from shoulder_pin.joint_reaction import angle_to_glenoid_deg, glenoid_normal, joint_reaction
from shoulder_pin.moment_arms import moment_arms
from shoulder_pin.motions import Motion
from shoulder_pin.muscle_paths import muscle_paths
from shoulder_pin.parameters import ModelParameters, load_parameters
from shoulder_pin.recruitment import RecruitmentOptions, recruit
from shoulder_pin.results import Results

logger = logging.getLogger(__name__)

FORMULATIONS: tuple[str, ...] = ("body", "euler")
"""``body``: B F = M (spherical joint, no gimbal lock; default). ``euler``: W F = Q (the paper's
literal Eq. 5), switched to the body form on frames within :data:`EULER_SINGULAR_TOL` of gimbal
lock, where W F = Q loses an equation. Both give the same forces wherever P is invertible."""

EULER_SINGULAR_TOL = 1e-3
"""|sin(theta)| below which the ``euler`` formulation uses the body form (cond(P) > 1e3)."""


def analyze(
    motion: Motion,
    params: ModelParameters | None = None,
    *,
    formulation: str = "body",
    arm: ArmModel | None = None,
    continuous: bool = True,
    options: RecruitmentOptions | None = None,
    strict: bool = False,
) -> Results:
    """Muscle forces and joint reaction along a motion.

    Args:
        motion: the movement (angles, velocities, accelerations).
        params: the model; None loads the packaged defaults.
        formulation: one of :data:`FORMULATIONS`.
        arm: a prebuilt :class:`ArmModel` for these parameters (reused across calls).
        continuous: keep muscle paths on their side of the spheres from frame to frame.
        options: recruitment tolerances and solver settings.
        strict: raise instead of returning when a frame is not solved.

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
    params = params if params is not None else load_parameters()
    arm = arm if arm is not None else ArmModel(params)
    q, qd, qdd = motion.q, motion.qd, motion.qdd
    Q = arm.generalized_forces(q, qd, qdd)
    M = arm.body_moments(q, qd, qdd)
    _check_finite(motion, Q, M)
    paths = muscle_paths(params, q, continuous=continuous)
    arms = moment_arms(paths)
    if formulation == "body":
        A, b = arms.B, M
        form = np.full(motion.n_frames, "body")
    else:
        lock = singularity_measure(q) < EULER_SINGULAR_TOL
        A = np.where(lock[:, None, None], arms.B, arms.W)
        b = np.where(lock[:, None], M, Q)
        form = np.where(lock, "body", "euler")
    rec = recruit(A, b, params.cost_diagonal, params.f_min_vector_N, params.f_max_N, options)
    acc = arm.com_acceleration(q, qd, qdd)
    R = joint_reaction(
        arm.mass_kg, acc, params.gravity_vector, rec.F, paths.force_directions(params.force_side)
    )
    angle = angle_to_glenoid_deg(R, glenoid_normal(params, q))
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
        glenoid_angle_deg=angle,
        com_acceleration=acc,
        constraint_form=form,
    )
    error = results.unsolved_error() if strict else None
    if error is not None:
        raise error
    return results


def _check_finite(motion: Motion, Q: np.ndarray, M: np.ndarray) -> None:
    """Finite angles can still give infinite moments (huge velocities): name the first frame."""
    bad = ~np.all(np.isfinite(Q) & np.isfinite(M), axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise MotionError(
            f"motion {motion.name!r}: the joint moments are not finite at frame {k}"
            f" (t = {motion.time_s[k]:g} s; |qd| = {np.abs(motion.qd[k]).max():.3g} rad/s,"
            f" |qdd| = {np.abs(motion.qdd[k]).max():.3g} rad/s^2): velocities or accelerations"
            " beyond any physical movement"
        )
