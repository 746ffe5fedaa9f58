"""The one certifier: every frame's status comes from :func:`certify`, whatever proposed the answer.

A frame is ``solved`` when its proposed (F, lambda, eta) meets the KKT conditions of the convex
recruitment QP (which make F its unique global optimum, E being positive):

1. primal feasibility: |A F - b|_inf <= tol_b, lower - tol_F <= F <= upper + tol_F,
   G F <= h + tol_G;
2. stationarity: nu = 2 E F - A^T lambda + G^T eta vanishes on free forces;
3. multiplier signs: nu_i >= 0 where F_i is at its lower bound, <= 0 at its upper bound; eta >= 0;
4. complementarity: eta_j = 0 on rows with slack h_j - (G F)_j > tol_G (bounds: nu is nonzero only
   on forces at a bound, which 2. already demands).

2-4 hold to ``stationarity_tol_rel`` times the size of the gradient terms. A frame is
``infeasible`` when its Farkas certificate (y, z) proves, with rounding margins, that no F within
the bounds and G F <= h + tol_G reaches |A F - b|_inf <= tol_b (see the bound in
:mod:`shoulder_pin.solve.problem`), and its best-effort F lies within the bounds. Anything else is
``failed``. The tolerances are the named fields of
:class:`~shoulder_pin.solve.problem.RecruitmentOptions`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shoulder_pin.solve import kernel
from shoulder_pin.solve.linalg import row_all, row_max, row_sum
from shoulder_pin.solve.problem import (
    FAILED,
    INFEASIBLE,
    SOLVED,
    RecruitmentOptions,
    RecruitmentProblem,
)

_STATUS_VALUES = np.array([SOLVED.value, INFEASIBLE.value, FAILED.value], dtype="<U10")


@dataclasses.dataclass(frozen=True, eq=False)
class Certification:
    """What :func:`certify` found, per frame.

    Attributes:
        status: one of the :class:`~shoulder_pin.solve.problem.Status` values, shape (n,).
        kkt_ok: the KKT conditions hold (implies status ``solved``), shape (n,).
        farkas_ok: the Farkas certificate is valid (and the KKT conditions do not hold), (n,).
        residual: A F - b, shape (n, k).
        nu: the bound multipliers 2 E F - A^T lambda + G^T eta, shape (n, m) (NaN rows where
            no multipliers were given).
        farkas_gap: the certificate's gap y^T b - z^T h - max_box c^T F (NaN without one), (n,).
    """

    status: np.ndarray
    kkt_ok: np.ndarray
    farkas_ok: np.ndarray
    residual: np.ndarray
    nu: np.ndarray
    farkas_gap: np.ndarray


def bound_tolerance(problem: RecruitmentProblem, options: RecruitmentOptions) -> float:
    """Distance within which a force counts as at its bound [N]."""
    return options.bound_tol_N


def kkt_conditions(
    problem: RecruitmentProblem,
    F: np.ndarray,
    lam: np.ndarray,
    eta: np.ndarray | None,
    options: RecruitmentOptions,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Whether (F, lambda, eta) meet the KKT conditions, frame by frame.

    Args:
        problem: the batch (n frames).
        F: forces, shape (n, m) [N]; lam: multipliers of A F = b, shape (n, k) (NaN: none);
        eta: multipliers of G F <= h, shape (n, p) (None: zeros).
        options: the tolerances.

    Returns:
        ok (n,) bool, the residual A F - b (n, k), and nu (n, m).

    With ``options.kernel`` resolving to numba (see :func:`shoulder_pin.solve.kernel.use_kernel`)
    and no extra rows, the same conditions are checked by the compiled
    :func:`shoulder_pin.solve.kernel.kkt_batch`.
    """
    if kernel.use_kernel(problem, options):
        return kernel.kkt_conditions(problem, F, lam, options)
    A, b, E, lo, hi, G, h = (
        problem.A,
        problem.b,
        problem.E,
        problem.lower,
        problem.upper,
        problem.G,
        problem.h,
    )
    n, p = A.shape[0], problem.p
    if eta is None:
        eta = np.zeros((n, p))
    F_ok = row_all(np.isfinite(F))
    finite = F_ok & row_all(np.isfinite(lam)) & row_all(np.isfinite(eta))
    if not F_ok.all():
        F = np.where(F_ok[:, None], F, lo)
    if not finite.all():
        lam = np.where(finite[:, None], lam, 0.0)
    residual = np.einsum("nkm,nm->nk", A, F) - b
    residual[~F_ok] = np.nan
    primal = row_max(np.abs(residual)) <= problem.residual_tol(options)
    btol = bound_tolerance(problem, options)
    grad = 2.0 * E * F
    At_lam = np.einsum("nkm,nk->nm", A, lam)
    nu = grad - At_lam
    scale = row_max(np.abs(grad)) + row_max(np.abs(At_lam))
    if p:
        eta = np.where(finite[:, None], eta, 0.0)
        Gt_eta = np.einsum("npm,np->nm", G, eta)
        nu += Gt_eta
        scale += row_max(np.abs(Gt_eta))
    scale += 1e-300
    # (n, m) contiguous: comparisons with a broadcast (n, 1) column are slow for small m
    stol = np.repeat(options.stationarity_tol_rel * scale, problem.m).reshape(n, problem.m)
    at_lo = F <= lo + btol
    at_hi = F >= hi - btol
    # Within the bounds, and nu signed as the face demands: nu >= -stol unless at the upper
    # bound only, nu <= stol unless at the lower bound only (free: |nu| <= stol).
    good = (F >= lo - btol) & (F <= hi + btol)
    good &= at_hi | (nu >= -stol)
    good &= at_lo | (nu <= stol)
    ok = finite & primal & row_all(good)
    if p:
        slack = h - np.einsum("npm,nm->np", G, F)
        itol = options.inequality_tol
        eta_scale = stol[:, :1] / (np.max(np.abs(G), axis=2) + 1e-300)
        rows_ok = (slack >= -itol) & (eta >= -eta_scale) & ((slack <= itol) | (eta <= eta_scale))
        ok &= row_all(rows_ok)
    if not finite.all():
        nu[~finite] = np.nan
    return ok, residual, nu


def farkas_gap(
    problem: RecruitmentProblem, y: np.ndarray, z: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """The gap of a Farkas certificate and its rounding margin, frame by frame.

    Args:
        problem: the batch; y: shape (n, k); z: shape (n, p), >= 0 (None: zeros).

    Returns:
        gap = y^T b - z^T h - max_{lower <= F <= upper} (A^T y - G^T z)^T F, and a bound on its
        rounding error, both shape (n,) (NaN gap where y is not finite).
    """
    n = problem.n
    if z is None:
        z = np.zeros((n, problem.p))
    c = np.einsum("nkm,nk->nm", problem.A, y) - np.einsum("npm,np->nm", problem.G, z)
    top = np.maximum(c * problem.lower, c * problem.upper)
    yb, zh = y * problem.b, z * problem.h
    gap = row_sum(yb) - row_sum(zh) - row_sum(top)
    size = (
        row_sum(np.abs(yb))
        + row_sum(np.abs(zh))
        + row_sum(np.abs(top))
        + np.einsum("nkm,nk->n", np.abs(problem.A), np.abs(y)) * row_max(np.abs(problem.upper))
    )
    return gap, 1e-12 * size


def farkas_conditions(
    problem: RecruitmentProblem,
    F: np.ndarray,
    y: np.ndarray,
    z: np.ndarray | None,
    options: RecruitmentOptions,
) -> tuple[np.ndarray, np.ndarray]:
    """Whether (y, z) prove the frame infeasible beyond the tolerances, and F is bounded.

    The proof: for F within the bounds with G F <= h + tol_G, y^T (b - A F) >= gap - tol_G |z|_1,
    while |A F - b|_inf <= tol_b would give y^T (b - A F) <= tol_b |y|_1. So gap - margin >
    tol_b |y|_1 + tol_G |z|_1 leaves no such F.

    Returns:
        ok (n,) bool and the gap (n,).
    """
    n = problem.n
    if z is None:
        z = np.zeros((n, problem.p))
    finite = row_all(np.isfinite(y)) & row_all(np.isfinite(z))
    y = np.where(finite[:, None], y, 0.0)
    z = np.where(finite[:, None], z, 0.0)
    gap, margin = farkas_gap(problem, y, z)
    need = problem.residual_tol(options) * row_sum(np.abs(y)) + (
        options.inequality_tol * row_sum(np.abs(z))
    )
    btol = bound_tolerance(problem, options)
    bounded = row_all(np.isfinite(F) & (F >= problem.lower - btol) & (F <= problem.upper + btol))
    ok = finite & row_all(z >= 0.0) & (gap - margin > need) & bounded
    return ok, np.where(finite, gap, np.nan)


def certify(
    problem: RecruitmentProblem,
    F: np.ndarray,
    lam: np.ndarray | None = None,
    eta: np.ndarray | None = None,
    farkas_y: np.ndarray | None = None,
    farkas_z: np.ndarray | None = None,
    options: RecruitmentOptions | None = None,
) -> Certification:
    """Set every frame's status from its proposed answer (the only place statuses are decided).

    Args:
        problem: the batch of n problems.
        F: proposed forces (the optimum, or the best effort of an infeasible frame), (n, m) [N].
        lam: proposed multipliers of A F = b, shape (n, k); NaN rows (or None) propose none.
        eta: proposed multipliers of G F <= h, shape (n, p), >= 0 (None: zeros).
        farkas_y, farkas_z: proposed Farkas certificate, shapes (n, k) and (n, p); NaN rows (or
            None) propose none.
        options: the tolerances (defaults: :class:`RecruitmentOptions`).

    Returns:
        The statuses and the quantities checked (see :class:`Certification`).
    """
    opt = options or RecruitmentOptions()
    n, k = problem.n, problem.k
    F = np.asarray(F, dtype=float)
    lam = np.full((n, k), np.nan) if lam is None else np.asarray(lam, dtype=float)
    kkt_ok, residual, nu = kkt_conditions(problem, F, lam, eta, opt)
    farkas_ok, gap = np.zeros(n, dtype=bool), np.full(n, np.nan)
    if farkas_y is not None:
        # Only rows with a finite y can be proofs (the others' gap is NaN, their ok False).
        farkas_y = np.asarray(farkas_y, dtype=float)
        z = np.zeros((n, problem.p)) if farkas_z is None else np.asarray(farkas_z, dtype=float)
        rows = np.flatnonzero(row_all(np.isfinite(farkas_y)))
        if rows.size:
            sub = problem.take(rows)
            farkas_ok[rows], gap[rows] = farkas_conditions(
                sub, F[rows], farkas_y[rows], z[rows], opt
            )
        farkas_ok &= ~kkt_ok
    code = np.full(n, 2, dtype=np.int8)
    code[farkas_ok] = 1
    code[kkt_ok] = 0
    return Certification(
        status=_STATUS_VALUES[code],
        kkt_ok=kkt_ok,
        farkas_ok=farkas_ok,
        residual=residual,
        nu=nu,
        farkas_gap=gap,
    )
