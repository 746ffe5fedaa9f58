"""The exact fallback, polynomial in the number of forces: a primal active-set QP and an LP phase 1.

For the frames that no batched proposer solves (degenerate faces, a feasible set reduced to a
point, extra inequality rows). In the scaled variables x = E^1/2 F the QP is min |x|^2 subject to
A x = b, the bounds and G x <= h. :func:`primal_active_set` (Nocedal & Wright, Algorithm 16.3)
starts from a feasible point and keeps a linearly independent working set: each iteration
projects x onto the working set's null space (one small SVD, O(m^3)) and either steps to the
first blocking constraint (added; independent of the working set because the step lies in its
null space) or, at the working set's optimum, drops the constraint with the most negative
multiplier. The cost strictly decreases between working sets, so none repeats: finite
termination. A feasible start comes from the least-violation force (bounds only) or from
:func:`phase_one` (an LP by HiGHS), whose dual values are a Farkas certificate when the frame is
infeasible. Everything proposed here still goes through the certifier.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog


def _independent_rows(C: np.ndarray, d: np.ndarray, rtol: float = 1e-10):
    """An orthonormal basis T C of the row space of C, with T (r, k), and T d."""
    U, S, _ = np.linalg.svd(C, full_matrices=False)
    keep = S > rtol * max(S[0], 1e-300) if S.size else np.zeros(0, dtype=bool)
    T = U[:, keep].T / S[keep][:, None]
    return T @ C, T @ d, T


def primal_active_set(
    A: np.ndarray,
    b: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    x0: np.ndarray,
    max_iter: int = 500,
    tol: float = 1e-12,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Min |x|^2 s.t. A x = b, lo <= x <= hi, G x <= h from a feasible x0 (one frame).

    Args:
        A: (k, m); b: (k,); lo, hi: (m,); G: (p, m); h: (p,); x0: a feasible point (m,)
            (A x0 = b up to rounding; the iterates keep A x = A x0).
        max_iter: iteration limit; tol: relative tolerance of the step and multiplier tests.

    Returns:
        x, lambda (k,) and eta (p,) with 2 x - A^T lambda + G^T eta = nu (nu: the bound
        multipliers), and whether the method stopped at an optimum.
    """
    k, m = A.shape
    p = G.shape[0]
    Ar, _, T = _independent_rows(A, b)
    # Inequality rows a^T x <= c: -x_i <= -lo_i (i < m), x_i <= hi_i (m <= i < 2m), G (2m ...).
    rows = np.concatenate([-np.eye(m), np.eye(m), G.reshape(p, m)])
    rhs = np.concatenate([-lo, hi, h.reshape(p)])
    x = np.clip(np.asarray(x0, dtype=float), lo, hi)
    scale = 1.0 + np.abs(x).max() + np.abs(lo).max() + np.abs(hi).max()
    work: list[int] = []
    fixed = lo == hi
    for i in np.flatnonzero(rows @ x >= rhs - 1e-9 * scale):  # active at x0, kept independent
        if i >= m and i < 2 * m and fixed[i - m]:
            continue
        M = np.concatenate([Ar, rows[[*work, i]]])
        if np.linalg.matrix_rank(M, tol=1e-10) == M.shape[0]:
            work.append(int(i))
    for _ in range(max_iter):
        M = np.concatenate([Ar, rows[work]]) if work else Ar
        if M.shape[0]:
            _, S, Vt = np.linalg.svd(M, full_matrices=True)
            r = int(np.sum(S > 1e-10 * max(S[0], 1e-300)))
            Z = Vt[r:].T
        else:
            Z = np.eye(m)
        step = -Z @ (Z.T @ x)
        if np.abs(step).max(initial=0.0) <= tol * scale:
            # Multipliers: 2 x = Ar^T l - sum_W eta_i a_i, i.e. M^T [l; -eta] = 2 x.
            sol = np.linalg.lstsq(M.T, 2.0 * x, rcond=None)[0] if M.shape[0] else np.zeros(0)
            eta_w = -sol[Ar.shape[0] :]
            if eta_w.size == 0 or eta_w.min() >= -tol * (1.0 + np.abs(sol).max()):
                lam = T.T @ sol[: Ar.shape[0]]
                eta = np.zeros(p)
                for j, i in enumerate(work):
                    if i >= 2 * m:
                        eta[i - 2 * m] = max(eta_w[j], 0.0)
                return x, lam, eta, True
            work.pop(int(np.argmin(eta_w)))
            continue
        slope = rows @ step
        slack = rhs - rows @ x
        cand = (slope > tol * np.abs(rows).max(axis=1) * np.abs(step).max()) & ~np.isin(
            np.arange(rows.shape[0]), work
        )
        alpha, block = 1.0, -1
        if cand.any():
            ratios = np.maximum(slack[cand], 0.0) / slope[cand]
            j = int(np.argmin(ratios))
            if ratios[j] < 1.0:
                alpha, block = float(ratios[j]), int(np.flatnonzero(cand)[j])
        x = x + alpha * step
        if block >= 0:
            work.append(block)
    return x, np.full(k, np.nan), np.zeros(p), False


def phase_one(
    A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray, G: np.ndarray, h: np.ndarray
) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    """Least L1 violation min |A F - b|_1 + sum max(G F - h, 0) over the bounds (LP, HiGHS).

    Returns:
        F (m,) [N], the optimal violation, and the LP's dual values (y (k,), z (p,) >= 0), a
        Farkas certificate (see :mod:`shoulder_pin.solve.problem`) when the violation is > 0.
    """
    k, m = A.shape
    p = G.shape[0]
    # variables: F (m), s+ (k), s- (k), t (p)
    c = np.concatenate([np.zeros(m), np.ones(2 * k + p)])
    A_eq = np.concatenate([A, np.eye(k), -np.eye(k), np.zeros((k, p))], axis=1)
    bounds = [(lo[i], hi[i]) for i in range(m)] + [(0.0, None)] * (2 * k + p)
    kwargs = {}
    if p:
        kwargs["A_ub"] = np.concatenate([G, np.zeros((p, 2 * k)), -np.eye(p)], axis=1)
        kwargs["b_ub"] = h
    res = linprog(c, A_eq=A_eq, b_eq=b, bounds=bounds, method="highs", **kwargs)
    if res.status != 0:
        return np.clip(np.zeros(m), lo, hi), np.inf, np.full(k, np.nan), np.full(p, np.nan)
    y = np.asarray(res.eqlin.marginals, dtype=float)
    z = -np.asarray(res.ineqlin.marginals, dtype=float) if p else np.zeros(0)
    return np.clip(res.x[:m], lo, hi), float(res.fun), y, np.maximum(z, 0.0)
