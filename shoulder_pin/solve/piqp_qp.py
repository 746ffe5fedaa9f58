"""PIQP on the paper's null-space QP (Eq. 11-17), the solver of record; a proposer only.

With F0 the weighted pseudo-inverse solution and N an E-orthonormal basis of the null space of A
(N^T E N = I), every F with A F = b is F0 + N mu, h = F0^T E N = 0 (Eq. 14: F0 is E-orthogonal to
the null space) and the QP of Eq. 12 is

    min 1/2 mu^T mu   s.t.   lower - F0 <= N mu <= upper - F0,   G N mu <= h - G F0

(the bound rows scaled by the largest bound). PIQP's answer is a proposal: the engine polishes it
on the active set it found and :func:`shoulder_pin.solve.certify.certify` decides.
"""

from __future__ import annotations

import numpy as np
import piqp

from shoulder_pin.solve.linalg import Scaled, null_space_basis

PIQP_STATUS_NAMES = {
    getattr(piqp, name): name
    for name in dir(piqp)
    if name.startswith("PIQP_") and isinstance(getattr(piqp, name), piqp.Status)
}
"""PIQP's status codes by name (``PIQP_SOLVED``, ``PIQP_MAX_ITER_REACHED``, ...)."""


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
        """Solve one problem: G (n_con, n_var), bounds (n_con,). Returns (mu, PIQP status name)."""
        mu, names = self.solve_many(np.ascontiguousarray(G.T)[None], lo[None], hi[None])
        return mu[0], names[0]

    def solve_many(
        self, G_t: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> tuple[np.ndarray, list[str]]:
        """Solve one problem per row, in a lean loop (no per-frame copies or conversions).

        Args:
            G_t: the transposed constraint matrices, shape (q, n_var, n_con), C-contiguous (so
                that ``G_t[j].T`` is the Fortran-ordered G that PIQP takes without a copy).
            lo, hi: bounds of G mu, shape (q, n_con) (-inf/inf for one-sided rows).

        Returns:
            mu, shape (q, n_var), and PIQP's status name per row.
        """
        G_t = np.ascontiguousarray(G_t, dtype=float)
        lo = np.ascontiguousarray(lo, dtype=float)
        hi = np.ascontiguousarray(hi, dtype=float)
        q = G_t.shape[0]
        mu = np.empty((q, self.n_var))
        names: list[str] = []
        solver = self.solver
        update, solve, status_names = solver.update, solver.solve, PIQP_STATUS_NAMES
        for j in range(q):
            if not self._ready:
                solver.setup(self._P, self._c, None, None, G_t[j].T, lo[j], hi[j], None, None)
                self._ready = True
            else:
                update(None, None, None, None, G_t[j].T, lo[j], hi[j], None, None)
            status = solve()
            mu[j] = solver.result.x
            names.append(status_names.get(status, str(status)))
        return mu, names


def piqp_null_space(
    sc: Scaled, F0: np.ndarray, max_iter: int, solvers: dict | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """PIQP on the null-space QP of every frame of the batch.

    Args:
        sc: the scaled batch; F0: its pseudo-inverse solutions, shape (n, m) [N].
        max_iter: PIQP's iteration limit; solvers: cache of solver objects by size (reused).

    Returns:
        F = F0 + N mu, clipped to the bounds, shape (n, m) [N]; PIQP's status name per frame.
    """
    solvers = {} if solvers is None else solvers
    prob = sc.problem
    n, m, p = prob.n, prob.m, prob.p
    Q, rank = null_space_basis(sc.A)
    F = np.empty((n, m))
    names = np.empty(n, dtype=object)
    scale = np.max(np.abs(prob.upper), axis=1, keepdims=True) + 1e-300  # (n, 1)
    for r in np.unique(rank):
        rows = np.flatnonzero(rank == r)
        if int(r) >= m:  # no null space: F0 is the only solution of A F = b
            F[rows] = np.clip(F0[rows], prob.lower[rows], prob.upper[rows])
            names[rows] = "none"
            continue
        N = Q[rows][:, :, int(r) :] * sc.s[rows][:, :, None]  # (q, m, m - r), N^T E N = I
        G_rows = [N / scale[rows][:, :, None]]
        lo = [(prob.lower[rows] - F0[rows]) / scale[rows]]
        hi = [(prob.upper[rows] - F0[rows]) / scale[rows]]
        if p:
            G_rows.append(np.einsum("qpm,qmr->qpr", prob.G[rows], N))
            lo.append(np.full((rows.size, p), -np.inf))
            hi.append(prob.h[rows] - np.einsum("qpm,qm->qp", prob.G[rows], F0[rows]))
        G_t = np.swapaxes(np.concatenate(G_rows, axis=1), 1, 2)
        key = (m - int(r), m + p)
        qp = solvers.get(key)
        if qp is None:
            qp = solvers[key] = NullSpaceQP(m - int(r), m + p, max_iter)
        mu, st = qp.solve_many(G_t, np.concatenate(lo, axis=1), np.concatenate(hi, axis=1))
        F[rows] = np.clip(
            F0[rows] + np.einsum("qmr,qr->qm", N, mu), prob.lower[rows], prob.upper[rows]
        )
        names[rows] = st
    return F, names
