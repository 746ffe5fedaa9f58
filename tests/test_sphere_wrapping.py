"""Tests of the geodesic over a sphere: known answers, moments, continuity, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from shoulder_pin.errors import WrappingError
from shoulder_pin.model.wrapping import wrap_sphere

R = 0.03


def test_quarter_arc_known_answer():
    """O, I at 30 deg tangent angles and 150 deg apart: arc of 90 deg, L = 2 r tan30 + r pi/2."""
    a = R / np.cos(np.radians(30))
    g = np.radians(150)
    O = np.array([a, 0.0, 0.0])
    I = a * np.array([np.cos(g), np.sin(g), 0.0])
    w = wrap_sphere(O, I, R)
    assert bool(w.wrapped)
    assert float(w.arc_angle) == pytest.approx(np.pi / 2, abs=1e-14)
    assert float(w.length) == pytest.approx(2 * R * np.tan(np.radians(30)) + R * np.pi / 2)
    # tangent points lie on the sphere and the segments are tangent there
    for t, p in ((w.tangent_origin, O), (w.tangent_insertion, I)):
        assert np.linalg.norm(t) == pytest.approx(R)
        assert np.dot(t, p - t) == pytest.approx(0.0, abs=1e-15)


def test_grazing_path_equals_the_straight_segment():
    """At r sqrt(2) and 90 deg apart the segment just grazes: L = |I - O| = 2 r, arc 0."""
    a = R * np.sqrt(2)
    O, I = np.array([a, 0, 0.0]), np.array([0, a, 0.0])
    w = wrap_sphere(O, I, R)
    assert float(w.length) == pytest.approx(np.linalg.norm(I - O), rel=1e-12)
    assert float(w.length) == pytest.approx(2 * R, rel=1e-12)
    # just inside the grazing angle: wraps with a tiny arc; the length stays continuous
    eps = 1e-7
    I2 = a * np.array([-np.sin(eps), np.cos(eps), 0.0])
    w2 = wrap_sphere(O, I2, R)
    assert bool(w2.wrapped) and float(w2.arc_angle) == pytest.approx(eps, rel=1e-6)
    assert abs(float(w2.length) - float(w.length)) < 2 * a * eps


def test_straight_when_clear():
    """Points on the same side of the sphere: the straight segment, not wrapped."""
    O, I = np.array([0.05, 0.04, 0.0]), np.array([0.06, -0.02, 0.01])
    w = wrap_sphere(O, I, R)
    assert not bool(w.wrapped)
    assert float(w.length) == pytest.approx(np.linalg.norm(I - O))
    assert w.direction_insertion == pytest.approx((O - I) / np.linalg.norm(O - I))


def test_wrapped_moment_has_magnitude_r_and_is_the_same_at_both_ends():
    """Per unit tension, |moment| = r when wrapped; insertion and tangent-point moments agree."""
    rng = np.random.default_rng(11)
    O = rng.normal(size=(500, 3))
    I = rng.normal(size=(500, 3))
    O *= (R * rng.uniform(1.05, 4, 500) / np.linalg.norm(O, axis=1))[:, None]
    I *= (R * rng.uniform(1.05, 4, 500) / np.linalg.norm(I, axis=1))[:, None]
    w = wrap_sphere(O, I, R)
    assert w.wrapped.sum() > 100 and (~w.wrapped).sum() > 50
    m_i = w.moment_at_insertion()
    m_o = w.moment_at_origin_tangent()
    assert np.max(np.abs(m_i - m_o)) < 1e-15
    assert np.linalg.norm(m_i[w.wrapped], axis=1) == pytest.approx(R, rel=1e-12)
    # at the insertion-side tangent point, along the tangent: the same moment again
    t_dir = np.cross(w.normal, w.tangent_insertion / R)
    m_t = np.cross(w.tangent_insertion, -t_dir)[w.wrapped]
    assert np.max(np.abs(m_t - m_i[w.wrapped])) < 1e-15


def test_length_never_below_the_straight_line():
    """The path is never shorter than |I - O|, and never shorter than the chord."""
    rng = np.random.default_rng(5)
    O = rng.normal(size=(2000, 3)) * 0.05
    I = rng.normal(size=(2000, 3)) * 0.05
    keep = (np.linalg.norm(O, axis=1) > R * 1.001) & (np.linalg.norm(I, axis=1) > R * 1.001)
    w = wrap_sphere(O[keep], I[keep], R)
    assert np.all(w.length >= np.linalg.norm(I[keep] - O[keep], axis=1) - 1e-15)


def test_path_points_stay_outside_and_on_the_sphere_at_the_arc():
    """Drawn points start at O, end at I, and the arc samples lie on the sphere."""
    a = R / np.cos(np.radians(30))
    O = np.array([a, 0.0, 0.0])
    I = a * np.array([np.cos(2.6), np.sin(2.6), 0.0])
    w = wrap_sphere(O, I, R)
    pts = w.points(12)
    assert pts.shape == (14, 3)
    assert pts[0] == pytest.approx(O) and pts[-1] == pytest.approx(I)
    assert np.linalg.norm(pts[1:-1], axis=1) == pytest.approx(R)
    poly = np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    assert poly == pytest.approx(float(w.length), rel=1e-2)


def _through_collinear(n=401):
    """O fixed; I sweeps in the x-y plane through the antipode of O, plus a small z offset."""
    a = 2 * R
    O = np.array([a, 0.0, 0.0])
    ang = np.linspace(np.pi - 0.3, np.pi + 0.3, n)
    I = a * np.stack([np.cos(ang), np.sin(ang), np.zeros(n)], 1)
    return np.broadcast_to(O, I.shape), I


def test_shortest_path_flips_side_at_the_collinear_pose():
    """Frame by frame, the shortest path changes side at the antipode: its moment flips sign."""
    O, I = _through_collinear()
    w = wrap_sphere(O, I, R)
    m = w.moment_at_insertion()[:, 2]
    assert m[0] * m[-1] < 0


def test_continuous_path_is_the_shortest_at_every_frame_through_the_collinear_pose():
    """Along a sequence the path is the per-frame shortest one: it changes side at the antipode."""
    O, I = _through_collinear(n=400)
    w, alone = wrap_sphere(O, I, R, continuous_axis=0), wrap_sphere(O, I, R)
    assert np.array_equal(w.length, alone.length)
    assert np.array_equal(w.normal, alone.normal)  # no exactly collinear frame here
    m = w.moment_at_insertion()[:, 2]
    assert m[0] * m[-1] < 0
    dL = np.diff(w.length)
    assert dL[0] > 0 > dL[-1]  # longest at the antipode, shorter either side


def test_tie_at_an_exactly_collinear_frame_takes_the_plane_of_the_previous_frame():
    """At the antipodal frame of a sequence the plane (and moment) continue the previous frame."""
    O, I = _through_collinear(n=41)  # frame 20 is exactly antipodal: a tie between all planes
    w = wrap_sphere(O, I, R, continuous_axis=0)
    assert np.linalg.norm(np.cross(O[20], I[20])) < 1e-9 * np.linalg.norm(O[20]) ** 2
    m = w.moment_at_insertion()
    step = np.max(np.linalg.norm(np.diff(m[:20], axis=0), axis=1))
    assert np.linalg.norm(m[20] - m[19]) <= 2.0 * step
    assert np.sum(w.normal[20] * w.normal[19]) > 0.99
    alone = wrap_sphere(O, I, R)
    assert np.array_equal(w.length, alone.length)


def test_sequence_starting_at_a_collinear_frame_takes_the_plane_of_the_next_frame():
    """A tie at the first frame, with no earlier frame, is broken by the first later frame."""
    O, I = _through_collinear(n=41)
    w = wrap_sphere(O[20:], I[20:], R, continuous_axis=0)
    assert np.sum(w.normal[0] * w.normal[1]) > 0.99
    prev = wrap_sphere(
        O[20:],
        I[20:],
        R,
        continuous_axis=0,
        previous=wrap_sphere(O[:20], I[:20], R, continuous_axis=0).end_state(),
    )
    assert np.sum(prev.normal[0] * w.normal[0]) < -0.99  # the other neighbour, the other side


def test_exact_collinear_single_pose_is_deterministic():
    """At an exactly collinear pose the side is the fixed fallback, identical on every call."""
    O, I = np.array([0.06, 0.0, 0.0]), np.array([-0.06, 0.0, 0.0])
    w1, w2 = wrap_sphere(O, I, R), wrap_sphere(O, I, R)
    assert np.array_equal(w1.normal, w2.normal)
    assert np.all(np.isfinite(w1.length)) and bool(w1.wrapped)
    assert float(w1.length) == pytest.approx(
        2 * np.sqrt(0.06**2 - R**2) + R * (np.pi - 2 * np.arccos(R / 0.06))
    )


@pytest.mark.parametrize("which", ["origin", "insertion"])
def test_point_inside_its_sphere_is_an_error(which):
    """A point inside (or on) its sphere raises WrappingError naming the point and the muscle."""
    inside, outside = np.array([[0.01, 0.0, 0.0]]), np.array([[0.0, 0.1, 0.0]])
    O, I = (inside, outside) if which == "origin" else (outside, inside)
    with pytest.raises(WrappingError, match=f"{which} of muscle SS"):
        wrap_sphere(O, I, np.array([R]), names=("SS",))


def test_antipodal_pose_with_rounding_wraps():
    """O and I on opposite sides of the centre (collinear up to rounding) wrap, never go through.

    The arc angle was taken from the fallback normal dotted with a cross product of rounding
    size; its sign made gamma = -pi and the path the straight segment through the sphere.
    """
    r = 0.03125
    u = np.array([0.0, 0.21484375, 1.0]) / np.linalg.norm([0.0, 0.21484375, 1.0])
    w = wrap_sphere(u * r * 1.03125, -u * r * 2.0, r)
    assert w.wrapped
    a, b = r * 1.03125, r * 2.0
    expected = np.sqrt(a * a - r * r) + np.sqrt(b * b - r * r)
    expected += r * (np.pi - np.arccos(r / a) - np.arccos(r / b))
    assert w.length == pytest.approx(expected, rel=1e-12)


def test_continuous_path_with_origin_and_insertion_in_one_direction_does_not_loop():
    """O and I in the same direction from the centre: straight, also with continuous_axis.

    With continuous_axis the arc angle was mod(atan2(-0.0, 1), 2 pi): the path looped once
    around the sphere (0.41 m instead of 0.047 m).
    """
    r = 0.04712194337650777
    u = np.array([0.5, 1.0, 0.875]) / np.linalg.norm([0.5, 1.0, 0.875])
    O, I = np.tile(u * r * 3.05, (2, 1)), np.tile(u * r * 2.05, (2, 1))
    w = wrap_sphere(O, I, r, continuous_axis=0)
    assert not w.wrapped.any()
    assert w.length == pytest.approx([r, r], rel=1e-12)


def test_path_leaving_the_collinear_pose_is_the_shortest_and_continuous():
    """O and I start antipodal and turn apart in one plane: the short side, a Lipschitz length.

    The path used to stay on the side it had, the long way round (wrapped although the straight
    segment cleared the sphere); now each frame is the shortest path, the collinear first frame
    takes the plane of the next one, and |L_k - L_k-1| <= |dO| + |dI|.
    """
    r, n = 0.03125, 80
    s = np.linspace(0.0, 1.0, n)
    O = 2.05 * r * np.stack([np.cos(-s), np.sin(-s), 0 * s], axis=1)
    I = 2.05 * r * np.stack([np.cos(np.pi + s), np.sin(np.pi + s), 0 * s], axis=1)
    w = wrap_sphere(O, I, r, continuous_axis=0)
    assert np.array_equal(w.length, wrap_sphere(O, I, r).length)
    assert not w.wrapped[-1]  # 2 rad apart at 2.05 r: the straight segment clears the sphere
    step = np.linalg.norm(np.diff(O, axis=0), axis=1) + np.linalg.norm(np.diff(I, axis=0), axis=1)
    assert np.all(np.abs(np.diff(w.length)) <= step * (1.0 + 1e-12))
    assert np.all(np.sum(w.normal[1:] * w.normal[:-1], axis=1) > 0.99)
