"""The straightforward per-frame pipeline: the reference that the batched one is checked against.

One frame at a time through the same per-frame math: spherical RNEA, Pinocchio's centre of mass,
the muscle paths (ties broken by the previous frame), the moment arms, then PIQP on the
null-space QP of EVERY frame (no pseudo-inverse shortcut), polished on PIQP's active set and
KKT-checked, the engine (``solver="piqp"``) for the frames that does not verify, and the joint
reaction. Body formulation (M = B F) only.
It is slow on purpose (plain Python loop) and used by the benchmark and its test.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.joint_reaction import joint_reaction
from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.solve.certify import kkt_conditions
from shoulder_pin.solve.linalg import (
    FREE,
    LOWER,
    UPPER,
    Scaled,
    face_solution,
    pseudo_inverse_solution,
)
from shoulder_pin.solve.piqp_qp import NullSpaceQP
from shoulder_pin.solve.problem import SOLVED, RecruitmentOptions, RecruitmentProblem
from shoulder_pin.solve.recruitment import solve


@dataclasses.dataclass(frozen=True, eq=False)
class NaiveResults:
    """Forces, status and reaction of the per-frame pipeline.

    Attributes:
        F: muscle forces, shape (n, m) [N]; status: per frame, shape (n,);
        R: joint reaction, shape (n, 3) [N], fixed frame.
    """

    F: np.ndarray
    status: np.ndarray
    R: np.ndarray


def recruit_frame(
    A: np.ndarray,
    b: np.ndarray,
    e: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    qp: NullSpaceQP,
    opt: RecruitmentOptions,
) -> tuple[np.ndarray, str]:
    """One frame: PIQP on the null-space QP, polished on its active set and KKT-checked.

    A frame that this does not verify goes to the engine (``solver="piqp"``), whose certifier
    decides. Returns (F, status).
    """
    problem = RecruitmentProblem.create(A[None], b[None], e, lo, hi)
    sc = Scaled(problem)
    F0, _, _ = pseudo_inverse_solution(sc, opt.rank_rtol)
    s = sc.s[0]
    _, S, Vt = np.linalg.svd(sc.A[0])
    r = int(np.sum(S > np.sqrt(opt.rank_rtol) * S[0]))
    N = Vt[r:].T * s[:, None]  # E-orthonormal null-space basis (per-frame SVD: the naive way)
    name = ""
    if N.shape[1] == qp.n_var:
        mu, name = qp.solve(N / hi[:, None], (lo - F0[0]) / hi, (hi - F0[0]) / hi)
        F_qp = np.clip(F0[0] + N @ mu, lo, hi)
    if name == "PIQP_SOLVED":
        tol = 1e-6 * np.maximum(hi, 1.0)
        state = np.where(F_qp <= lo + tol, LOWER, np.where(F_qp >= hi - tol, UPPER, FREE))
        F, lam, eta = face_solution(sc, state[None], None, opt.rank_rtol)
        ok, _, _ = kkt_conditions(problem, F, lam, eta, opt)
        if ok[0]:
            return F[0], SOLVED.value
    rec = solve(problem, dataclasses.replace(opt, solver="piqp"))
    return rec.F[0], str(rec.status[0])


def analyze_naive(
    motion: Motion,
    params: ModelParameters,
    *,
    arm: ArmModel | None = None,
    options: RecruitmentOptions | None = None,
) -> NaiveResults:
    """The body-form pipeline one frame at a time (see the module docstring)."""
    arm = arm if arm is not None else ArmModel(params)
    opt = options or RecruitmentOptions()
    e, lo, hi = params.cost_diagonal, params.f_min_vector_N, params.f_max_N
    n, m = motion.n_frames, len(params.muscle_names)
    F = np.empty((n, m))
    R = np.empty((n, 3))
    status = np.empty(n, dtype=object)
    qp = NullSpaceQP(m - 3, m, opt.piqp_max_iter)
    state = None
    for k in range(n):
        q, qd, qdd = motion.q[k], motion.qd[k], motion.qdd[k]
        M = arm.body_moments(q, qd, qdd)
        acc = arm.com_acceleration_pinocchio(q, qd, qdd)
        paths = muscle_paths(params, q, continuous=True, previous=state)
        state = paths.end_state()
        B = moment_arms(paths).B[0]
        F[k], status[k] = recruit_frame(B, M, e, lo, hi, qp, opt)
        R[k] = joint_reaction(
            arm.mass_kg,
            acc,
            params.gravity_vector,
            F[k : k + 1],
            paths.force_directions(params.force_side),
        )[0]
    return NaiveResults(F=F, status=status.astype(str), R=R)
