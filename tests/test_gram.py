"""The batched Gram solve of the engine's faces (c x c, c != 3): LU where well conditioned."""

from __future__ import annotations

import numpy as np

from shoulder_pin.solve.linalg import solve_gram


def test_gram_solve_is_the_min_norm_solution_with_the_right_rank():
    """For 4 x 4 to 6 x 6 Gram matrices, full rank or not, w is pinv(K) d and the rank is K's."""
    rng = np.random.default_rng(3)
    for c in (4, 5, 6):
        K, d, ranks = [], [], []
        for j in range(300):
            r = c if j % 3 else int(rng.integers(1, c))  # every third one rank-deficient
            X = rng.normal(size=(c, r)) * rng.uniform(0.1, 10.0)
            K.append(X @ X.T)
            d.append(K[-1] @ rng.normal(size=c))  # in the range of K: K w = d is consistent
            ranks.append(r)
        K, d = np.array(K), np.array(d)
        w, rank, _ = solve_gram(K, d)
        assert np.array_equal(rank, ranks)
        ref = np.einsum("nij,nj->ni", np.linalg.pinv(K, rcond=1e-10, hermitian=True), d)
        scale = np.max(np.abs(ref), axis=1, keepdims=True)
        assert np.all(np.abs(w - ref) <= 1e-7 * scale)
