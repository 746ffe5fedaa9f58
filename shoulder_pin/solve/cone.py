"""A second-order cone on an affine map of the forces, solved exactly by cutting planes.

The constraint of every frame j: z = C[j] F + d[j] (shape 1 + q) lies in the second-order cone
|z[1:]| <= z[0]. The recruitment engine solves QPs with linear inequalities G F <= h, so the cone is
replaced by a polyhedral outer approximation refined at the violated direction (Kelley's cutting
planes): solve without cuts; on every frame where z is outside, add the supporting half-space of
the cone at z's azimuth w = z[1:] / |z[1:]|,

    w . z[1:] <= z[0],   i.e.   (w^T C[1:] - C[0]) F <= d[0] - w^T d[1:],

and solve again, until every frame's z is inside to ``tol`` (relative to |z|). A frame whose first
solve is inside gets no cut: with a cone wide enough the answer is exactly the unconstrained one.

Why the answer is exact: the polyhedron contains the cone, so the optimum over it costs no more
than the cone's optimum; the certified optimum of the cut problem (the engine's certifier: KKT) that
also lies in the cone (to ``tol``) is therefore the cone's optimum. A frame whose cut problem is
proven infeasible (Farkas) has no force in the cone either (the cone is inside the polyhedron).

Those cone-infeasible frames get a best effort: the least-cost forces in the narrowest widened cone
|z[1:]| <= kappa z[0] that admits a solution, kappa >= 1 found by bisection (``widen_rtol``), with
kappa reported. Nothing here knows what the forces or the cone stand for.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable

import numpy as np

logger = logging.getLogger(__name__)

LinearSolve = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
"""``solve(rows, G, h) -> (F, status)``: the recruitment of the frames ``rows`` (shape (k,)) with
the extra rows G F <= h (shapes (k, p, m) and (k, p)); F shape (k, m), status (k,) of "solved",
"infeasible" or "failed" (as set by the engine's certifier)."""


@dataclasses.dataclass(frozen=True)
class ConeOptions:
    """Settings of the cutting-plane loop.

    Attributes:
        tol: a frame is inside when (|z[1:]| - z[0]) <= tol * |z| [-].
        max_rounds: rounds of cuts before a frame still outside is ``failed``.
        widen_rtol: relative precision of the best effort's widening factor kappa [-].
        widen_max: the widest cone tried for the best effort (kappa) [-].
    """

    tol: float = 1e-9
    max_rounds: int = 60
    widen_rtol: float = 1e-4
    widen_max: float = 1e3


@dataclasses.dataclass(frozen=True, eq=False)
class ConeSolution:
    """The forces of every frame with the cone, and how they were found.

    Attributes:
        F: forces, shape (n, m).
        status: per frame, "solved" (certified optimum, inside the cone), "infeasible" (no force
            in the cone: best effort) or "failed"; shape (n,).
        n_cuts: cuts added per frame, shape (n,).
        violation: (|z[1:]| - z[0]) / |z| of F, shape (n,) [-] (<= tol where solved).
        cone_infeasible: frames feasible without the cone but not with it, shape (n,).
        widening: kappa of the best effort (1 where the cone is met), shape (n,) [-].
        rounds: rounds of cuts run.
    """

    F: np.ndarray
    status: np.ndarray
    n_cuts: np.ndarray
    violation: np.ndarray
    cone_infeasible: np.ndarray
    widening: np.ndarray
    rounds: int


def cone_violation(z: np.ndarray, kappa: np.ndarray | float = 1.0) -> np.ndarray:
    """(|z[1:]| - kappa z[0]) / |z| per row of z (shape (n, 1 + q)); 0 where z = 0."""
    norm = np.linalg.norm(z, axis=1)
    v = np.linalg.norm(z[:, 1:], axis=1) - kappa * z[:, 0]
    return np.where(norm > 0, v / np.where(norm > 0, norm, 1.0), 0.0)


def _cut(C: np.ndarray, d: np.ndarray, z: np.ndarray, kappa: np.ndarray):
    """Supporting half-space of |z[1:]| <= kappa z[0] at z's azimuth: rows (k, m), rhs (k,)."""
    zt = z[:, 1:]
    norm = np.linalg.norm(zt, axis=1, keepdims=True)
    w = np.where(norm > 0, zt / np.where(norm > 0, norm, 1.0), 0.0)
    w[norm[:, 0] == 0, 0] = 1.0  # z[1:] = 0 with z[0] < 0: any azimuth separates
    row = np.einsum("nq,nqm->nm", w, C[:, 1:]) - kappa[:, None] * C[:, 0]
    rhs = kappa * d[:, 0] - np.sum(w * d[:, 1:], axis=1)
    return row, rhs


def _stack_cuts(cuts: list[list[tuple[np.ndarray, float]]], m: int):
    """Pad each frame's cuts to one count with rows 0 F <= 1: G (k, p, m), h (k, p)."""
    p = max((len(c) for c in cuts), default=0)
    G = np.zeros((len(cuts), p, m))
    h = np.ones((len(cuts), p))
    for j, rows in enumerate(cuts):
        for i, (g, r) in enumerate(rows):
            G[j, i], h[j, i] = g, r
    return G, h


def _cutting_planes(solve, C, d, rows, F, status, kappa, opt):
    """Cut the frames ``rows`` until inside |z[1:]| <= kappa z[0] (in place on F, status).

    ``F`` and ``status`` hold the frames' solves without cuts on entry. Returns the cuts per
    frame and the rounds run.
    """
    m = C.shape[2]
    cuts: list[list[tuple[np.ndarray, float]]] = [[] for _ in rows]
    todo = np.arange(rows.size)
    rounds = 0
    while True:
        z = np.einsum("nim,nm->ni", C[rows[todo]], F[todo]) + d[rows[todo]]
        out = (status[todo] == "solved") & (cone_violation(z, kappa[todo]) > opt.tol)
        todo = todo[out]
        if todo.size == 0 or rounds == opt.max_rounds:
            break
        g, r = _cut(C[rows[todo]], d[rows[todo]], z[out], kappa[todo])
        for j, k in enumerate(todo):
            cuts[k].append((g[j], float(r[j])))
        G, h = _stack_cuts([cuts[k] for k in todo], m)
        F[todo], status[todo] = solve(rows[todo], G, h)
        rounds += 1
    if todo.size:
        status[todo] = "failed"
    return np.array([len(c) for c in cuts], dtype=int), rounds


def solve_in_cone(
    solve: LinearSolve,
    C: np.ndarray,
    d: np.ndarray,
    F_free: np.ndarray,
    status_free: np.ndarray,
    options: ConeOptions | None = None,
) -> ConeSolution:
    """Recruitment with the cone |C F + d|_(1:) <= (C F + d)_0 on every frame, by cutting planes.

    Args:
        solve: the engine's solve of a sub-batch with extra rows (see :data:`LinearSolve`).
        C: shape (n, 1 + q, m); d: shape (n, 1 + q).
        F_free, status_free: the solve without the cone, shapes (n, m) and (n,) (reused: frames
            already inside get no cut).
        options: tolerances and limits.

    Returns:
        The forces and statuses (see :class:`ConeSolution`); frames not solved without the cone
        keep their status and forces.
    """
    opt = options or ConeOptions()
    n = C.shape[0]
    F = np.array(F_free, dtype=float)
    status = np.array(status_free, dtype=object)
    rows = np.arange(n)
    n_cuts, rounds = _cutting_planes(solve, C, d, rows, F, status, np.ones(n), opt)
    cone_infeasible = (np.asarray(status_free) == "solved") & (status == "infeasible")
    widening = np.ones(n)
    bad = np.flatnonzero(cone_infeasible)
    if bad.size:
        logger.info("%d frame(s) infeasible with the cone: widening it for a best effort", bad.size)
        F[bad], widening[bad] = _best_effort(solve, C, d, bad, F_free[bad], opt)
    z = np.einsum("nim,nm->ni", C, F) + d
    return ConeSolution(
        F=F,
        status=status.astype(str),
        n_cuts=n_cuts,
        violation=cone_violation(z),
        cone_infeasible=cone_infeasible,
        widening=widening,
        rounds=rounds,
    )


def _best_effort(solve, C, d, rows, F_free, opt):
    """Least-cost forces in the narrowest widened cone that admits a solution (bisection).

    Returns the forces, shape (k, m), and kappa per frame (inf where even ``widen_max`` admits
    nothing: the forces are then those without the cone).
    """
    z_free = np.einsum("nim,nm->ni", C[rows], F_free) + d[rows]
    # The optimum without the cone is the optimum in every cone wide enough to hold it.
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.linalg.norm(z_free[:, 1:], axis=1) / z_free[:, 0]
    known = (z_free[:, 0] > 0) & np.isfinite(ratio)
    hi = np.where(known, np.maximum(ratio, 1.0), opt.widen_max)
    F_hi = np.array(F_free, dtype=float)

    def attempt(idx, kappa):
        F_t, st_t = np.array(F_free[idx]), np.full(idx.size, "solved", dtype=object)
        _cutting_planes(solve, C, d, rows[idx], F_t, st_t, kappa, opt)
        return F_t, st_t == "solved"

    idx = np.flatnonzero(~known)
    if idx.size:
        F_t, good = attempt(idx, hi[idx])
        F_hi[idx[good]] = F_t[good]
        known[idx[good]] = True
    lo = np.ones(rows.size)
    while True:
        idx = np.flatnonzero(known & (hi - lo > opt.widen_rtol * hi))
        if idx.size == 0:
            break
        mid = 0.5 * (lo[idx] + hi[idx])
        F_t, good = attempt(idx, mid)
        hi[idx[good]] = mid[good]
        F_hi[idx[good]] = F_t[good]
        lo[idx[~good]] = mid[~good]
    return F_hi, np.where(known, hi, np.inf)
