"""Tests of the recruitment: two-step = direct QP, Eq. 14, KKT, gimbal lock, infeasibility."""

from __future__ import annotations

import numpy as np
import pytest
from reference import assert_matches_reference, reference_qp

from shoulder_pin.model.presets import PRESETS
from shoulder_pin.paper.movements import BUILTIN_MOTIONS, builtin_motion, static_pose
from shoulder_pin.pipeline import analyze
from shoulder_pin.solve.recruitment import INFEASIBLE, SOLVED, recruit, weighted_pseudo_inverse


def _problem(results):
    p = results.params
    return results.B, results.M, p.cost_diagonal, p.f_min_vector_N, p.f_max_N


def _check_kkt(A, b, e, lo, hi, rec, tol=1e-6):
    """Stationarity 2 E F - A^T lambda = nu with nu >= 0 at lower, <= 0 at upper, 0 when free."""
    solved = rec.status == SOLVED
    F, lam = rec.F[solved], rec.multipliers[solved]
    nu = 2 * e * F - np.einsum("nim,ni->nm", A[solved], lam)
    scale = 1 + np.abs(2 * e * F).max()
    at_lo = F <= lo + 1e-7
    at_hi = F >= hi - 1e-7
    free = ~at_lo & ~at_hi
    assert np.all(np.abs(nu[free]) <= tol * scale)
    assert np.all(nu[at_lo] >= -tol * scale)
    assert np.all(nu[at_hi] <= tol * scale)


@pytest.fixture(scope="module", params=list(BUILTIN_MOTIONS))
def movement(request, params):
    return analyze(builtin_motion(request.param, 80), params)


def test_two_step_equals_direct_qp_on_the_movements(movement):
    """On every frame of the four movements, F equals the independent direct QP's to 1e-6 N.

    The reference (Clarabel, an interior-point solver on the direct problem) shares no code and
    no algorithm with the engine; the feasible frames are exactly the solved ones.
    """
    rec = movement.recruitment
    assert assert_matches_reference(*_problem(movement), rec.F, rec.status) > 0


def test_solved_frames_meet_the_moment_and_the_bounds(movement):
    """W F = Q (and B F = M) on solved frames; 0 <= F <= F_max on every frame."""
    rec, p = movement.recruitment, movement.params
    solved = rec.status == SOLVED
    Q_fit = np.einsum("nim,nm->ni", movement.W, rec.F)
    assert np.max(np.abs(Q_fit - movement.Q)[solved]) < 1e-8
    assert np.all(rec.F >= p.f_min_N - 1e-12) and np.all(rec.F <= p.f_max_N + 1e-9)


def test_kkt_conditions_hold(movement):
    """The multipliers returned satisfy stationarity, sign and complementarity conditions."""
    _check_kkt(*_problem(movement), movement.recruitment)


def test_h_of_eq14_is_zero(movement):
    """H = F0^T E N of Eq. 14 vanishes: F0 is E-orthogonal to the null space."""
    assert np.max(np.abs(movement.recruitment.h)) < 1e-10


def test_null_space_is_e_orthonormal(movement):
    """N spans the null space of A (A N = 0) with N^T E N = I on its null columns."""
    rec, e = movement.recruitment, movement.params.cost_diagonal
    for k in (0, len(rec.rank) // 2, len(rec.rank) - 1):
        N = rec.null_space[k][:, rec.rank[k] :]
        assert np.max(np.abs(movement.B[k] @ N)) < 1e-12
        assert N.T @ (e[:, None] * N) == pytest.approx(np.eye(N.shape[1]), abs=1e-12)


def test_pseudo_inverse_is_eq9_where_full_rank():
    """Away from rank loss the rank-revealing W+ equals E^-1 W^T (W E^-1 W^T)^-1 of Eq. 9."""
    rng = np.random.default_rng(4)
    A = rng.normal(size=(20, 3, 6))
    e = rng.uniform(0.1, 2, 6)
    A_plus, _, rank = weighted_pseudo_inverse(A, e)
    Einv = np.diag(1 / e)
    ref = Einv @ np.swapaxes(A, 1, 2) @ np.linalg.inv(A @ Einv @ np.swapaxes(A, 1, 2))
    assert np.all(rank == 3)
    assert np.max(np.abs(A_plus - ref)) < 1e-10


def test_random_feasible_problems_match_the_direct_qp():
    """Random problems built feasible (b = A F* for a bounded F*) are solved and match the QP."""
    rng = np.random.default_rng(8)
    n, m = 150, 6
    A = rng.normal(scale=0.02, size=(n, 3, m))
    lo, hi = np.zeros(m), rng.uniform(100, 600, m)
    F_star = rng.uniform(0, 1, (n, m)) * hi
    F_star[rng.uniform(size=(n, m)) < 0.3] = 0.0  # many active lower bounds
    at_hi = rng.uniform(size=(n, m)) < 0.1  # and some upper bounds
    F_star[at_hi] = np.broadcast_to(hi, (n, m))[at_hi]
    b = np.einsum("nim,nm->ni", A, F_star)
    e = 1 / rng.uniform(5, 15, m) ** 2
    rec = recruit(A, b, e, lo, hi)
    assert np.all(rec.status == SOLVED)
    assert assert_matches_reference(A, b, e, lo, hi, rec.F, rec.status) == n
    _check_kkt(A, b, e, lo, hi, rec)


def test_recruitment_is_defined_and_continuous_through_gimbal_lock(params):
    """At theta = 0, W F = Q has rank 2 and stays solvable; the body form is used there.

    Everywhere else the paper's Euler form and the body form give the same forces.
    """
    motion = builtin_motion("fast-abduction", 60)  # starts at theta = 0 with large acceleration
    body = analyze(motion, params, formulation="body")
    euler = analyze(motion, params, formulation="euler")
    literal = recruit(body.W[:1], body.Q[:1], *_problem(body)[2:])
    assert literal.rank[0] == 2 and literal.status[0] == SOLVED  # rank-revealing W+
    assert body.recruitment.rank[0] == 3
    assert euler.constraint_form[0] == "body" and np.all(euler.constraint_form[1:] == "euler")
    assert np.all(euler.status == SOLVED)
    assert np.max(np.abs(euler.F - body.F)) < 1e-6


@pytest.mark.parametrize("formulation", ["body", "euler"])
def test_forces_converge_to_the_gimbal_lock_value(params, formulation):
    """F at theta = -eps tends to F at theta = 0 linearly in eps (continuity through the lock)."""
    from shoulder_pin.model.motion import Motion

    eps = np.array([0.0, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6])
    n = len(eps)
    q = np.zeros((n, 3))
    q[:, 1] = -eps
    qd = np.zeros((n, 3))
    qdd = np.tile([0.3, -40.0, 0.2], (n, 1))  # a fast start with some plane and rotation
    motion = Motion("lock", np.arange(n, dtype=float), q, qd, qdd)
    res = analyze(motion, params, formulation=formulation, continuous=False)
    assert np.all(res.status == SOLVED)
    d = np.max(np.abs(res.F[1:] - res.F[0]), axis=1)
    assert np.all(d <= 1e4 * eps[1:])  # |dF/dtheta| bounded: < 1e4 N/rad
    assert d[-1] < 1e-2


def test_heavy_load_is_infeasible_with_a_residual(params):
    """A 20 kg load at 90 deg: infeasible, best effort within bounds, residual reported."""
    p = params.with_overrides({"load.mass_kg": 20.0})
    res = analyze(static_pose(90.0), p)
    rec = res.recruitment
    assert rec.status[0] == INFEASIBLE and rec.method[0] == "best-effort"
    assert rec.residual_norm_Nm[0] > 1.0
    assert np.all(rec.F[0] >= 0) and np.all(rec.F[0] <= p.f_max_N + 1e-9)
    # best effort: no bounded F comes closer to the required moment
    from scipy.optimize import lsq_linear

    fit = lsq_linear(res.B[0], res.M[0], bounds=(p.f_min_vector_N, p.f_max_N))
    assert rec.residual_norm_Nm[0] == pytest.approx(np.linalg.norm(fit.fun), rel=1e-6)


def test_impossible_moment_direction_is_infeasible():
    """A moment opposite to every muscle's (all pull one way) cannot be produced: infeasible."""
    A = np.zeros((1, 3, 6))
    A[0, 0, :] = 0.02  # every muscle makes +x moment
    rec = recruit(A, np.array([[-1.0, 0.0, 0.0]]), np.ones(6), np.zeros(6), np.full(6, 100.0))
    assert rec.status[0] == INFEASIBLE
    assert rec.F[0] == pytest.approx(np.zeros(6))
    assert rec.residual_norm_Nm[0] == pytest.approx(1.0)


def test_feasible_problems_are_never_reported_infeasible(params):
    """Static poses 5..150 deg without load are all solved (status 'solved')."""
    for elev in np.arange(5.0, 151.0, 5.0):
        assert analyze(static_pose(elev), params).status[0] == SOLVED


def test_degenerate_frames_are_exact(params):
    """Degenerate frames (SC and IS inactive, about 136-140 deg) are solved exactly.

    The deltoid heads share one insertion, so the active muscles' moments span only a plane and
    the multipliers are not unique; those frames still equal the direct QP to 1e-6 N.
    """
    params = params.with_overrides(PRESETS["textbook-rhythm"].overrides)  # k = 1/3: frames >100 deg
    res = analyze(builtin_motion("slow-abduction", 400), params)
    n = params.muscle_names
    e = res.motion.elevation_deg()
    deg = (res.F[:, n.index("SC")] < 1e-9) & (res.F[:, n.index("IS")] < 1e-9) & (e > 100)
    assert deg.sum() >= 3
    active = res.B[deg][:, :, [n.index(m) for m in ("MD", "AD", "PD")]]
    assert np.all(np.linalg.matrix_rank(active, tol=1e-9) == 2)
    assert np.all(res.status[deg] == SOLVED)
    A, b, e_, lo, hi = _problem(res)
    F_ref, ok = reference_qp(A[deg], b[deg], e_, lo, hi)
    assert ok.all()
    assert np.max(np.abs(res.F[deg] - F_ref)) < 1e-6


def test_least_violation_matches_bounded_least_squares():
    """The least moment violation (facet candidates, else BVLS) equals SciPy's BVLS residual."""
    from scipy.optimize import lsq_linear

    from shoulder_pin.solve.least_violation import least_violation

    rng = np.random.default_rng(21)
    n, m = 60, 6
    A = rng.normal(scale=0.02, size=(n, 3, m))
    lo, hi = np.zeros(m), rng.uniform(100, 600, m)
    b = rng.normal(scale=40.0, size=(n, 3))  # mostly out of reach
    F, _ = least_violation(A, b, np.tile(lo, (n, 1)), np.tile(hi, (n, 1)))
    for k in range(n):
        ref = lsq_linear(A[k], b[k], bounds=(lo, hi), method="bvls", tol=1e-14)
        ours = np.linalg.norm(A[k] @ F[k] - b[k])
        assert ours == pytest.approx(np.linalg.norm(ref.fun), rel=1e-9, abs=1e-12)
        assert np.all(F[k] >= lo - 1e-12) and np.all(F[k] <= hi + 1e-9)
