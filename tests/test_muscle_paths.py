"""Tests of the muscle paths on motions through collinear poses: the shortest path at every frame.

At a collinear pose a muscle's origin, insertion and sphere centre line up with the centre between
them. The poses are found here (least squares on the cross product of the two directions) from the
ones reported for the anterior and posterior deltoid at k = 1/3 and their k = 1/2 counterparts,
then a straight line in (phi, theta, psi) is run through each, with the collinear pose exactly on
a frame. The reference (``reference_paths.shortest_length``) shares no code with the wrapping.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference_paths import shortest_length
from scipy.optimize import least_squares

from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.muscle_paths import insertions_fixed, muscle_paths, origins_fixed

# (k, muscle, a pose near its collinear pose [deg]): AD and PD at k = 1/3 (as reported) and 1/2.
COLLINEAR_NEAR = [
    (1.0 / 3.0, "AD", (-47.16, -47.83, -32.57)),
    (1.0 / 3.0, "PD", (28.78, -82.26, -16.51)),
    (0.5, "AD", (-50.78, -52.35, 0.62)),
    (0.5, "PD", (31.35, -104.17, -12.57)),
]
HALF_SPAN = 60  # frames each side of the collinear one
STEP_RAD = 0.01  # per frame along the line (0.57 deg in each angle's direction)
DIRECTION = np.array([0.6, 0.64, -0.48])  # a unit direction in (phi, theta, psi), transversal


def _directions(params, q, m):
    o = origins_fixed(params, q)[..., m, :]
    i = insertions_fixed(params, q)[..., m, :]
    return o / np.linalg.norm(o), i / np.linalg.norm(i)


def _collinear_pose(params, m, near_deg):
    def cross(q):
        uo, ui = _directions(params, q, m)
        return np.cross(uo, ui)

    sol = least_squares(cross, np.radians(near_deg), xtol=1e-15, ftol=1e-15, gtol=1e-15)
    uo, ui = _directions(params, sol.x, m)
    assert np.linalg.norm(np.cross(uo, ui)) < 1e-12 and np.dot(uo, ui) < 0  # centre between
    return sol.x


def _reference(params, q):
    """Shortest lengths (n, m) and W = -dL/dq (scapula held), (n, 3, m), pose by pose."""
    radii = params.wrap_radii_m

    def lengths(qh, qs):
        O, I = origins_fixed(params, qh, qs), insertions_fixed(params, qh)
        return np.array([shortest_length(O[j], I[j], radii[j]) for j in range(len(radii))])

    L = np.array([lengths(qk, qk) for qk in q])
    h = 1e-6
    W = np.zeros((len(q), 3, len(radii)))
    for k, qk in enumerate(q):
        for d in range(3):
            dq = np.zeros(3)
            dq[d] = h
            W[k, d] = -(lengths(qk + dq, qk) - lengths(qk - dq, qk)) / (2 * h)
    return L, W


@pytest.fixture(scope="module", params=COLLINEAR_NEAR, ids=lambda c: f"{c[1]}-k{c[0]:.2f}")
def through_collinear(request, params):
    k, name, near = request.param
    p = params.with_overrides({"rhythm.scapular_ratio": k})
    m = p.muscle_names.index(name)
    q_star = _collinear_pose(p, m, near)
    s = STEP_RAD * np.arange(-HALF_SPAN, HALF_SPAN + 1)
    q = q_star + s[:, None] * DIRECTION
    paths = muscle_paths(p, q, continuous=True)
    L_ref, W_ref = _reference(p, q)
    return p, m, paths, moment_arms(paths).W, L_ref, W_ref


def test_lengths_are_the_shortest_path_at_every_frame(through_collinear):
    """Before, at and beyond the collinear pose, every length equals the pose-by-pose shortest."""
    _, _, paths, _, L_ref, _ = through_collinear
    assert paths.lengths_m == pytest.approx(L_ref, rel=1e-10, abs=0.0)


def test_moment_arms_are_those_of_the_shortest_path_beyond_the_collinear_pose(through_collinear):
    """W equals -dL/dq of the shortest path at every frame but the collinear one (a kink there)."""
    _, _, _, W, _, W_ref = through_collinear
    away = np.ones(len(W), dtype=bool)
    away[HALF_SPAN] = False
    scale = float(np.max(np.abs(W_ref)))
    assert np.max(np.abs(W[away] - W_ref[away])) <= 1e-6 * scale


def test_the_path_changes_side_at_the_collinear_pose(through_collinear):
    """The muscle's moment arm jumps there: the side it wrapped on is the long way round after."""
    _, m, _, W, _, _ = through_collinear
    before, after = W[HALF_SPAN - 1, :, m], W[HALF_SPAN + 1, :, m]
    steps = np.linalg.norm(np.diff(W[:, :, m], axis=0), axis=1)
    typical = np.median(steps)
    assert np.linalg.norm(after - before) > 20 * typical


def test_moment_arm_at_the_collinear_frame_is_continuous_with_a_neighbour(through_collinear):
    """At the tie the plane is taken from the previous frame: W joins that neighbour smoothly."""
    _, m, _, W, _, _ = through_collinear
    c = HALF_SPAN
    steps = np.linalg.norm(np.diff(W[:, :, m], axis=0), axis=1)
    typical = float(np.max(np.delete(steps, [c - 1, c])))  # every step but the two at the tie
    nearest = min(
        np.linalg.norm(W[c, :, m] - W[c - 1, :, m]), np.linalg.norm(W[c, :, m] - W[c + 1, :, m])
    )
    assert nearest <= 2.0 * typical


def test_chunks_give_the_same_paths_as_one_call(through_collinear):
    """Split at the collinear frame, the second chunk takes the plane from the first's end state."""
    p, _, paths, _, _, _ = through_collinear
    q = paths.q
    first = muscle_paths(p, q[:HALF_SPAN], continuous=True)
    second = muscle_paths(p, q[HALF_SPAN:], continuous=True, previous=first.wrap.end_state())
    assert np.array_equal(second.wrap.normal, paths.wrap.normal[HALF_SPAN:])
    assert np.array_equal(second.lengths_m, paths.lengths_m[HALF_SPAN:])


def test_the_compiled_kernel_leaves_the_collinear_pose_to_the_numpy_path(through_collinear):
    """With a collinear frame in the motion, kernel="numba" gives the NumPy path's tie-breaking."""
    pytest.importorskip("numba")
    p, _, paths, _, _, _ = through_collinear
    fast = muscle_paths(p, paths.q, continuous=True, kernel="numba")
    ref = muscle_paths(p, paths.q, continuous=True, kernel="numpy")
    assert fast.compiled is None
    assert np.array_equal(fast.wrap.normal, ref.wrap.normal)
