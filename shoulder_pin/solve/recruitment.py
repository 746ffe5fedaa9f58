"""Muscle recruitment (Eq. 7-17), the public entry point: :func:`recruit` on arrays.

For every frame: find F (n_muscles) minimizing F^T E F subject to A F = b and F_min <= F <= F_max
(and optional extra rows G F <= h), where (A, b) is either (W, Q) in the paper's Euler form or
(B, M) in the singularity-free body form (the same constraint wherever P is invertible).

Step 1 (Eq. 8-10): F0 = W+ b with the weighted pseudo-inverse W+ = E^-1 A^T (A E^-1 A^T)^-1, in
closed form and rank-revealing, so it stays defined where A loses rank (the Euler form at
theta = 0). Where F0 is within the bounds it is the optimum.

Step 2 (Eq. 11-17): F = F0 + N mu, N an E-orthonormal null-space basis (N^T E N = I), h = F0^T E N
= 0, and the QP of Eq. 12 is min 1/2 mu^T mu subject to the bounds on F0 + N mu, solved by PIQP
(``solver="piqp"``: every such frame) or first by batched active-set predictions (``"auto"``).

Every frame's status is then set by one certifier from the KKT conditions or a Farkas
certificate (:mod:`shoulder_pin.solve.certify`); the engine is :mod:`shoulder_pin.solve.engine`.
"""

from __future__ import annotations

import numpy as np

from shoulder_pin.solve.engine import solve
from shoulder_pin.solve.linalg import weighted_pseudo_inverse
from shoulder_pin.solve.piqp_qp import NullSpaceQP
from shoulder_pin.solve.problem import (
    FAILED,
    INFEASIBLE,
    SOLVED,
    SOLVERS,
    STATUSES,
    RecruitmentOptions,
    RecruitmentProblem,
    Status,
)
from shoulder_pin.solve.result import METHODS, Recruitment

__all__ = [
    "FAILED",
    "INFEASIBLE",
    "METHODS",
    "SOLVED",
    "SOLVERS",
    "STATUSES",
    "NullSpaceQP",
    "Recruitment",
    "RecruitmentOptions",
    "RecruitmentProblem",
    "Status",
    "recruit",
    "solve",
    "weighted_pseudo_inverse",
]


def recruit(
    A: np.ndarray,
    b: np.ndarray,
    e: np.ndarray,
    f_min: np.ndarray,
    f_max: np.ndarray,
    options: RecruitmentOptions | None = None,
    *,
    G: np.ndarray | None = None,
    h: np.ndarray | None = None,
) -> Recruitment:
    """Solve the recruitment problem on every frame (two-step method of Eq. 7-17, certified).

    Args:
        A: constraint matrices W (Euler form) or B (body form), shape (n, 3, m) [m].
        b: Q or M, shape (n, 3) [N m].
        e: diagonal of the cost weight E, shape (m,) or (n, m).
        f_min, f_max: force bounds, shape (m,) or (n, m) [N].
        options: tolerances and solver (``options.solver``: see :data:`SOLVERS`).
        G: extra inequality rows G F <= h, shape (p, m) or (n, p, m) (e.g. glenoid stability).
        h: their right-hand sides, shape (p,) or (n, p).

    Returns:
        The forces and per-frame status (see :class:`Recruitment`).

    Raises:
        RecruitmentInputError: inconsistent shapes or non-finite values (names the array).

    Note:
        Pass well-conditioned constraints. The Euler form W = P B within about 1e-6 rad of the
        gimbal lock has cond(W) > 1e6: there a frame may not verify (status ``failed``, never
        ``solved`` unverified), and at the lock itself W F = Q has lost an equation, so its
        optimum is a different problem's. :func:`shoulder_pin.pipeline.analyze` therefore uses
        the body form B F = M near the lock (``EULER_SINGULAR_TOL``).
    """
    problem = RecruitmentProblem.create(A, b, e, f_min, f_max, G, h)
    return solve(problem, options)
