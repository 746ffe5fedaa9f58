"""The engine's closed-form linear algebra, its two paths (auto, piqp), any number of muscles."""

from __future__ import annotations

import numpy as np
import pytest
from reference import assert_matches_reference, random_problems

from shoulder_pin.solve.linalg import null_space_basis, weighted_pseudo_inverse
from shoulder_pin.solve.recruitment import RecruitmentOptions, recruit


def test_pseudo_inverse_and_null_space_in_rank_deficient_frames():
    """Rank-deficient frames get the pseudo-inverse and null space of an SVD, closed form or not.

    Rank-2 frames (a lost equation, like the Euler form at theta = 0) and shared moment-arm
    columns: W+ equals the SVD pseudo-inverse, N spans the null space (A N = 0, N^T E N = I).
    """
    rng = np.random.default_rng(5)
    n, m = 30, 6
    A = rng.normal(size=(n, 3, m))
    A[::3, 2] = A[::3, 0] * 0.7 - A[::3, 1] * 0.2  # rank 2 (like the Euler form at theta = 0)
    A[1::3, :, 1] = A[1::3, :, 0]  # two shared columns: still rank 3
    e = rng.uniform(0.1, 2, m)
    A_plus, N, rank = weighted_pseudo_inverse(A, e)
    s = 1 / np.sqrt(e)
    ref = s[:, None] * np.linalg.pinv(A * s, rcond=1e-10)
    assert np.array_equal(rank == 2, np.arange(n) % 3 == 0)
    assert np.max(np.abs(A_plus - ref)) <= 1e-9 * np.abs(ref).max()
    for k in range(n):
        Nk = N[k][:, rank[k] :]
        assert Nk.shape[1] == m - rank[k]
        assert np.max(np.abs(A[k] @ Nk)) <= 1e-12 * np.abs(A[k]).max()
        assert Nk.T @ (e[:, None] * Nk) == pytest.approx(np.eye(m - rank[k]), abs=1e-12)
        assert np.all(N[k][:, : rank[k]] == 0.0)
    _, r = null_space_basis(A * s)
    assert np.array_equal(r, rank)


@pytest.mark.parametrize("m", [6, 12])
def test_both_paths_equal_the_reference_for_any_number_of_muscles(m):
    """Both solver paths give the same statuses and forces, equal to Clarabel's optimum.

    With 6 or 12 muscles (nothing in the engine enumerates faces or subsets): "auto" and "piqp"
    agree to 1e-6 N.
    """
    A, b, e, lo, hi = random_problems(160, m, seed=m, infeasible_every=7)
    auto = recruit(A, b, e, lo, hi)
    piqp = recruit(A, b, e, lo, hi, RecruitmentOptions(solver="piqp"))
    assert np.array_equal(auto.status, piqp.status)
    assert {"solved", "infeasible"} <= set(auto.status)
    assert np.max(np.abs(auto.F - piqp.F)) <= 1e-6
    assert assert_matches_reference(A, b, e, lo, hi, auto.F, auto.status) > 100


def test_extra_rows_match_the_reference():
    """With extra rows G F <= h (some active), solved frames equal Clarabel's optimum."""
    A, b, e, lo, hi = random_problems(60, 6, seed=11)
    rng = np.random.default_rng(12)
    G = rng.normal(size=(60, 2, 6))
    free = recruit(A, b, e, lo, hi)
    h = np.einsum("npm,nm->np", G, free.F) - rng.uniform(-1.0, 3.0, (60, 2))  # cut some optima
    rec = recruit(A, b, e, lo, hi, G=G, h=h)
    for opt in (None, RecruitmentOptions(solver="piqp")):
        other = recruit(A, b, e, lo, hi, opt, G=G, h=h)
        assert np.array_equal(other.status, rec.status)
    slack = h - np.einsum("npm,nm->np", G, rec.F)
    solved = rec.status == "solved"
    assert np.any(np.abs(slack[solved]) < 1e-9)  # some rows active
    assert np.all(slack[solved] >= -1e-9)
    assert np.all(rec.inequality_multipliers[solved] >= -1e-9)
    assert assert_matches_reference(A, b, e, lo, hi, rec.F, rec.status, G=G, h=h) > 20
