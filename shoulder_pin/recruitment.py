"""Muscle recruitment (Eq. 7-17): weighted pseudo-inverse, then a QP in the null space (PIQP).

For every frame: find F (n_muscles) minimizing F^T E F subject to A F = b and F_min <= F <= F_max,
where (A, b) is either (W, Q) in the paper's Euler form or (B, M) in the singularity-free body form
(the two are the same constraint wherever P is invertible).

Step 1 (Eq. 8-10): F0 = W+ b with the weighted pseudo-inverse W+ = E^-1 A^T (A E^-1 A^T)^-1,
computed rank-revealingly from the SVD of A E^-1/2, so it stays defined where A loses rank (the
Euler form at theta = 0). Where F0 is within the bounds it is the optimum and no QP is solved.

Step 2 (Eq. 11-17): F = F0 + N mu, with N an E-orthonormal basis of the null space of A
(N^T E N = I). Then h = F0^T E N = 0 exactly (F0 is E-orthogonal to the null space) and the QP of
Eq. 12 is min 1/2 mu^T mu subject to F_min - F0 <= N mu <= F_max - F0, solved with PIQP (rows
scaled by F_max).

Every QP answer is then polished and verified: a semismooth Newton iteration on the dual of the
direct problem, started from the active set PIQP found, returns F(lambda) =
clip(E^-1 A^T lambda / 2, F_min, F_max), which satisfies stationarity, complementarity and the
bounds by construction; the frame is ``solved`` only when its moment residual |A F - b| is below
the tolerance (all KKT conditions then hold). A frame with no bounded solution is ``infeasible``:
its F is the best effort (least moment violation within the bounds, found by bounded least squares,
and among those the least cost), with the residual reported. Nothing is called solved that was not
verified.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import piqp
from scipy.optimize import lsq_linear

logger = logging.getLogger(__name__)

SOLVED = "solved"
INFEASIBLE = "infeasible"
FAILED = "failed"
STATUSES: tuple[str, ...] = (SOLVED, INFEASIBLE, FAILED)
"""Per-frame status: verified optimum; no bounded solution (best effort); not verified."""

METHODS: tuple[str, ...] = ("pseudo-inverse", "qp", "best-effort", "none")
"""How a frame's F was obtained: F0 within bounds; null-space QP (PIQP + polish); infeasible."""

_PIQP_STATUS_NAMES = {
    getattr(piqp, name): name
    for name in dir(piqp)
    if name.startswith("PIQP_") and isinstance(getattr(piqp, name), piqp.Status)
}


@dataclasses.dataclass(frozen=True)
class RecruitmentOptions:
    """Tolerances and solver settings.

    Attributes:
        residual_tol_Nm: a frame is solved when |A F - b|_inf <= this (+ rel * |b|) [N m].
        residual_tol_rel: relative part of that tolerance [-].
        bound_tol_N: F0 counts as within the bounds up to this margin (then clipped) [N].
        rank_rtol: singular values of A E^-1/2 below rank_rtol * the largest count as zero [-].
        newton_max_iter: iterations of the dual polish.
        piqp_max_iter: PIQP's iteration limit.
    """

    residual_tol_Nm: float = 1e-9
    residual_tol_rel: float = 1e-10
    bound_tol_N: float = 1e-9
    rank_rtol: float = 1e-10
    newton_max_iter: int = 60
    piqp_max_iter: int = 250


@dataclasses.dataclass(frozen=True, eq=False)
class Recruitment:
    """Muscle forces over frames, with an honest status per frame.

    Attributes:
        F: muscle forces, shape (n, n_muscles) [N].
        status: per frame, one of :data:`STATUSES`, shape (n,).
        method: per frame, one of :data:`METHODS`, shape (n,).
        residual: A F - b per frame, shape (n, 3) [N m] (nonzero only where infeasible).
        multipliers: lambda of A F = b (dual of the direct QP), shape (n, 3); NaN where infeasible.
        F0: the pseudo-inverse solution of step 1, shape (n, n_muscles) [N].
        null_space: N per frame, shape (n, n_muscles, n_muscles): columns rank.. span the null
            space of A with N^T E N = I; the first ``rank`` columns are zero.
        rank: rank of A per frame, shape (n,).
        h: h = F0^T E N of Eq. 14 per frame (zero up to rounding), shape (n, n_muscles).
        piqp_status: PIQP's status name per frame ("" where no QP was solved), shape (n,).
        piqp_max_abs_diff_N: |F_piqp - F| per frame (the polish's correction; 0 where no QP), (n,).
    """

    F: np.ndarray
    status: np.ndarray
    method: np.ndarray
    residual: np.ndarray
    multipliers: np.ndarray
    F0: np.ndarray
    null_space: np.ndarray
    rank: np.ndarray
    h: np.ndarray
    piqp_status: np.ndarray
    piqp_max_abs_diff_N: np.ndarray

    @property
    def n_infeasible(self) -> int:
        """Number of infeasible frames."""
        return int(np.sum(self.status == INFEASIBLE))

    @property
    def n_qp(self) -> int:
        """Number of frames where the null-space QP was solved."""
        return int(np.sum(self.piqp_status != ""))

    @property
    def residual_norm_Nm(self) -> np.ndarray:
        """|A F - b| per frame, shape (n,) [N m]."""
        return np.linalg.norm(self.residual, axis=-1)


def weighted_pseudo_inverse(
    A: np.ndarray, e: np.ndarray, rank_rtol: float = 1e-10
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The weighted pseudo-inverse of Eq. 9 and an E-orthonormal null-space basis, rank-revealing.

    Args:
        A: constraint matrices, shape (n, 3, m).
        e: diagonal of E, shape (m,).
        rank_rtol: relative threshold on the singular values of A E^-1/2.

    Returns:
        A_plus, shape (n, m, 3): equal to E^-1 A^T (A E^-1 A^T)^-1 where A has full row rank.
        N, shape (n, m, m): columns r..m-1 span the null space of A with N^T E N = I (the first
            r columns are zero); r = rank.
        rank, shape (n,).
    """
    s_inv = 1.0 / np.sqrt(e)  # E^-1/2
    At = A * s_inv  # A E^-1/2, (n, 3, m)
    U, S, Vt = np.linalg.svd(At, full_matrices=True)  # Vt: (n, m, m)
    keep = S > rank_rtol * S[:, :1]
    rank = keep.sum(axis=1)
    S_inv = np.where(keep, 1.0 / np.where(keep, S, 1.0), 0.0)
    # pinv(At) = V S^+ U^T
    At_plus = np.einsum("nki,nk,njk->nij", Vt[:, : S.shape[1]], S_inv, U)
    A_plus = s_inv[None, :, None] * At_plus
    m = A.shape[2]
    idx = np.arange(m)
    in_null = idx[None, :] >= rank[:, None]  # rows of Vt beyond the rank
    N = s_inv[None, :, None] * np.swapaxes(Vt * in_null[:, :, None], 1, 2)
    return A_plus, N, rank


class NullSpaceQP:
    """PIQP dense solver for min 1/2 mu^T mu s.t. lo <= G mu <= hi, one object reused."""

    def __init__(self, n_var: int, n_con: int, max_iter: int = 250) -> None:
        self.n_var, self.n_con = n_var, n_con
        self.solver = piqp.DenseSolver()
        self.solver.settings.verbose = False
        self.solver.settings.max_iter = max_iter
        self._ready = False
        self._P = np.asfortranarray(np.eye(n_var))
        self._c = np.zeros(n_var)

    def solve(self, G: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, str]:
        """Solve for one frame. Returns (mu, PIQP status name)."""
        G = np.asfortranarray(G)
        if not self._ready:
            self.solver.setup(self._P, self._c, None, None, G, lo, hi, None, None)
            self._ready = True
        else:
            self.solver.update(None, None, None, None, G, lo, hi, None, None)
        status = self.solver.solve()
        return np.array(self.solver.result.x), _PIQP_STATUS_NAMES.get(status, str(status))


def _dual_value(A, b, e, lam, F):
    u = np.einsum("nim,ni->nm", A, lam)
    return np.sum(e * F * F - u * F, axis=1) + np.sum(lam * b, axis=1)


def _primal_of_dual(A, e, lo, hi, lam):
    u = np.einsum("nim,ni->nm", A, lam) / (2.0 * e)
    return np.clip(u, lo, hi), u


def dual_newton(
    A: np.ndarray,
    b: np.ndarray,
    e: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    lam0: np.ndarray,
    tol: np.ndarray,
    max_iter: int = 60,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Maximize the dual of min F^T E F s.t. A F = b, lo <= F <= hi, for many frames at once.

    A semismooth Newton method with a backtracking line search on the concave, piecewise-quadratic
    dual phi(lambda); F(lambda) = clip(A^T lambda / 2e, lo, hi) minimizes the Lagrangian over the
    box, so every iterate satisfies stationarity, complementarity and the bounds, and a frame whose
    residual |A F - b|_inf <= tol is an exact (KKT-verified) optimum.

    Args:
        A: (n, 3, m); b: (n, 3); e: (m,); lo, hi: (m,); lam0: starting multipliers (n, 3);
        tol: per-frame residual tolerance, shape (n,).
        max_iter: iteration limit.

    Returns:
        F (n, m), lambda (n, 3), converged (n,) bool.
    """
    lam = lam0.copy()
    F, u = _primal_of_dual(A, e, lo, hi, lam)
    g = np.einsum("nim,nm->ni", A, F) - b
    conv = np.max(np.abs(g), axis=1) <= tol
    for _ in range(max_iter):
        todo = ~conv
        if not todo.any():
            break
        At, bt, lt, Ft, ut, gt = A[todo], b[todo], lam[todo], F[todo], u[todo], g[todo]
        free = (ut >= lo) & (ut <= hi)
        H = np.einsum("nim,nm,njm->nij", At, free / (2.0 * e), At)
        delta = -np.einsum("nij,nj->ni", np.linalg.pinv(H, rcond=1e-12, hermitian=True), gt)
        slope = -np.sum(gt * delta, axis=1)  # directional derivative of phi (grad phi = -g)
        weak = slope <= 1e-14 * (1.0 + np.sum(gt * gt, axis=1))
        if weak.any():  # no Newton ascent (all clipped): steepest ascent, scaled to A's size
            scale = 1.0 / (np.einsum("nim,nim->n", At, At)[weak] / (2.0 * e.min()) + 1e-300)
            delta[weak] = -gt[weak] * scale[:, None]
            slope[weak] = np.sum(gt[weak] ** 2, axis=1) * scale
        phi0 = _dual_value(At, bt, e, lt, Ft)
        step = np.ones(len(lt))
        accepted = np.zeros(len(lt), dtype=bool)
        new_lam = lt.copy()
        for _ in range(40):
            trial = lt + step[:, None] * delta
            Ftr, _ = _primal_of_dual(At, e, lo, hi, trial)
            ok = _dual_value(At, bt, e, trial, Ftr) >= phi0 + 1e-4 * step * slope - 1e-15 * np.abs(
                phi0
            )
            newly = ok & ~accepted
            new_lam[newly] = trial[newly]
            accepted |= ok
            if accepted.all():
                break
            step = np.where(accepted, step, step * 0.5)
        lam[todo] = new_lam
        F[todo], u[todo] = _primal_of_dual(At, e, lo, hi, new_lam)
        g[todo] = np.einsum("nim,nm->ni", At, F[todo]) - bt
        conv = np.max(np.abs(g), axis=1) <= tol
    return F, lam, conv


def _multipliers_from_primal(A, e, lo, hi, F, bound_tol):
    """Least-squares lambda from stationarity on the free variables: 2 e F_f = A_f^T lambda."""
    free = (F > lo + bound_tol) & (F < hi - bound_tol)
    lam = np.zeros((A.shape[0], A.shape[1]))
    for k in range(A.shape[0]):
        cols = free[k]
        if cols.any():
            lam[k] = np.linalg.lstsq(A[k][:, cols].T, 2.0 * e[cols] * F[k, cols], rcond=None)[0]
    return lam


def recruit(
    A: np.ndarray,
    b: np.ndarray,
    e: np.ndarray,
    f_min: np.ndarray,
    f_max: np.ndarray,
    options: RecruitmentOptions | None = None,
) -> Recruitment:
    """Solve the recruitment problem on every frame (two-step method of Eq. 7-17).

    Args:
        A: constraint matrices W (Euler form) or B (body form), shape (n, 3, m) [m].
        b: Q or M, shape (n, 3) [N m].
        e: diagonal of the cost weight E, shape (m,).
        f_min, f_max: force bounds, shape (m,) [N].
        options: tolerances and solver settings.

    Returns:
        The forces and per-frame status (see :class:`Recruitment`).
    """
    opt = options or RecruitmentOptions()
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float)
    n, _, m = A.shape
    e = np.asarray(e, dtype=float)
    lo = np.asarray(f_min, dtype=float)
    hi = np.asarray(f_max, dtype=float)
    tol = opt.residual_tol_Nm + opt.residual_tol_rel * np.max(np.abs(b), axis=1)

    A_plus, N_full, rank = weighted_pseudo_inverse(A, e, opt.rank_rtol)
    F0 = np.einsum("nij,nj->ni", A_plus, b)
    res0 = np.einsum("nim,nm->ni", A, F0) - b
    consistent = np.max(np.abs(res0), axis=1) <= tol
    inside = np.all((F0 >= lo - opt.bound_tol_N) & (F0 <= hi + opt.bound_tol_N), axis=1)
    h = np.einsum("nm,m,nmk->nk", F0, e, N_full)  # Eq. 14: zero up to rounding

    F = np.clip(F0, lo, hi)
    status = np.full(n, FAILED, dtype=object)
    method = np.full(n, "none", dtype=object)
    lam = np.full((n, A.shape[1]), np.nan)
    piqp_status = np.full(n, "", dtype=object)
    piqp_diff = np.zeros(n)

    done = consistent & inside
    status[done] = SOLVED
    method[done] = "pseudo-inverse"
    if done.any():
        lam[done] = _multipliers_from_primal(A[done], e, lo, hi, F[done], opt.bound_tol_N)

    qp_frames = np.flatnonzero(consistent & ~inside)
    if qp_frames.size:
        F_qp = np.empty((qp_frames.size, m))
        solvers: dict[int, NullSpaceQP] = {}
        for j, k in enumerate(qp_frames):
            r = int(rank[k])
            Nk = N_full[k][:, r:]
            qp = solvers.setdefault(m - r, NullSpaceQP(m - r, m, opt.piqp_max_iter))
            mu, name = qp.solve(Nk / hi[:, None], (lo - F0[k]) / hi, (hi - F0[k]) / hi)
            piqp_status[k] = name
            F_qp[j] = np.clip(F0[k] + Nk @ mu, lo, hi)
        lam0 = _multipliers_from_primal(A[qp_frames], e, lo, hi, F_qp, 1e-6 * hi)
        F_pol, lam_pol, conv = dual_newton(
            A[qp_frames], b[qp_frames], e, lo, hi, lam0, tol[qp_frames], opt.newton_max_iter
        )
        ok = qp_frames[conv]
        F[ok] = F_pol[conv]
        lam[ok] = lam_pol[conv]
        status[ok] = SOLVED
        method[ok] = "qp"
        piqp_diff[qp_frames] = np.max(np.abs(F_qp - F_pol), axis=1)
        not_ok = qp_frames[~conv]
        F[not_ok] = F_qp[~conv]
        if not_ok.size:
            logger.debug("%d QP frame(s) did not verify; checking feasibility", not_ok.size)

    # Frames not yet solved: decide feasibility exactly with bounded least squares.
    for k in np.flatnonzero(status != SOLVED):
        fit = lsq_linear(A[k], b[k], bounds=(lo, hi), method="bvls", tol=1e-14, lsmr_tol=None)
        b_star = A[k] @ fit.x
        gap = np.max(np.abs(b_star - b[k]))
        target = b[k] if gap <= tol[k] else b_star
        F_k, lam_k, conv_k = dual_newton(
            A[k : k + 1],
            target[None],
            e,
            lo,
            hi,
            np.zeros((1, A.shape[1])),
            np.array([max(tol[k], 1e-9 * (1.0 + np.abs(target).max()))]),
            max_iter=200,
        )
        if gap <= tol[k]:
            F[k] = F_k[0] if conv_k[0] else fit.x
            status[k] = SOLVED if conv_k[0] else FAILED
            method[k] = "qp" if conv_k[0] else "none"
            lam[k] = lam_k[0] if conv_k[0] else np.nan
        else:
            F[k] = F_k[0] if conv_k[0] else fit.x
            status[k] = INFEASIBLE
            method[k] = "best-effort"
    residual = np.einsum("nim,nm->ni", A, F) - b
    return Recruitment(
        F=F,
        status=status.astype(str),
        method=method.astype(str),
        residual=residual,
        multipliers=lam,
        F0=F0,
        null_space=N_full,
        rank=rank,
        h=h,
        piqp_status=piqp_status.astype(str),
        piqp_max_abs_diff_N=piqp_diff,
    )
