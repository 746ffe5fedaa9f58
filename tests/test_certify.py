"""The one certifier: it accepts true optima and Farkas proofs and rejects every wrong answer."""

from __future__ import annotations

import numpy as np
import pytest
from reference import assert_same_certification

from shoulder_pin.solve import kernel
from shoulder_pin.solve.certify import certify
from shoulder_pin.solve.problem import (
    FAILED,
    INFEASIBLE,
    SOLVED,
    RecruitmentInputError,
    RecruitmentOptions,
    RecruitmentProblem,
    Status,
)
from shoulder_pin.solve.recruitment import recruit


def _problem(n=40, m=6, seed=3, with_rows=False):
    rng = np.random.default_rng(seed)
    A = rng.normal(scale=0.02, size=(n, 3, m))
    lo, hi = np.zeros(m), rng.uniform(100, 600, m)
    F_star = rng.uniform(0.1, 0.9, (n, m)) * hi
    F_star[rng.uniform(size=(n, m)) < 0.3] = 0.0
    b = np.einsum("nim,nm->ni", A, F_star)
    e = 1 / rng.uniform(5, 15, m) ** 2
    G = h = None
    if with_rows:  # two extra rows that the bounded F* meets with some slack
        G = rng.normal(size=(n, 2, m))
        h = np.einsum("npm,nm->np", G, F_star) + rng.uniform(0.0, 5.0, (n, 2))
    return RecruitmentProblem.create(A, b, e, lo, hi, G, h)


@pytest.fixture(scope="module", params=[False, True], ids=["bounds", "extra-rows"])
def solved(request):
    prob = _problem(with_rows=request.param)
    rec = recruit(prob.A, prob.b, prob.E, prob.lower, prob.upper, G=prob.G, h=prob.h)
    assert np.all(rec.status == SOLVED)
    return prob, rec


BACKENDS = ("numpy", "numba") if kernel.AVAILABLE else ("numpy",)
"""The certifier's backends (numba: the compiled one, extra ``fast``; CI installs it)."""


def _cert(prob, F, lam, eta=None, **kw):
    """Statuses from the certifier, checked identical from every backend (NumPy, numba)."""
    out = [certify(prob, F, lam, eta, options=RecruitmentOptions(kernel=k), **kw) for k in BACKENDS]
    for other in out[1:]:
        assert_same_certification(out[0], other, prob)
    return out[0].status


def test_status_is_a_string_enum():
    """Status values compare equal to their strings, and status arrays hold the strings."""
    assert Status.SOLVED == "solved" and f"{INFEASIBLE}" == "infeasible" and str(FAILED) == "failed"
    assert np.array_equal(np.array(["solved", "failed"]) == SOLVED, [True, False])


def test_the_engine_answers_pass(solved):
    """The engine's optima (with their multipliers) pass the certifier's KKT check."""
    prob, rec = solved
    eta = rec.inequality_multipliers
    assert np.all(_cert(prob, rec.F, rec.multipliers, eta) == SOLVED)


def test_an_infeasible_point_is_rejected(solved):
    """Moving F off A F = b (by far more than the tolerance) makes the frame fail."""
    prob, rec = solved
    F = rec.F + 1e-4 * prob.upper * np.where(np.arange(prob.m) % 2, 1.0, -1.0)
    F = np.clip(F, prob.lower, prob.upper)
    assert np.all(_cert(prob, F, rec.multipliers, rec.inequality_multipliers) == FAILED)


def test_a_point_outside_the_bounds_is_rejected(solved):
    """A force below its lower bound fails, even with A F = b kept by another force."""
    prob, rec = solved
    F = rec.F.copy()
    F[:, 0] = prob.lower[:, 0] - 1e-3
    assert np.all(_cert(prob, F, rec.multipliers, rec.inequality_multipliers) == FAILED)


def test_wrong_multiplier_sign_is_rejected(solved):
    """Negated multipliers fail where a bound is active (nu has the wrong sign there)."""
    prob, rec = solved
    st = _cert(prob, rec.F, -rec.multipliers, -rec.inequality_multipliers)
    active = np.any(rec.F <= prob.lower + 1e-9, axis=1) | np.any(rec.F >= prob.upper - 1e-9, axis=1)
    assert active.sum() >= 10
    assert np.all(st[active] == FAILED)


def test_a_non_stationary_point_is_rejected(solved):
    """A feasible point that is not the optimum fails with any multipliers tried."""
    prob, rec = solved
    # F0 + a null-space step keeps A F = b; stay inside the bounds where F is free.
    Q = rec.null_space
    step = Q[:, :, -1] * 1e-3 * prob.upper.max()
    F = rec.F + step
    inside = np.all((F > prob.lower) & (F < prob.upper), axis=1)
    if prob.p:
        inside &= np.all(np.einsum("npm,nm->np", prob.G, F) <= prob.h, axis=1)
    assert inside.sum() >= 5
    for lam in (rec.multipliers, np.zeros_like(rec.multipliers)):
        st = _cert(prob, F, lam, rec.inequality_multipliers)
        assert np.all(st[inside] == FAILED)


def test_farkas_certificates_prove_and_fakes_do_not():
    """A true Farkas certificate proves infeasibility; a fake one (or a feasible frame) does not."""
    A = np.zeros((2, 3, 6))
    A[:, 0, :] = 0.02  # every muscle makes +x moment
    b = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])  # first unreachable, second reachable
    prob = RecruitmentProblem.create(A, b, np.ones(6), np.zeros(6), np.full(6, 100.0))
    F = np.zeros((2, 6))
    y = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    st = _cert(prob, F, None, farkas_y=y)
    assert st[0] == INFEASIBLE and st[1] == FAILED
    fake = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # no gap: proves nothing
    assert np.all(_cert(prob, F, None, farkas_y=fake) == FAILED)
    rec = recruit(prob.A, prob.b, prob.E, prob.lower, prob.upper)
    assert list(rec.status) == [INFEASIBLE, SOLVED]
    assert np.all(np.isfinite(rec.farkas_y[0])) and np.all(np.isnan(rec.farkas_y[1]))


def test_infeasible_extra_rows_carry_a_certificate():
    """Extra rows that no bounded F meets with A F = b: infeasible, with a valid certificate."""
    prob = _problem(n=6, with_rows=False)
    G = np.tile(np.ones((1, prob.m)), (prob.n, 1, 1))  # sum F <= h
    h = 0.5 * np.abs(prob.b).max(axis=1, keepdims=True) / 0.05  # too little total force
    rec = recruit(prob.A, prob.b, prob.E, prob.lower, prob.upper, G=G, h=np.minimum(h, 1.0))
    assert np.all(rec.status == INFEASIBLE)
    full = RecruitmentProblem.create(
        prob.A, prob.b, prob.E, prob.lower, prob.upper, G, np.minimum(h, 1.0)
    )
    st = _cert(full, rec.F, None, farkas_y=rec.farkas_y, farkas_z=rec.farkas_z)
    assert np.all(st == INFEASIBLE)
    assert np.all(rec.farkas_z >= 0)


def test_bad_shapes_are_clear_errors():
    """Arrays of the wrong shape or non-finite values name the array."""
    with pytest.raises(RecruitmentInputError, match="b: shape"):
        RecruitmentProblem.create(np.zeros((2, 3, 6)), np.zeros((3, 3)), np.ones(6), 0, np.ones(6))
    with pytest.raises(RecruitmentInputError, match="E: must be positive"):
        RecruitmentProblem.create(
            np.zeros((2, 3, 6)), np.zeros((2, 3)), np.zeros(6), np.zeros(6), np.ones(6)
        )
