"""Batched small linear algebra of the engine, in closed form where the size allows it.

Everything works in the scaled variables x = E^1/2 F, where the cost is |x|^2 and the constraint
matrix is A E^-1/2. The weighted pseudo-inverse of Eq. 9 and the equality-constrained optimum on a
guessed active set are both min-norm solutions of C x = d, x = C^T w with (C C^T) w = d, so they
share :func:`solve_gram`: the 3 x 3 Gram systems by the adjugate formula (no per-frame
factorization); the rare rank-deficient frames (gimbal lock in the Euler form, muscles sharing one
moment arm on the free set) and larger systems (extra inequality rows active) by a batched
eigen-decomposition with a rank-revealing threshold.
"""

from __future__ import annotations

import functools

import numpy as np

FREE, LOWER, UPPER = 0, 1, 2
"""Active-set codes of a force: free, at its lower bound, at its upper bound."""


def row_max(x: np.ndarray) -> np.ndarray:
    """Max over the last axis of x (n, c), 0 where c = 0, column by column.

    NumPy's reductions along a short last axis cost about six times a loop over its columns
    (elementwise on frame vectors); NaN propagates as in ``np.max``.
    """
    if x.shape[1] == 0:
        return np.zeros(x.shape[0])
    out = x[:, 0].copy()
    for j in range(1, x.shape[1]):
        np.maximum(out, x[:, j], out=out)
    return out


def row_all(x: np.ndarray) -> np.ndarray:
    """``np.all(x, axis=1)`` for a boolean x (n, c), column by column (see :func:`row_max`)."""
    out = np.ones(x.shape[0], dtype=bool)
    for j in range(x.shape[1]):
        out &= x[:, j]
    return out


def row_any(x: np.ndarray) -> np.ndarray:
    """``np.any(x, axis=1)`` for a boolean x (n, c), column by column (see :func:`row_max`)."""
    out = np.zeros(x.shape[0], dtype=bool)
    for j in range(x.shape[1]):
        out |= x[:, j]
    return out


def row_sum(x: np.ndarray) -> np.ndarray:
    """Sum over the last axis of x (n, c), column by column (see :func:`row_max`)."""
    out = np.zeros(x.shape[0])
    for j in range(x.shape[1]):
        out += x[:, j]
    return out


def gram(C: np.ndarray) -> np.ndarray:
    """Gram matrices C C^T of a batch C (n, c, m), shape (n, c, c).

    Computed entry by entry on frame-contiguous vectors (about ten times faster than a batched
    ``einsum`` or ``matmul`` for these small sizes).
    """
    n, c, _ = C.shape
    Ct = np.ascontiguousarray(np.moveaxis(C, 0, -1))  # (c, m, n)
    K = np.empty((c, c, n))
    for i in range(c):
        for j in range(i, c):
            K[i, j] = np.einsum("mn,mn->n", Ct[i], Ct[j])
            if j != i:
                K[j, i] = K[i, j]
    return np.moveaxis(K, -1, 0)


def _inv3_sym(K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of symmetric 3 x 3 matrices by the adjugate, and their Hadamard ratio.

    Returns:
        K^-1 (n, 3, 3) (meaningless where the ratio is tiny) and det(K) / prod(diag K) in [0, 1]
        for positive semidefinite K (0: singular).
    """
    a, b, c = K[:, 0, 0], K[:, 0, 1], K[:, 0, 2]
    d, e, f = K[:, 1, 1], K[:, 1, 2], K[:, 2, 2]
    c00 = d * f - e * e
    c01 = c * e - b * f
    c02 = b * e - c * d
    c11 = a * f - c * c
    c12 = b * c - a * e
    c22 = a * d - b * b
    det = a * c00 + b * c01 + c * c02
    diag = a * d * f
    ratio = np.where(diag > 0.0, det / np.where(diag > 0.0, diag, 1.0), 0.0)
    inv_det = 1.0 / np.where(det != 0.0, det, 1.0)
    inv = np.empty_like(K)
    inv[:, 0, 0], inv[:, 0, 1], inv[:, 0, 2] = c00, c01, c02
    inv[:, 1, 0], inv[:, 1, 1], inv[:, 1, 2] = c01, c11, c12
    inv[:, 2, 0], inv[:, 2, 1], inv[:, 2, 2] = c02, c12, c22
    inv *= inv_det[:, None, None]
    return inv, ratio


def _pinv_sym(K: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """Pseudo-inverse and rank of symmetric positive semidefinite matrices (batched eigh)."""
    s, V = np.linalg.eigh(K)
    keep = s > rtol * np.maximum(s[:, -1:], 1e-300)
    s_inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return np.einsum("nij,nj,nkj->nik", V, s_inv, V), keep.sum(axis=1)


def solve_gram(
    K: np.ndarray, d: np.ndarray, rtol: float = 1e-10
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Min-norm w with K w = d for symmetric positive semidefinite K (Gram matrices), batched.

    Args:
        K: shape (n, c, c); d: shape (n, c).
        rtol: eigenvalues below rtol times the largest count as zero.

    Returns:
        w (n, c), the rank of each K (n,), and whether the closed form was used (n,) bool.
    """
    n, c = d.shape
    if c == 3:
        inv, ratio = _inv3_sym(K)
        closed = ratio > 1e3 * rtol
        w = np.einsum("nij,nj->ni", inv, d)
        rank = np.full(n, 3)
        bad = np.flatnonzero(~closed)
        if bad.size:
            pinv, r = _pinv_sym(K[bad], rtol)
            w[bad] = np.einsum("nij,nj->ni", pinv, d[bad])
            rank[bad] = r
        return w, rank, closed
    # c != 3: LU where the Hadamard ratio det K / prod(diag K) shows K well conditioned, the
    # eigendecomposition (pseudo-inverse, rank) only for the others
    diag = np.diagonal(K, axis1=1, axis2=2)
    sign, logdet = np.linalg.slogdet(K)
    with np.errstate(divide="ignore", invalid="ignore"):  # singular: -inf or nan, not "full"
        log_ratio = logdet - np.sum(np.log(np.where(diag > 0.0, diag, 0.0)), axis=1)
    full = (sign > 0) & np.all(diag > 0.0, axis=1) & (log_ratio > np.log(1e3 * rtol))
    w = np.empty((n, c))
    rank = np.full(n, c)
    if full.any():
        w[full] = np.linalg.solve(K[full], d[full][..., None])[..., 0]
    rest = np.flatnonzero(~full)
    if rest.size:
        pinv, rank[rest] = _pinv_sym(K[rest], rtol)
        w[rest] = np.einsum("nij,nj->ni", pinv, d[rest])
    return w, rank, np.zeros(n, dtype=bool)


class Scaled:
    """A problem batch in the scaled variables x = E^1/2 F (views computed once).

    Attributes:
        s: E^-1/2, shape (n, m); A: A E^-1/2, shape (n, k, m); G: G E^-1/2, shape (n, p, m);
        lo, hi: the bounds of x, shape (n, m); b, h: right-hand sides. Each is computed on
        first use (the compiled kernel's runs mostly need none of them).
    """

    def __init__(self, problem) -> None:
        self.problem = problem
        self.b, self.h = problem.b, problem.h

    @functools.cached_property
    def s(self) -> np.ndarray:
        """E^-1/2, shape (n, m)."""
        return 1.0 / np.sqrt(self.problem.E)

    @functools.cached_property
    def A(self) -> np.ndarray:
        """A E^-1/2, shape (n, k, m)."""
        return self.problem.A * self.s[:, None, :]

    @functools.cached_property
    def G(self) -> np.ndarray:
        """G E^-1/2, shape (n, p, m)."""
        return self.problem.G * self.s[:, None, :]

    @functools.cached_property
    def lo(self) -> np.ndarray:
        """Lower bounds of x = E^1/2 F, shape (n, m)."""
        return self.problem.lower / self.s

    @functools.cached_property
    def hi(self) -> np.ndarray:
        """Upper bounds of x, shape (n, m)."""
        return self.problem.upper / self.s

    @property
    def problem(self):
        """The unscaled sub-batch (taken from the parent on first use only)."""
        if self._problem is None:
            self._problem = self._parent.take(self._rows)
        return self._problem

    @problem.setter
    def problem(self, value) -> None:
        self._problem = value

    def take(self, rows: np.ndarray) -> Scaled:
        """The sub-batch of the given frames (its unscaled problem is taken lazily)."""
        out = Scaled.__new__(Scaled)
        out._problem, out._parent, out._rows = None, self.problem, rows
        for name in ("s", "A", "G", "lo", "hi", "b", "h"):
            setattr(out, name, getattr(self, name)[rows])
        return out


def pseudo_inverse_solution(
    sc: Scaled, rtol: float = 1e-10
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """F0 = W+ b of Eq. 8-9, the weighted pseudo-inverse solution, and its multipliers.

    W+ = E^-1 A^T (A E^-1 A^T)^+ (equal to Eq. 9 where A has full row rank; rank-revealing
    elsewhere, so F0 stays defined at the gimbal lock).

    Returns:
        F0 (n, m) [N], lambda (n, k) with 2 E F0 = A^T lambda, and the rank of A (n,).
    """
    w, rank, _ = solve_gram(gram(sc.A), sc.b, rtol)
    x = np.einsum("nkm,nk->nm", sc.A, w)
    return x * sc.s, 2.0 * w, rank


def weighted_pseudo_inverse(
    A: np.ndarray, e: np.ndarray, rank_rtol: float = 1e-10
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The weighted pseudo-inverse of Eq. 9 and an E-orthonormal null-space basis.

    Args:
        A: constraint matrices, shape (n, k, m); e: diagonal of E, shape (m,) or (n, m).
        rank_rtol: relative threshold on the eigenvalues of A E^-1 A^T.

    Returns:
        A_plus (n, m, k): E^-1 A^T (A E^-1 A^T)^+, equal to Eq. 9 where A has full row rank;
        N (n, m, m): columns r..m-1 span the null space of A with N^T E N = I (the first r
        columns are zero); rank r per frame (n,).
    """
    A = np.asarray(A, dtype=float)
    n, k, m = A.shape
    s = np.broadcast_to(1.0 / np.sqrt(np.asarray(e, dtype=float)), (n, m))
    As = A * s[:, None, :]
    K = gram(As)
    eye = np.broadcast_to(np.eye(k), (n, k, k))
    Kinv = np.stack([solve_gram(K, eye[:, :, j], rank_rtol)[0] for j in range(k)], axis=2)
    A_plus = s[:, :, None] * np.einsum("nkm,nkj->nmj", As, Kinv)
    N, rank = null_space_basis(As, rank_rtol)
    return A_plus, N * s[:, :, None], rank


def null_space_basis(As: np.ndarray, rtol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal null-space bases of the scaled A E^-1/2, shape (n, k, m), batched.

    Full-rank frames: k Householder reflections of A^T (batched, no factorization per frame);
    rank-deficient frames (rare): an SVD of those frames only.

    Returns:
        Q (n, m, m): columns r..m-1 are an orthonormal basis of the null space, the first r
        columns zero; and the rank r (n,).
    """
    n, k, m = As.shape
    K = gram(As)
    _, rank, closed = solve_gram(K, np.zeros((n, k)), rtol)
    full = closed if k == 3 else rank == k
    Q = np.zeros((n, m, m))
    idx = np.flatnonzero(full)
    if idx.size:
        R = np.swapaxes(As[idx], 1, 2).copy()  # (q, m, k)
        H = np.broadcast_to(np.eye(m), (idx.size, m, m)).copy()
        for j in range(k):
            x = R[:, j:, j]
            norm = np.linalg.norm(x, axis=1)
            alpha = -np.where(x[:, 0] >= 0.0, 1.0, -1.0) * norm
            v = x.copy()
            v[:, 0] -= alpha
            v /= np.linalg.norm(v, axis=1, keepdims=True) + 1e-300
            R[:, j:, :] -= 2.0 * v[:, :, None] * np.einsum("qi,qij->qj", v, R[:, j:, :])[:, None]
            H[:, :, j:] -= 2.0 * np.einsum("qij,qj->qi", H[:, :, j:], v)[:, :, None] * v[:, None]
        Q[idx, :, k:] = H[:, :, k:]
    for j in np.flatnonzero(~full):
        _, S, Vt = np.linalg.svd(As[j], full_matrices=True)
        r = int(np.sum(S > np.sqrt(rtol) * max(S[0], 1e-300)))
        rank[j] = r
        Q[j, :, r:] = Vt[r:].T
    rank[idx] = k
    return Q, rank


def face_solution(
    sc: Scaled,
    state: np.ndarray,
    active_rows: np.ndarray | None,
    rtol: float = 1e-10,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The optimum on a guessed face: forces of code LOWER/UPPER fixed, the rest free.

    Solves min |x|^2 s.t. A x = b, x_i = bound_i on the fixed forces, G_j x = h_j on the active
    rows, in closed form (min-norm solution of the face's equations), with the multipliers
    that stationarity on the free forces gives.

    Args:
        sc: the scaled batch (n frames); state: codes per force, shape (n, m);
        active_rows: rows of G held as equalities, shape (n, p) bool (None: none).
        rtol: rank threshold.

    Returns:
        F (n, m) [N], lambda (n, k), eta (n, p).
    """
    n, k, _ = sc.A.shape
    p = sc.G.shape[1]
    free = state == FREE
    x_fix = np.where(state == LOWER, sc.lo, np.where(state == UPPER, sc.hi, 0.0))
    if p and active_rows is not None and active_rows.any():
        C = np.concatenate([sc.A, sc.G * active_rows[:, :, None]], axis=1)
        d = np.concatenate([sc.b, np.where(active_rows, sc.h, 0.0)], axis=1)
    else:
        C, d = sc.A, sc.b
    Cf = C * free[:, None, :]
    rhs = d - np.einsum("ncm,nm->nc", C, x_fix)
    K = gram(Cf)
    if C.shape[1] > k:  # inactive rows: identity rows, zero right-hand side (w = 0 there)
        inactive = np.concatenate([np.zeros((n, k), dtype=bool), ~active_rows], axis=1)
        K = K + inactive[:, :, None] * np.eye(C.shape[1])
        rhs = np.where(inactive, 0.0, rhs)
    w, _, _ = solve_gram(K, rhs, rtol)
    x = x_fix + np.einsum("ncm,nc->nm", Cf, w)
    lam = 2.0 * w[:, :k]
    eta = -2.0 * w[:, k:] if C.shape[1] > k else np.zeros((n, p))
    return x * sc.s, lam, eta
