"""Independent reference computations used by several test modules (no shoulder_pin solver inside).

- :func:`brute_force_qp`: the direct recruitment QP min F^T E F s.t. A F = b, lo <= F <= hi,
  solved by enumerating every face of the box (each force free, at its lower or at its upper
  bound). On each face the minimizer is the weighted minimum-norm solution of the face's equality
  system; the optimum is the cheapest face minimizer that is feasible. Exact, slow, independent.
- :func:`sweep`: scapular-plane abduction poses.
"""

from __future__ import annotations

import itertools

import numpy as np


def brute_force_qp(
    A: np.ndarray, b: np.ndarray, e: np.ndarray, lo: np.ndarray, hi: np.ndarray, tol: float = 1e-7
) -> tuple[np.ndarray, np.ndarray]:
    """Global optimum per frame by face enumeration.

    Args:
        A: (n, 3, m); b: (n, 3); e, lo, hi: (m,).
        tol: feasibility tolerance on A F = b [N m] and on the bounds [N].

    Returns:
        F (n, m) (NaN where no face is feasible) and feasible (n,) bool.
    """
    n, _, m = A.shape
    best = np.full(n, np.inf)
    F_best = np.full((n, m), np.nan)
    s = 1.0 / np.sqrt(e)
    for states in itertools.product((0, 1, 2), repeat=m):  # 0 free, 1 at lo, 2 at hi
        st = np.array(states)
        free = st == 0
        fixed = np.where(st == 1, lo, np.where(st == 2, hi, 0.0))
        rhs = b - A @ fixed
        F = np.broadcast_to(fixed, (n, m)).copy()
        if free.any():
            Af = A[:, :, free] * s[free]  # scaled variables g = F / s
            g = np.einsum("nij,nj->ni", np.linalg.pinv(Af, rcond=1e-12), rhs)
            F[:, free] = g * s[free]
        res = np.max(np.abs(np.einsum("nim,nm->ni", A, F) - b), axis=1)
        ok = (res <= tol) & np.all((F >= lo - tol) & (F <= hi + tol), axis=1)
        cost = np.sum(e * F * F, axis=1)
        better = ok & (cost < best)
        best[better] = cost[better]
        F_best[better] = F[better]
    return F_best, np.isfinite(best)


def sweep(elevation_deg: np.ndarray) -> np.ndarray:
    """Q for scapular-plane abduction (phi = psi = 0, theta = -elevation), shape (n, 3) [rad]."""
    q = np.zeros((len(elevation_deg), 3))
    q[:, 1] = -np.radians(elevation_deg)
    return q
