"""A quadratic penalty on an affine map of the forces, kept a diagonal QP for the engine.

The problem of every frame j: minimize sum_i E_i F_i^2 + w |S F + s0|^2 subject to the problem's
own constraints. The penalty is not diagonal in F, so auxiliary variables u = S F + s0 (q of them)
join the forces with the equations S F - u = -s0 and the cost weight w on each: the augmented
problem is again min x^T diag(E, w) x s.t. [A 0; S -I] x = [b; -s0], bounds, G F <= h, which the
engine solves and certifies as it does any (its weighted pseudo-inverse and null space included).
Every F meets the new equations with one u, so the two problems have the same optimum; u's bounds
are finite (the engine's problems have finite bounds) and never active:
|u| <= |s0| + sum_i |S[:, i]| max(|lower_i|, |upper_i|).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shoulder_pin.solve.engine import solve
from shoulder_pin.solve.problem import RecruitmentOptions, RecruitmentProblem
from shoulder_pin.solve.result import Recruitment


def penalized_problem(
    problem: RecruitmentProblem, S: np.ndarray, s0: np.ndarray, weight: float
) -> RecruitmentProblem:
    """The augmented problem of the module docstring (forces first, then the q auxiliaries).

    Args:
        problem: the batch, n frames of m forces.
        S: shape (n, q, m); s0: shape (n, q) (units of the penalized quantity).
        weight: w [cost / unit^2], > 0.

    Returns:
        The batch with m + q variables and k + q equations.
    """
    n, k, _ = problem.A.shape
    q = S.shape[1]
    w = np.full(n, float(weight))
    eye = np.broadcast_to(np.eye(q), (n, q, q))
    A = np.concatenate(
        [
            np.concatenate([problem.A, np.zeros((n, k, q))], axis=2),
            np.concatenate([S, -eye], axis=2),
        ],
        axis=1,
    )
    reach = np.abs(s0) + np.einsum(
        "nqm,nm->nq", np.abs(S), np.maximum(np.abs(problem.lower), np.abs(problem.upper))
    )
    bound = 2.0 * reach + 1.0
    return RecruitmentProblem.create(
        A,
        np.concatenate([problem.b, -s0], axis=1),
        np.concatenate([problem.E, np.repeat(w[:, None], q, axis=1)], axis=1),
        np.concatenate([problem.lower, -bound], axis=1),
        np.concatenate([problem.upper, bound], axis=1),
        np.concatenate([problem.G, np.zeros((n, problem.p, q))], axis=2),
        problem.h,
    )


def solve_with_penalty(
    problem: RecruitmentProblem,
    S: np.ndarray,
    s0: np.ndarray,
    weight: float,
    options: RecruitmentOptions | None = None,
) -> Recruitment:
    """Minimize F^T E F + w |S F + s0|^2 under the problem's constraints, certified.

    Args:
        problem: the batch; S: shape (n, q, m); s0: shape (n, q); weight: w >= 0 (0: the
            problem itself, solved without auxiliaries).
        options: the engine's tolerances.

    Returns:
        The engine's answer on the augmented problem, restricted to the forces and the
        problem's own equations (``problem`` is the one given; the statuses are the
        certifier's). The augmented problem is feasible exactly when ``problem`` is, so frames
        proven infeasible without the penalty keep that answer (least moment violation) and
        only the others are solved with it.
    """
    if not weight >= 0.0:
        raise ValueError(f"penalty weight {weight!r}: must be >= 0")
    if weight == 0.0:
        return solve(problem, options)
    # The augmented problem is feasible exactly when the problem is: frames proven infeasible
    # without the penalty keep that answer (least moment violation), the others are re-solved.
    free = solve(problem, options)
    rows = np.flatnonzero(free.status != "infeasible")
    if rows.size == 0:
        return free
    rec = solve(penalized_problem(problem.take(rows), S[rows], s0[rows], weight), options)
    m, k = problem.m, problem.k
    out = {}
    for f in dataclasses.fields(Recruitment):
        if f.name == "problem":
            continue
        a, b = getattr(free, f.name), getattr(rec, f.name)
        if f.name in ("F", "F0"):
            b = b[:, :m]
        elif f.name in ("residual", "multipliers", "farkas_y"):
            b = b[:, :k]
        elif f.name == "rank":
            b = b - S.shape[1]  # [A 0; S -I] has rank rank(A) + q
        merged = np.array(a, dtype=object if a.dtype.kind in "US" else a.dtype)
        merged[rows] = b
        out[f.name] = merged.astype(str) if a.dtype.kind in "US" else merged
    return Recruitment(**out, problem=problem)
