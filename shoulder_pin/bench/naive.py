"""The straightforward per-frame pipeline: the reference that the batched one is checked against.

One frame at a time through the same per-frame math: spherical RNEA, Pinocchio's centre of mass,
the muscle paths (side kept from the previous frame), the moment arms, then PIQP on the
null-space QP of EVERY frame (no pseudo-inverse shortcut), the same dual polish and KKT check,
BVLS for the frames it does not verify, and the joint reaction. Body formulation (M = B F) only.
It is slow on purpose (plain Python loop) and used by the benchmark and its test.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import lsq_linear

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.joint_reaction import joint_reaction
from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.solve.recruitment import (
    FAILED,
    INFEASIBLE,
    SOLVED,
    NullSpaceQP,
    RecruitmentOptions,
    _multipliers_from_primal,
    dual_newton,
    weighted_pseudo_inverse,
)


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
    """One frame: PIQP on the null-space QP, polish, else BVLS feasibility. Returns (F, status)."""
    tol = opt.residual_tol_Nm + opt.residual_tol_rel * np.max(np.abs(b))
    A_plus, N_full, rank = weighted_pseudo_inverse(A[None], e, opt.rank_rtol)
    F0 = A_plus[0] @ b
    r = int(rank[0])
    N = N_full[0][:, r:]
    mu, name = qp.solve(N / hi[:, None], (lo - F0) / hi, (hi - F0) / hi)
    F_qp = np.clip(F0 + N @ mu, lo, hi)
    if name == "PIQP_SOLVED":
        lam0 = _multipliers_from_primal(A[None], e, lo, hi, F_qp[None], 1e-6 * hi)
        F, _, conv = dual_newton(
            A[None], b[None], e, lo, hi, lam0, np.array([tol]), opt.newton_max_iter
        )
        if conv[0]:
            return F[0], SOLVED
    fit = lsq_linear(A, b, bounds=(lo, hi), method="bvls", tol=1e-14, lsmr_tol=None)
    b_star = A @ fit.x
    feasible = np.max(np.abs(b_star - b)) <= tol
    target = b if feasible else b_star
    ntol = tol if feasible else max(tol, 1e-9 * (1.0 + np.abs(target).max()))
    F, _, conv = dual_newton(
        A[None], target[None], e, lo, hi, np.zeros((1, A.shape[0])), np.array([ntol]), 200
    )
    best = F[0] if conv[0] else fit.x
    if feasible:
        return best, SOLVED if conv[0] else FAILED
    return best, INFEASIBLE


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
    qp = NullSpaceQP(3, m, opt.piqp_max_iter)
    state = None
    for k in range(n):
        q, qd, qdd = motion.q[k], motion.qd[k], motion.qdd[k]
        M = arm.body_moments(q, qd, qdd)
        acc = arm.com_acceleration_pinocchio(q, qd, qdd)
        paths = muscle_paths(params, q, continuous=True, previous=state)
        state = paths.wrap.end_state()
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
