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
its F is the best effort (least moment violation within the bounds, and among those the least
cost), with the residual reported. Nothing is called solved that was not verified.

Cost (vectorized over frames, except PIQP): the pseudo-inverse, the polish and the feasibility
check run on all frames at once; PIQP is called only on frames whose F0 violates a bound, in one
lean loop that reuses one solver object. The least-violation problem is solved exactly by
enumerating the candidate active sets of the bounded least squares (at most two free forces; six
muscles) and keeping the best candidate only if it passes the KKT check; a frame no candidate
verifies falls back to SciPy's BVLS. ``solver="active-set"`` (:data:`SOLVERS`) first tries the
dual Newton method on its own, from the pseudo-inverse multipliers, and calls PIQP only on frames
it does not verify: same optimum, same verification, fewer PIQP calls.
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

METHODS: tuple[str, ...] = (
    "pseudo-inverse",
    "qp",
    "best-effort",
    "none",
    "active-set",
    "exhaustive",
)
"""How a frame's F was obtained: F0 within bounds; null-space QP (PIQP + polish); infeasible;
not verified; dual Newton alone (``solver="active-set"``), verified like the polish; exhaustive
face search with an LP certificate of the KKT conditions (degenerate frames; see
:func:`exhaustive_qp`)."""

SOLVERS: tuple[str, ...] = ("piqp", "active-set")
"""``piqp`` (default): PIQP on every frame whose F0 violates a bound, then the exact polish.
``active-set``: the vectorized dual Newton method first; PIQP only where it does not verify."""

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
        solver: one of :data:`SOLVERS`.
    """

    residual_tol_Nm: float = 1e-9
    residual_tol_rel: float = 1e-10
    bound_tol_N: float = 1e-9
    rank_rtol: float = 1e-10
    newton_max_iter: int = 60
    piqp_max_iter: int = 250
    solver: str = "piqp"

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise ValueError(f"solver {self.solver!r}: must be one of {', '.join(SOLVERS)}")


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

    def solve_many(
        self, G_t: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> tuple[np.ndarray, list[str]]:
        """Solve one problem per row, in a lean loop (no per-frame copies or conversions).

        Args:
            G_t: the transposed constraint matrices, shape (k, n_var, n_con), C-contiguous (so
                that ``G_t[j].T`` is the Fortran-ordered G that PIQP takes without a copy).
            lo, hi: bounds of G mu, shape (k, n_con).

        Returns:
            mu, shape (k, n_var), and PIQP's status name per row.
        """
        G_t = np.ascontiguousarray(G_t, dtype=float)
        lo = np.ascontiguousarray(lo, dtype=float)
        hi = np.ascontiguousarray(hi, dtype=float)
        k = G_t.shape[0]
        mu = np.empty((k, self.n_var))
        names: list[str] = []
        if k == 0:
            return mu, names
        solver = self.solver
        if not self._ready:
            solver.setup(self._P, self._c, None, None, G_t[0].T, lo[0], hi[0], None, None)
            self._ready = True
            start = 0
        else:
            start = None
        update, solve, status_names = solver.update, solver.solve, _PIQP_STATUS_NAMES
        for j in range(k):
            if j != start:
                update(None, None, None, None, G_t[j].T, lo[j], hi[j], None, None)
            status = solve()
            mu[j] = solver.result.x
            names.append(status_names.get(status, str(status)))
        return mu, names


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
    """Least-squares lambda from stationarity on the free variables: 2 e F_f = A_f^T lambda.

    Vectorized: the minimum-norm solution pinv(A_f^T) (2 e F_f) of every frame at once (the
    columns of bound variables zeroed, which changes no nonzero singular value).
    """
    free = (F > lo + bound_tol) & (F < hi - bound_tol)
    X = np.swapaxes(A * free[:, None, :], 1, 2)  # (n, m, 3): A_f^T with zero rows
    y = np.where(free, 2.0 * e * F, 0.0)
    rcond = np.finfo(float).eps * max(A.shape[1], A.shape[2])
    return np.einsum("nij,nj->ni", np.linalg.pinv(X, rcond=rcond), y)


def _active_set_patterns(m: int, max_free: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Candidate active sets of the bounded least squares, grouped by their number of free forces.

    Returns:
        Per group s = 0..max_free: free indices, shape (P, s), and at-upper-bound flags of the
        other forces, shape (P, m) (False: at the lower bound, or free).
    """
    import itertools

    groups = []
    for s_free in range(max_free + 1):
        free_sets, upper = [], []
        for free in itertools.combinations(range(m), s_free):
            fixed = [k for k in range(m) if k not in free]
            for bits in itertools.product((False, True), repeat=len(fixed)):
                flags = np.zeros(m, dtype=bool)
                flags[fixed] = bits
                free_sets.append(free)
                upper.append(flags)
        groups.append(
            (np.array(free_sets, dtype=int).reshape(len(free_sets), s_free), np.array(upper))
        )
    return groups


def _facet_candidates(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The best bounded candidate on the facets of the reachable moments (fast path).

    A facet is spanned by two force columns a_i, a_j; its outward normal is s (a_i x a_j), and
    every other force sits at the bound that the sign of a_k . s picks (the KKT condition for a
    residual along s). Only 2 * C(m, 2) candidates, each a 2 x 2 solve. Returns F, shape (n, m)
    (NaN where no candidate is bounded).
    """
    n, _, m = A.shape
    pairs = np.array([(i, j) for i in range(m) for j in range(i + 1, m)])
    ai, aj = A[:, :, pairs[:, 0]], A[:, :, pairs[:, 1]]  # (n, 3, P)
    normal = np.cross(ai, aj, axis=1)  # (n, 3, P)
    best_obj = np.full(n, np.inf)
    best_F = np.full((n, m), np.nan)
    span = hi - lo
    cols = np.arange(len(pairs))
    for sign in (1.0, -1.0):
        proj = np.einsum("nim,nip->npm", A, sign * normal)  # a_k . s, (n, P, m)
        F = np.where(proj > 0.0, hi, lo)
        F[:, cols, pairs[:, 0]] = 0.0
        F[:, cols, pairs[:, 1]] = 0.0
        c = b[:, None, :] - np.einsum("nim,npm->npi", A, F)
        vi, vj = np.swapaxes(ai, 1, 2), np.swapaxes(aj, 1, 2)  # (n, P, 3)
        g11 = np.sum(vi * vi, -1)
        g12 = np.sum(vi * vj, -1)
        g22 = np.sum(vj * vj, -1)
        r1, r2 = np.sum(vi * c, -1), np.sum(vj * c, -1)
        xi, xj, ok = _solve_gram_2x2(g11, g12, g22, r1, r2)
        li, hi_i, lj, hj = lo[pairs[:, 0]], hi[pairs[:, 0]], lo[pairs[:, 1]], hi[pairs[:, 1]]
        ti, tj = 1e-9 * span[pairs[:, 0]], 1e-9 * span[pairs[:, 1]]
        ok &= (xi >= li - ti) & (xi <= hi_i + ti) & (xj >= lj - tj) & (xj <= hj + tj)
        F[:, cols, pairs[:, 0]] = np.clip(xi, li, hi_i)
        F[:, cols, pairs[:, 1]] = np.clip(xj, lj, hj)
        r = np.einsum("nim,npm->npi", A, F) - b[:, None, :]
        obj = np.where(ok, np.einsum("npi,npi->np", r, r), np.inf)
        k = np.argmin(obj, axis=1)
        o = obj[np.arange(n), k]
        better = o < best_obj
        best_obj = np.where(better, o, best_obj)
        best_F[better] = F[better, k[better]]
    return best_F


def _solve_gram_2x2(
    g11: np.ndarray, g12: np.ndarray, g22: np.ndarray, r1: np.ndarray, r2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve [[g11, g12], [g12, g22]] x = r (a 2x2 Gram system) elementwise.

    Returns:
        x1, x2 and ok, where ok is False for (nearly) singular systems (x is then meaningless).
    """
    det = g11 * g22 - g12 * g12
    ok = det > 1e-12 * g11 * g22
    inv = 1.0 / np.where(ok, det, 1.0)
    return (g22 * r1 - g12 * r2) * inv, (g11 * r2 - g12 * r1) * inv, ok


def _enumerated_candidates(
    A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray, chunk: int = 256
) -> np.ndarray:
    """The best bounded candidate over every active set with at most two free forces (n, m)."""
    n, d, m = A.shape
    groups = _active_set_patterns(m, min(2, d - 1))
    best_F = np.full((n, m), np.nan)
    span = hi - lo
    for c0 in range(0, n, chunk):
        Ac, bc = A[c0 : c0 + chunk], b[c0 : c0 + chunk]
        nc = Ac.shape[0]
        best_obj = np.full(nc, np.inf)
        out = np.full((nc, m), np.nan)
        for free, upper in groups:
            s_free = free.shape[1]
            is_free = np.zeros(upper.shape, dtype=bool)
            if s_free:
                np.put_along_axis(is_free, free, True, axis=1)
            F_fix = np.where(upper, hi, np.where(is_free, 0.0, lo))  # (P, m)
            c = bc[:, None, :] - np.swapaxes(Ac @ F_fix.T, 1, 2)  # (n, P, 3)
            F = np.broadcast_to(F_fix, (nc, *F_fix.shape)).copy()
            ok = np.ones(c.shape[:2], dtype=bool)
            if s_free:
                cols = np.moveaxis(Ac[:, :, free], 1, -1)  # (n, P, s, 3)
                G = np.einsum("npsi,npti->npst", cols, cols)
                rhs = np.einsum("npsi,npi->nps", cols, c)
                if s_free == 1:
                    g11 = G[..., 0, 0]
                    ok = g11 > 0.0
                    x = (rhs[..., 0] / np.where(ok, g11, 1.0))[..., None]
                else:
                    x1, x2, ok = _solve_gram_2x2(
                        G[..., 0, 0], G[..., 0, 1], G[..., 1, 1], rhs[..., 0], rhs[..., 1]
                    )
                    x = np.stack([x1, x2], -1)
                lo_s, hi_s, tb = lo[free], hi[free], 1e-9 * span[free]
                ok &= np.all((x >= lo_s - tb) & (x <= hi_s + tb), axis=-1)
                np.put_along_axis(F, np.broadcast_to(free, x.shape), np.clip(x, lo_s, hi_s), axis=2)
            r = np.einsum("nim,npm->npi", Ac, F) - bc[:, None, :]
            obj = np.where(ok, np.einsum("npi,npi->np", r, r), np.inf)
            k = np.argmin(obj, axis=1)
            o = obj[np.arange(nc), k]
            better = o < best_obj
            best_obj = np.where(better, o, best_obj)
            out[better] = F[better, k[better]]
        best_F[c0 : c0 + chunk] = out
    return best_F


def _least_squares_kkt(
    A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray, F: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """KKT check of min |A F - b|^2 over the box, and whether that minimizer is the only one.

    With g = A^T (b - A F): g <= 0 where F is at its lower bound, >= 0 at its upper bound, 0 where
    free. The point is the only bounded one with moment A F when every bound force is strictly
    signed (it cannot move) and the free columns are independent (the free forces cannot move).
    """
    finite = np.all(np.isfinite(F), axis=1)
    F = np.where(finite[:, None], F, lo)
    r = b - np.einsum("nim,nm->ni", A, F)
    g = np.einsum("nim,ni->nm", A, r)
    a_max = np.abs(A).max(axis=(1, 2))
    scale = a_max * np.linalg.norm(r, axis=1)
    tb = 1e-9 * (hi - lo)
    at_lo = F <= lo + tb
    at_hi = F >= hi - tb
    kt = 1e-9 * scale[:, None]
    kkt = np.where(at_lo, g <= kt, np.where(at_hi, g >= -kt, np.abs(g) <= kt))
    verified = np.all(kkt, axis=1) & finite
    free = ~(at_lo | at_hi)
    strict = np.all(free | (np.abs(g) > 1e-6 * scale[:, None]), axis=1)
    sv = np.linalg.svd(A * free[:, None, :], compute_uv=False)
    rank_ok = np.sum(sv > 1e-8 * a_max[:, None], axis=1) == free.sum(axis=1)
    return verified, verified & strict & rank_ok


def least_violation(
    A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimize |A F - b|^2 s.t. lo <= F <= hi, exactly, for many frames at once (vectorized BVLS).

    Candidate active sets are solved in closed form (the others at a bound) and the best bounded
    candidate is kept only where it passes the KKT conditions of this convex problem, which
    certify the global minimum. First the facets of the reachable moments (where the closest
    moment lies when b is out of reach, in the generic case), then, for frames not verified,
    every active set with at most two free forces (faces, edges and vertices). Frames still not
    verified (e.g. feasible, or degenerate) are reported so that the caller can use a general
    solver.

    Args:
        A: (n, 3, m); b: (n, 3); lo, hi: (m,).

    Returns:
        F (n, m): the minimizer where verified; unique (n,) bool: that minimizer is the only
        bounded force with its moment (so it is also the least-cost one); verified (n,) bool.
    """
    F = _facet_candidates(A, b, lo, hi)
    verified, unique = _least_squares_kkt(A, b, lo, hi, F)
    todo = np.flatnonzero(~verified)
    if todo.size:
        F[todo] = _enumerated_candidates(A[todo], b[todo], lo, hi)
        verified[todo], unique[todo] = _least_squares_kkt(A[todo], b[todo], lo, hi, F[todo])
    F = np.where(np.isfinite(F), F, np.clip(0.0, lo, hi))
    return F, unique, verified


def _bvls(A_k, b_k, lo, hi):
    return lsq_linear(A_k, b_k, bounds=(lo, hi), method="bvls", tol=1e-14, lsmr_tol=None).x


def _piqp_null_space(A, F0, N_full, rank, lo, hi, max_iter, solvers):
    """PIQP on the null-space QP of every given frame; returns F (clipped) and status names."""
    n, m = F0.shape
    F_qp = np.empty((n, m))
    names = np.empty(n, dtype=object)
    for r in np.unique(rank):
        rows = np.flatnonzero(rank == r)
        r = int(r)
        N = N_full[rows][:, :, r:]  # (k, m, m - r)
        G_t = np.swapaxes(N / hi[:, None], 1, 2)  # (k, m - r, m), C order after the copy below
        qp = solvers.get(m - r)
        if qp is None:
            qp = solvers[m - r] = NullSpaceQP(m - r, m, max_iter)
        mu, st = qp.solve_many(G_t, (lo - F0[rows]) / hi, (hi - F0[rows]) / hi)
        F_qp[rows] = np.clip(F0[rows] + np.einsum("nij,nj->ni", N, mu), lo, hi)
        names[rows] = st
    return F_qp, names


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
        options: tolerances and solver settings (``options.solver``: see :data:`SOLVERS`).

    Returns:
        The forces and per-frame status (see :class:`Recruitment`).

    Note:
        Pass well-conditioned constraints. The Euler form W = P B within about 1e-6 rad of the
        gimbal lock has cond(W) > 1e6: there the polish may not verify (status ``failed``, never
        ``solved`` unverified), and at the lock itself W F = Q has lost an equation, so its
        optimum is a different problem's. :func:`shoulder_pin.pipeline.analyze` therefore uses
        the body form B F = M near the lock (``EULER_SINGULAR_TOL``).
    """
    opt = options or RecruitmentOptions()
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float)
    n = A.shape[0]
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
    if qp_frames.size and opt.solver == "active-set":
        # The dual Newton method alone, from the multipliers of F0 (F0 = E^-1 A^T lambda / 2).
        Aq = A[qp_frames]
        lam0 = _multipliers_from_primal(Aq, e, lo, hi, F0[qp_frames], -np.inf)
        F_as, lam_as, conv = dual_newton(
            Aq, b[qp_frames], e, lo, hi, lam0, tol[qp_frames], opt.newton_max_iter
        )
        ok = qp_frames[conv]
        F[ok] = F_as[conv]
        lam[ok] = lam_as[conv]
        status[ok] = SOLVED
        method[ok] = "active-set"
        qp_frames = qp_frames[~conv]
    if qp_frames.size:
        F_qp, names = _piqp_null_space(
            A, F0[qp_frames], N_full[qp_frames], rank[qp_frames], lo, hi, opt.piqp_max_iter, {}
        )
        piqp_status[qp_frames] = names
        # PIQP's infeasibility claims are not trusted: those frames go to the exact check below.
        claimed = np.isin(names.astype(str), ("PIQP_PRIMAL_INFEASIBLE", "PIQP_DUAL_INFEASIBLE"))
        pol = ~claimed
        F[qp_frames] = F_qp
        if pol.any():
            rows = qp_frames[pol]
            lam0 = _multipliers_from_primal(A[rows], e, lo, hi, F_qp[pol], 1e-6 * hi)
            F_pol, lam_pol, conv = dual_newton(
                A[rows], b[rows], e, lo, hi, lam0, tol[rows], opt.newton_max_iter
            )
            ok = rows[conv]
            F[ok] = F_pol[conv]
            lam[ok] = lam_pol[conv]
            status[ok] = SOLVED
            method[ok] = "qp"
            piqp_diff[rows] = np.max(np.abs(F_qp[pol] - F_pol), axis=1)
            if (~conv).any():
                logger.debug("%d QP frame(s) did not verify; checking feasibility", (~conv).sum())

    # Frames not yet solved: decide feasibility exactly (least moment violation within the box).
    rest = np.flatnonzero(status != SOLVED)
    if rest.size:
        _resolve_unsolved(A, b, e, lo, hi, tol, rest, F, lam, status, method)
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


def exhaustive_qp(
    A: np.ndarray, b: np.ndarray, e: np.ndarray, lo: np.ndarray, hi: np.ndarray, tol: np.ndarray
) -> np.ndarray:
    """Min F^T E F s.t. A F = b, lo <= F <= hi by enumerating every face of the box (exact, slow).

    Each force is free, at its lower or at its upper bound (3^m faces); on a face the minimizer
    is the E-weighted minimum-norm solution of the face's equations; the optimum is the cheapest
    feasible face minimizer. Used only for the rare degenerate frames where the dual polish does
    not converge (a feasible set reduced to a vertex, muscles sharing one moment arm).

    Args:
        A: (n, 3, m); b: (n, 3); e, lo, hi: (m,); tol: feasibility tolerance per frame (n,) [N m].

    Returns:
        F, shape (n, m) [N]; NaN rows where no face is feasible.
    """
    n, _, m = A.shape
    s_inv = 1.0 / np.sqrt(e)
    best = np.full(n, np.inf)
    F_best = np.full((n, m), np.nan)
    bound_tol = 1e-9 * (1.0 + np.abs(hi))
    for code in range(3**m):
        state = np.array([(code // 3**i) % 3 for i in range(m)])  # 0 free, 1 lower, 2 upper
        free = state == 0
        fixed = np.where(state == 1, lo, np.where(state == 2, hi, 0.0))
        F = np.broadcast_to(fixed, (n, m)).copy()
        if free.any():
            Af = A[:, :, free] * s_inv[free]
            rhs = b - A @ fixed
            F[:, free] = np.einsum("nij,nj->ni", np.linalg.pinv(Af, rcond=1e-12), rhs) * s_inv[free]
        res = np.max(np.abs(np.einsum("nim,nm->ni", A, F) - b), axis=1)
        ok = (res <= tol) & np.all((F >= lo - bound_tol) & (F <= hi + bound_tol), axis=1)
        cost = np.sum(e * F * F, axis=1)
        better = ok & (cost < best)
        best[better] = cost[better]
        F_best[better] = np.clip(F[better], lo, hi)
    return F_best


def kkt_certificate(
    A: np.ndarray, e: np.ndarray, lo: np.ndarray, hi: np.ndarray, F: np.ndarray
) -> np.ndarray | None:
    """Multipliers lambda proving a feasible F optimal, by a small LP (HiGHS), or None.

    Stationarity 2 E F - A^T lambda = nu with nu = 0 on free forces, nu >= 0 at a lower and
    nu <= 0 at an upper bound, each to 1e-9 of the gradient's size. For linear constraints such
    multipliers exist at every optimum, even where they are not unique or the dual polish does
    not converge.

    Args:
        A: (3, m); e, lo, hi: (m,); F: (m,) a feasible force vector [N].
    """
    from scipy.optimize import linprog

    g = 2.0 * e * F
    tol = 1e-9 * (1.0 + np.abs(g).max())
    bound_tol = 1e-9 * (1.0 + np.abs(hi))
    at_lo = F <= lo + bound_tol
    at_hi = (F >= hi - bound_tol) & ~at_lo
    free = ~at_lo & ~at_hi
    At = A.T  # rows: muscles; (A^T lambda)_i - g_i
    rows = [At[free], -At[free], At[at_lo], -At[at_hi]]
    rhs = [g[free] + tol, -g[free] + tol, g[at_lo] + tol, -g[at_hi] + tol]
    res = linprog(
        np.zeros(A.shape[0]),
        A_ub=np.concatenate(rows),
        b_ub=np.concatenate(rhs),
        bounds=[(None, None)] * A.shape[0],
        method="highs",
    )
    return np.asarray(res.x) if res.status == 0 else None


def _resolve_unsolved(A, b, e, lo, hi, tol, rest, F, lam, status, method):
    """Least violation, feasibility and the least-cost force of the frames ``rest`` (in place).

    b* = A F_ls is the closest reachable moment (F_ls from :func:`least_violation`, or BVLS where
    that is not verified). Where |b* - b| <= tol the frame is feasible: the dual Newton method on
    b (``solved`` when it verifies, else ``failed`` with the BVLS force). Otherwise it is
    ``infeasible``: the least-cost force that produces b* (F_ls itself where that is the only
    one, else the dual Newton method on b*, else F_ls).
    """
    Ar, br = A[rest], b[rest]
    F_ls, unique, verified = least_violation(Ar, br, lo, hi)
    for j in np.flatnonzero(~verified):
        F_ls[j] = _bvls(Ar[j], br[j], lo, hi)
    b_star = np.einsum("nim,nm->ni", Ar, F_ls)
    gap = np.max(np.abs(b_star - br), axis=1)
    feasible = gap <= tol[rest]
    target = np.where(feasible[:, None], br, b_star)
    newton_tol = np.where(
        feasible, tol[rest], np.maximum(tol[rest], 1e-9 * (1.0 + np.abs(target).max(axis=1)))
    )
    need = feasible | ~unique
    F_dn = F_ls.copy()
    lam_dn = np.full((rest.size, A.shape[1]), np.nan)
    conv = ~feasible & unique
    if need.any():
        F_n, lam_n, conv_n = dual_newton(
            Ar[need],
            target[need],
            e,
            lo,
            hi,
            np.zeros((need.sum(), A.shape[1])),
            newton_tol[need],
            max_iter=200,
        )
        F_dn[need] = F_n
        lam_dn[need] = lam_n
        conv[need] = conv_n
    for j in np.flatnonzero(~conv & verified):  # not converged: the BVLS force, as documented
        F_ls[j] = _bvls(Ar[j], br[j], lo, hi)
    F_best = np.where(conv[:, None], F_dn, F_ls)
    F[rest] = F_best
    sol = feasible & conv
    status[rest[sol]] = SOLVED
    method[rest[sol]] = "qp"
    lam[rest[sol]] = lam_dn[sol]
    fail = feasible & ~conv
    if fail.any():  # degenerate faces: exhaustive search, then a KKT certificate by LP
        idx = np.flatnonzero(fail)
        F_ex = exhaustive_qp(Ar[idx], br[idx], e, lo, hi, tol[rest][idx])
        for j, k in enumerate(idx):
            if not np.all(np.isfinite(F_ex[j])):
                continue
            lam_k = kkt_certificate(Ar[k], e, lo, hi, F_ex[j])
            if lam_k is not None:
                F[rest[k]] = F_ex[j]
                lam[rest[k]] = lam_k
                fail[k] = False
                status[rest[k]] = SOLVED
                method[rest[k]] = "exhaustive"
    status[rest[fail]] = FAILED
    method[rest[fail]] = "none"
    status[rest[~feasible]] = INFEASIBLE
    method[rest[~feasible]] = "best-effort"
