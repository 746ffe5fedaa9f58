"""Least moment violation min |A F - b|_2 over the bounds: the best effort of infeasible frames.

Its minimizer F_ls also gives the Farkas certificate y = b - A F_ls of an infeasible frame (for
the bounds only): F_ls maximizes (A^T y)^T F over the bounds (the KKT conditions of this convex
problem), so the gap of :func:`shoulder_pin.solve.certify.farkas_gap` is |y|^2 > 0.

A proposer, polynomial in the number of forces m: the facets of the reachable moments first
(2 C(m, 2) candidates, each a 2 x 2 solve, vectorized over frames), kept only where they pass this
problem's KKT conditions; SciPy's BVLS (an active-set method with finite termination) for the
frames that no facet candidate verifies.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import lsq_linear


def _solve_gram_2x2(g11, g12, g22, r1, r2):
    """Solve [[g11, g12], [g12, g22]] x = r elementwise; ok is False for (nearly) singular ones."""
    det = g11 * g22 - g12 * g12
    ok = det > 1e-12 * g11 * g22
    inv = 1.0 / np.where(ok, det, 1.0)
    return (g22 * r1 - g12 * r2) * inv, (g11 * r2 - g12 * r1) * inv, ok


def facet_candidates(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The best bounded candidate on the facets of the reachable moments (k = 3).

    A facet is spanned by two force columns a_i, a_j; its outward normal is s (a_i x a_j), and
    every other force sits at the bound that the sign of a_k . s picks (the KKT condition for a
    residual along s). Only 2 C(m, 2) candidates, each a 2 x 2 solve.

    Args:
        A: (n, 3, m); b: (n, 3); lo, hi: (n, m).

    Returns:
        F, shape (n, m) (NaN where no candidate is bounded).
    """
    n, _, m = A.shape
    best_F = np.full((n, m), np.nan)
    if m < 2:
        return best_F
    pairs = np.array([(i, j) for i in range(m) for j in range(i + 1, m)])
    pi, pj = pairs[:, 0], pairs[:, 1]
    ai, aj = A[:, :, pi], A[:, :, pj]  # (n, 3, P)
    normal = np.cross(ai, aj, axis=1)
    best_obj = np.full(n, np.inf)
    span = hi - lo
    cols = np.arange(len(pairs))
    vi, vj = np.swapaxes(ai, 1, 2), np.swapaxes(aj, 1, 2)  # (n, P, 3)
    g11, g12, g22 = np.sum(vi * vi, -1), np.sum(vi * vj, -1), np.sum(vj * vj, -1)
    li, ui, lj, uj = lo[:, pi], hi[:, pi], lo[:, pj], hi[:, pj]
    ti, tj = 1e-9 * span[:, pi], 1e-9 * span[:, pj]
    At = np.swapaxes(A, 1, 2)  # (n, m, 3); batched matmul beats einsum at these sizes
    proj0 = np.swapaxes(normal, 1, 2) @ A  # a_k . (a_i x a_j), (n, P, m)
    for sign in (1.0, -1.0):
        F = np.where(sign * proj0 > 0.0, hi[:, None, :], lo[:, None, :])
        F[:, cols, pi] = 0.0
        F[:, cols, pj] = 0.0
        c = b[:, None, :] - F @ At
        xi, xj, ok = _solve_gram_2x2(g11, g12, g22, np.sum(vi * c, -1), np.sum(vj * c, -1))
        ok &= (xi >= li - ti) & (xi <= ui + ti) & (xj >= lj - tj) & (xj <= uj + tj)
        F[:, cols, pi] = np.clip(xi, li, ui)
        F[:, cols, pj] = np.clip(xj, lj, uj)
        r = F @ At - b[:, None, :]
        obj = np.where(ok, np.sum(r * r, axis=-1), np.inf)
        best = np.argmin(obj, axis=1)
        o = obj[np.arange(n), best]
        better = o < best_obj
        best_obj = np.where(better, o, best_obj)
        best_F[better] = F[better, best[better]]
    return best_F


def least_squares_kkt(
    A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray, F: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """KKT check of min |A F - b|^2 over the bounds, and whether that minimizer is the only one.

    With g = A^T (b - A F): g <= 0 where F is at its lower bound, >= 0 at its upper bound, 0 where
    free. The point is the only bounded one with moment A F when every bound force is strictly
    signed (it cannot move) and the free columns are independent (the free forces cannot move).

    Returns:
        verified (n,) bool and unique (n,) bool.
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
    Af = A * free[:, None, :]
    K = np.einsum("nim,njm->nij", Af, Af)
    ev = np.linalg.eigvalsh(K)
    rank = np.sum(ev > 1e-16 * (a_max**2)[:, None], axis=1)
    rank_ok = rank == free.sum(axis=1)
    return verified, verified & strict & rank_ok


def bvls(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """SciPy's bounded-variable least squares for one frame: A (k, m), b (k,), lo, hi (m,)."""
    return lsq_linear(A, b, bounds=(lo, hi), method="bvls", tol=1e-14, lsmr_tol=None).x


def face_least_squares(
    A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray, state: np.ndarray
) -> np.ndarray:
    """Min |A F - b|^2 with the forces of code 1 (2) at their lower (upper) bound, the rest free.

    Args:
        A: (n, k, m); b: (n, k); lo, hi: (n, m); state: codes 0/1/2 per force, shape (n, m).

    Returns:
        F (n, m), the free forces from the normal equations (a tiny ridge keeps singular faces
        solvable; whatever comes out is checked by :func:`least_squares_kkt`).
    """
    free = state == 0
    F = np.where(state == 1, lo, np.where(state == 2, hi, 0.0))
    c = b - np.einsum("nkm,nm->nk", A, F)
    Af = A * free[:, None, :]
    K = np.swapaxes(Af, 1, 2) @ Af
    size = np.trace(K, axis1=1, axis2=2)[:, None, None] + 1e-300
    eye = np.eye(A.shape[2])
    K = K + size * (eye * ~free[:, :, None] + 1e-15 * eye)  # fixed rows: identity, same scale
    rhs = np.einsum("nkm,nk->nm", Af, c)
    x = np.linalg.solve(K, rhs[:, :, None])[:, :, 0]  # singular faces: checked after
    return np.where(free, x, F)


def least_violation(
    A: np.ndarray,
    b: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    guess: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Minimize |A F - b|^2 s.t. lo <= F <= hi, exactly, for many frames at once.

    Args:
        A: (n, k, m); b: (n, k); lo, hi: (n, m).
        guess: a face per frame to try first (codes 0 free, 1 lower, 2 upper; -1 rows: none),
            shape (n, m), e.g. a neighbouring frame's (:func:`face_least_squares`).

    Returns:
        F (n, m), the minimizer (the guessed face, facet candidates or BVLS: whichever first
        verifies), and
        unique (n,) bool: that minimizer is the only bounded force with its moment (so it is
        also the least-cost one).
    """
    k = A.shape[1]
    F = np.full(A.shape[::2], np.nan)
    verified = np.zeros(A.shape[0], dtype=bool)
    unique = np.zeros(A.shape[0], dtype=bool)
    if guess is not None:
        g = np.flatnonzero(guess[:, 0] >= 0)
        if g.size:
            Fg = np.clip(face_least_squares(A[g], b[g], lo[g], hi[g], guess[g]), lo[g], hi[g])
            ok, uq = least_squares_kkt(A[g], b[g], lo[g], hi[g], Fg)
            F[g[ok]], verified[g], unique[g] = Fg[ok], ok, uq
    todo = np.flatnonzero(~verified)
    if k == 3 and todo.size:
        F[todo] = facet_candidates(A[todo], b[todo], lo[todo], hi[todo])
        verified[todo], unique[todo] = least_squares_kkt(
            A[todo], b[todo], lo[todo], hi[todo], F[todo]
        )
    for j in np.flatnonzero(~verified):
        F[j] = bvls(A[j], b[j], lo[j], hi[j])
    if (~verified).any():
        idx = np.flatnonzero(~verified)
        _, unique[idx] = least_squares_kkt(A[idx], b[idx], lo[idx], hi[idx], F[idx])
    return F, unique
