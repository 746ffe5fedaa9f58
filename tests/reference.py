"""Independent reference computations used by several test modules (no shoulder_pin solver inside).

- :func:`reference_qp`: the direct recruitment QP min F^T E F s.t. A F = b, lo <= F <= hi (and
  optional rows G F <= h), solved per frame by Clarabel, an interior-point conic solver: it shares
  no code and no algorithm with the engine (closed-form faces, active-set methods, PIQP's
  proximal interior point on the null-space QP), and it is given the direct problem, not the
  paper's two-step one. Variables are scaled to u = F / F_max so that the solver's tolerances are
  relative to the forces.
- :func:`sweep`: scapular-plane abduction poses.
"""

from __future__ import annotations

import clarabel
import numpy as np
from scipy import sparse


def _settings(equilibrate: bool) -> clarabel.DefaultSettings:
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.max_iter = 400
    s.tol_gap_abs = 1e-13
    s.tol_gap_rel = 1e-13
    s.tol_feas = 1e-13
    s.tol_ktratio = 1e-10
    s.tol_infeas_abs = 1e-12
    s.tol_infeas_rel = 1e-12
    s.equilibrate_enable = equilibrate
    return s


# Formulations tried in turn until Clarabel reports the full-accuracy status: variable scaling
# (F = d u) and Clarabel's equilibration. 'Almost solved' (its reduced tolerances, about 1e-5
# relative) is never taken as an answer: some frames at a vertex stop there in one formulation
# and solve in another.
_VARIANTS = (("sqrt_e", False), ("f_max", True), ("one", False), ("f_max", False))


def _one_frame(A, b, e, lo, hi, G, h, scaling, equilibrate):
    k, m = A.shape
    d = {"sqrt_e": 1.0 / np.sqrt(e), "f_max": np.maximum(np.abs(hi), 1.0), "one": np.ones(m)}[
        scaling
    ]
    Pd = 2.0 * e * d * d
    P = sparse.csc_matrix(np.diag(Pd / Pd.max()))
    rows = [A * d, np.eye(m), -np.eye(m)]
    rhs = [b, hi / d, -lo / d]
    if G is not None and G.shape[0]:
        rows.append(G * d)
        rhs.append(h)
    Mat = sparse.csc_matrix(np.concatenate(rows))
    cones = [clarabel.ZeroConeT(k), clarabel.NonnegativeConeT(Mat.shape[0] - k)]
    solver = clarabel.DefaultSolver(
        P, np.zeros(m), Mat, np.concatenate(rhs), cones, _settings(equilibrate)
    )
    out = solver.solve()
    return out.status, np.asarray(out.x) * d


def reference_qp(
    A: np.ndarray,
    b: np.ndarray,
    e: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    G: np.ndarray | None = None,
    h: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Global optimum per frame by Clarabel on the direct QP.

    Args:
        A: (n, k, m); b: (n, k); e, lo, hi: (m,) or (n, m); G: (n, p, m) or None; h: (n, p).

    Returns:
        F (n, m) (NaN where Clarabel proves the frame infeasible) and feasible (n,) bool.

    Raises:
        RuntimeError: Clarabel neither solves a frame to full accuracy nor proves it infeasible
            in any formulation (the reference cannot judge it).
    """
    F, feasible, _ = _reference(A, b, e, lo, hi, G, h)
    return F, feasible


def _reference(A, b, e, lo, hi, G, h):
    """:func:`reference_qp` and, per frame, whether only 'almost solved' answers were had."""
    n, _, m = A.shape
    e, lo, hi = (np.broadcast_to(np.asarray(x, dtype=float), (n, m)) for x in (e, lo, hi))
    F = np.full((n, m), np.nan)
    feasible = np.zeros(n, dtype=bool)
    almost = np.zeros(n, dtype=bool)
    for j in range(n):
        seen, rough = [], None
        for scaling, equilibrate in _VARIANTS:
            status, x = _one_frame(
                A[j],
                b[j],
                e[j],
                lo[j],
                hi[j],
                None if G is None else G[j],
                None if h is None else h[j],
                scaling,
                equilibrate,
            )
            seen.append(str(status))
            if status == clarabel.SolverStatus.Solved:
                F[j], feasible[j] = x, True
                break
            if status == clarabel.SolverStatus.PrimalInfeasible:
                break
            if status == clarabel.SolverStatus.AlmostSolved and rough is None:
                rough = x
        else:
            if rough is None:
                raise RuntimeError(f"frame {j}: Clarabel could not judge it ({', '.join(seen)})")
            F[j], feasible[j], almost[j] = rough, True, True  # judged by its cost only
    return F, feasible, almost


def sweep(elevation_deg: np.ndarray) -> np.ndarray:
    """Q for scapular-plane abduction (phi = psi = 0, theta = -elevation), shape (n, 3) [rad]."""
    q = np.zeros((len(elevation_deg), 3))
    q[:, 1] = -np.radians(elevation_deg)
    return q


def assert_matches_reference(A, b, e, lo, hi, F, status, tol_N=1e-6, G=None, h=None) -> int:
    """Check forces and statuses against :func:`reference_qp`; returns the frames compared.

    Solved frames are exactly Clarabel's feasible frames, and there F equals Clarabel's optimum
    to ``tol_N``, except where Clarabel stopped short of the optimum: where F (checked feasible
    here) costs less than Clarabel's answer, Clarabel's is not the optimum (the QP is strictly
    convex), which happens at vertices without strict complementarity (e.g. b = 0 with F = 0).
    Frames that Clarabel only 'almost solved' in every formulation are judged the same way. Such
    frames may be at most 2 % of them.
    """
    F_ref, feasible, almost = _reference(A, b, e, lo, hi, G, h)
    solved = np.asarray(status) == "solved"
    assert np.array_equal(feasible, solved), np.flatnonzero(feasible != solved)
    n, _, m = A.shape
    e = np.broadcast_to(np.asarray(e, dtype=float), (n, m))
    d = np.max(np.abs(F - F_ref), axis=1)
    far = solved & (~(d <= tol_N) | almost)
    if far.any():
        res = np.max(np.abs(np.einsum("nkm,nm->nk", A[far], F[far]) - b[far]), axis=1)
        assert np.all(res <= 1e-8 * (1.0 + np.abs(b[far]).max(axis=1)))
        cost = np.sum(e[far] * F[far] ** 2, axis=1)
        cost_ref = np.sum(e[far] * F_ref[far] ** 2, axis=1)
        assert np.all(cost < cost_ref * (1.0 + 1e-12) + 1e-12), (np.flatnonzero(far), d[far])
        assert far.sum() <= max(1, 0.02 * solved.sum())
    return int(solved.sum())


def assert_same_certification(a, b, problem) -> None:
    """Two certifications of the same proposals agree.

    Statuses and verdicts identical; residual, nu and Farkas gap equal to rounding (1e-12 of the
    size of the terms they sum: |b| + |A| |F| for the residual, |2 E F| + |A^T lambda| for nu),
    NaN in the same places.
    """
    assert np.array_equal(a.status, b.status)
    assert np.array_equal(a.kkt_ok, b.kkt_ok) and np.array_equal(a.farkas_ok, b.farkas_ok)
    size = np.abs(problem.b).max() + np.abs(problem.A).max() * np.abs(problem.upper).max()
    for x, y in ((a.residual, b.residual), (a.nu, b.nu), (a.farkas_gap, b.farkas_gap)):
        assert np.array_equal(np.isnan(x), np.isnan(y))
        scale = size + np.nanmax(np.abs(x), initial=0.0)
        assert np.nanmax(np.abs(x - y), initial=0.0) <= 1e-12 * scale


def random_problems(n, m, seed, infeasible_every=0, rank_deficient=False):
    """Random recruitment frames (A, b, e, lower, upper) whose optima have forces at both bounds.

    ``infeasible_every``: every so many frames b is out of reach (tripled); ``rank_deficient``:
    some frames lose an equation (rank 2) and some have two muscles sharing one moment arm.
    """
    rng = np.random.default_rng(seed)
    A = rng.normal(scale=0.02, size=(n, 3, m))
    if rank_deficient:
        A[5::11, 2] = 0.7 * A[5::11, 0] - 0.2 * A[5::11, 1]
        A[3::13, :, 1] = A[3::13, :, 0]
    lo, hi = np.zeros(m), rng.uniform(100, 600, m)
    F = rng.uniform(0, 1, (n, m)) * hi
    F[rng.uniform(size=(n, m)) < 0.4] = 0.0
    up = rng.uniform(size=(n, m)) < 0.1
    F[up] = np.broadcast_to(hi, (n, m))[up]
    b = np.einsum("nim,nm->ni", A, F)
    if infeasible_every:
        b[::infeasible_every] *= 3.0  # some out of reach
    return A, b, 1 / rng.uniform(5, 15, m) ** 2, lo, hi
