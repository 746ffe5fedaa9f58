"""Property-based tests (hypothesis): wrapping over random geometry, W = -dL/dq, recruitment.

Bounds on the wrapped length that hold for every geometry (r: radius, a = |O|, b = |I|, gamma:
the angle between O and I seen from the centre):

- L >= |I - O|: no path is shorter than the straight segment.
- L >= r gamma: radial projection onto the sphere shortens every curve outside the ball, and the
  projection of the path joins the projections of O and I, so it is at least their great-circle
  distance.
- L <= (a - r) + r gamma + (b - r): the path radially in, along the great circle, radially out is
  admissible, so the shortest path is no longer.
- Wrapped: L >= sqrt(a^2 - r^2) + sqrt(b^2 - r^2) (the two tangent segments, arc >= 0). This does
  not hold for a straight path (O and I close together, far from the sphere).
- Straight: the segment does not enter the sphere; wrapped: it would.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from reference import assert_matches_reference, reference_qp
from reference_paths import shortest_length

from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.wrapping import wrap_sphere
from shoulder_pin.solve.recruitment import SOLVED, recruit

unit_component = st.floats(-1.0, 1.0, allow_nan=False)
direction = st.tuples(unit_component, unit_component, unit_component).filter(
    lambda v: float(np.linalg.norm(v)) > 1e-3
)
radius = st.floats(0.005, 0.05)
clearance = st.floats(1e-6, 5.0)  # distance from the centre = r (1 + clearance)


def _point(d, r: float, c: float) -> np.ndarray:
    v = np.array(d, dtype=float)
    return v / np.linalg.norm(v) * r * (1.0 + c)


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    return float(np.arctan2(np.linalg.norm(np.cross(u, v)), np.dot(u, v)))


def _segment_distance_to_centre(O: np.ndarray, I: np.ndarray) -> float:
    d = I - O
    t = np.clip(-np.dot(O, d) / max(np.dot(d, d), 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(O + t * d))


@settings(deadline=None, max_examples=300)
@given(direction, direction, radius, clearance, clearance, st.booleans())
def test_wrapping_is_finite_and_within_its_bounds(do, di, r, co, ci, antipodal):
    """Over random geometry: no NaN, and the length satisfies every true bound (module doc)."""
    O = _point(do, r, co)
    I = -_point(do, r, ci) if antipodal else _point(di, r, ci)  # also exactly collinear poses
    w = wrap_sphere(O, I, r)
    fields = (w.length, w.normal, w.tangent_origin, w.tangent_insertion, w.arc_angle)
    assert all(np.all(np.isfinite(f)) for f in fields)
    assert all(np.all(np.isfinite(f)) for f in (w.direction_insertion, w.direction_origin))
    L, a, b = float(w.length), float(np.linalg.norm(O)), float(np.linalg.norm(I))
    gamma = _angle(O, I)
    tol = 1e-12 + 1e-9 * (a + b)
    assert L >= np.linalg.norm(I - O) - tol
    assert L >= r * gamma - tol
    assert L <= (a - r) + r * gamma + (b - r) + tol
    if np.linalg.norm(I - O) > 1e-9 * r:  # a zero-length muscle has no direction
        assert np.isclose(np.linalg.norm(w.direction_insertion), 1.0)
        assert np.isclose(np.linalg.norm(w.direction_origin), 1.0)
    if w.wrapped:
        assert L >= np.sqrt(a * a - r * r) + np.sqrt(b * b - r * r) - tol
        for t, p in ((w.tangent_origin, O), (w.tangent_insertion, I)):
            assert np.isclose(np.linalg.norm(t), r, rtol=1e-9)  # on the sphere
            assert abs(np.dot(t, p - t)) <= 1e-9 * r * np.linalg.norm(p)  # tangent
        assert _segment_distance_to_centre(O, I) <= r * (1 + 1e-9)
    else:
        assert np.isclose(L, np.linalg.norm(I - O), rtol=1e-12, atol=0.0)
        assert _segment_distance_to_centre(O, I) >= r * (1 - 1e-9)


def _rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices about a unit axis by angles, shape (n, 3, 3) (Rodrigues)."""
    k = axis / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


@settings(deadline=None, max_examples=120)
@given(
    direction,
    direction,
    direction,
    direction,
    radius,
    st.floats(0.05, 3.0),
    st.floats(0.05, 3.0),
    st.floats(-2.0, 2.0),
    st.floats(-2.0, 2.0),
    st.booleans(),
)
def test_continuous_path_is_the_shortest_at_every_frame_and_is_lipschitz(
    do, di, ao, ai, r, co, ci, turn_o, turn_i, through_collinear
):
    """Along a smooth random motion with continuous_axis: the per-frame shortest path, Lipschitz.

    Memory of earlier frames changes no length (it may only choose the plane at a tie), every
    length is at most the independent reference's (the shortest, ``reference_paths``) and at
    least it up to rounding, and |L_k - L_k-1| <= |dO| + |dI|: the shortest length is a distance,
    1-Lipschitz in each endpoint. Tolerances are relative to the lengths involved.
    """
    n = 80
    O0 = _point(do, r, 0.05 + co)
    I0 = -_point(do, r, 0.05 + ci) if through_collinear else _point(di, r, 0.05 + ci)
    s = np.linspace(0.0, 1.0, n)
    O = np.einsum("nij,j->ni", _rotation(np.array(ao), turn_o * s), O0)
    I = np.einsum("nij,j->ni", _rotation(np.array(ai), turn_i * s), I0)
    w = wrap_sphere(O, I, r, continuous_axis=0)
    assert np.all(np.isfinite(w.length)) and np.all(np.isfinite(w.normal))
    assert np.array_equal(w.length, wrap_sphere(O, I, r).length)
    scale = np.linalg.norm(O, axis=1) + np.linalg.norm(I, axis=1)  # bounds every length here
    ref = np.array([shortest_length(O[k], I[k], r) for k in range(n)])
    assert np.all(np.abs(w.length - ref) <= 1e-10 * scale)
    dL = np.abs(np.diff(w.length))
    bound = np.linalg.norm(np.diff(O, axis=0), axis=1) + np.linalg.norm(np.diff(I, axis=0), axis=1)
    assert np.all(dL <= bound + 1e-12 * scale[1:])


def _arc_margin(paths, params) -> np.ndarray:
    """Return gamma - alpha_O - alpha_I per muscle: 0 where the path grazes its sphere."""
    w = paths.wrap
    a = np.linalg.norm(w.origin, axis=-1)
    b = np.linalg.norm(w.insertion, axis=-1)
    cos_g = np.sum(w.origin * w.insertion, -1) / (a * b)
    gamma = np.arccos(np.clip(cos_g, -1.0, 1.0))
    return gamma - np.arccos(w.radius / a) - np.arccos(w.radius / b)


@settings(deadline=None, max_examples=60)
@given(st.floats(-1.5, 1.5), st.floats(-2.9, -0.02), st.floats(-1.5, 1.5))
def test_w_is_minus_dl_dq_at_random_poses(params, phi, theta, psi):
    """W = -dL/dq by central differences (scapula held still), to 1e-6 relative.

    Poses within 1e-4 rad of grazing (where L is C1 but not C2) or of the collinear pose (where
    the shortest path jumps sides) are skipped: there a finite difference is not a derivative.
    """
    q = np.array([[phi, theta, psi]])
    paths = muscle_paths(params, q, continuous=False)
    margin = _arc_margin(paths, params)
    assume(np.all(np.abs(margin) > 1e-4) and np.all(np.abs(margin) < np.pi - 1e-3))
    w = paths.wrap
    sin_g = np.linalg.norm(np.cross(w.origin, w.insertion), axis=-1)
    assume(
        np.all(
            sin_g > 1e-3 * np.linalg.norm(w.origin, axis=-1) * np.linalg.norm(w.insertion, axis=-1)
        )
    )
    W = moment_arms(paths).W[0]
    h = 1e-6
    fd = np.empty((3, params.n_muscles))
    for i in range(3):
        dq = np.zeros(3)
        dq[i] = h
        Lp = muscle_paths(params, q + dq, continuous=False, scapula_q=q).lengths_m[0]
        Lm = muscle_paths(params, q - dq, continuous=False, scapula_q=q).lengths_m[0]
        fd[i] = (Lp - Lm) / (2 * h)
    scale = np.max(np.abs(W)) + np.max(params.wrap_radii_m)
    assert np.max(np.abs(W + fd)) <= 1e-6 * scale


@settings(deadline=None, max_examples=25)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(0.0, 0.6),
    st.floats(0.0, 0.3),
    st.booleans(),
    st.sampled_from([0.0, 1.0, 2.0]),
)
def test_random_feasible_recruitment_is_solved_and_optimal(seed, p_lo, p_hi, shared, exponent):
    """Feasible by construction (b = A F*, F* bounded): solved, and F is the direct QP's optimum.

    Active lower and upper bounds in random proportions on two muscles per frame (four stay
    strictly inside their bounds, so the feasible set is not a single vertex: see
    test_single_point_feasible_set_is_solved), optionally three muscles sharing one moment arm
    (the deltoids' shared insertion: degenerate multipliers), E from each weighting.
    """
    rng = np.random.default_rng(seed)
    n, m = 12, 6
    A = rng.normal(scale=0.02, size=(n, 3, m))
    if shared:
        A[:, :, 1] = A[:, :, 0] * rng.uniform(0.5, 2.0)
        A[:, :, 2] = A[:, :, 0] * rng.uniform(0.5, 2.0)
    lo, hi = np.zeros(m), rng.uniform(100, 600, m)
    F_star = rng.uniform(0, 1, (n, m)) * hi
    F_star[rng.uniform(size=(n, m)) < p_lo] = 0.0
    at_hi = rng.uniform(size=(n, m)) < p_hi
    F_star[at_hi] = np.broadcast_to(hi, (n, m))[at_hi]
    for k in range(n):  # four muscles strictly inside their bounds
        inside = rng.permutation(m)[:4]
        F_star[k, inside] = rng.uniform(0.05, 0.95, 4) * hi[inside]
    b = np.einsum("nim,nm->ni", A, F_star)
    e = rng.uniform(5, 15, m) ** -exponent
    rec = recruit(A, b, e, lo, hi)
    solved = rec.status == SOLVED
    assert solved.all()  # degenerate ones too: the exact active-set method
    assert np.all(np.isfinite(rec.F))
    assert assert_matches_reference(A, b, e, lo, hi, rec.F, rec.status, 1e-6 * hi.max()) == n
    assert np.max(np.abs(rec.residual[solved]), initial=0.0) <= 1e-6


def test_single_point_feasible_set_is_solved():
    """A feasible set reduced to one point (3 forces at bounds, 3 free): reported solved."""
    rng = np.random.default_rng(1)
    n, m = 12, 6
    A = rng.normal(scale=0.02, size=(n, 3, m))
    lo, hi = np.zeros(m), rng.uniform(100, 600, m)
    F_star = rng.uniform(0, 1, (n, m)) * hi
    F_star[rng.uniform(size=(n, m)) < 0.5] = 0.0
    at_hi = rng.uniform(size=(n, m)) < 0.25
    F_star[at_hi] = np.broadcast_to(hi, (n, m))[at_hi]
    b = np.einsum("nim,nm->ni", A, F_star)
    rec = recruit(A[2:4], b[2:4], np.ones(m), lo, hi)
    F_ref, _ = reference_qp(A[2:4], b[2:4], np.ones(m), lo, hi)
    assert np.max(np.abs(rec.F - F_ref)) < 1e-6 * hi.max()
    assert np.all(rec.status == SOLVED)
