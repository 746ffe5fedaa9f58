"""Shortest path of a muscle over a sphere centred on the joint (pure NumPy, vectorized).

The path from an origin O to an insertion I over a sphere of radius r centred at 0 is either the
straight segment, when that segment does not enter the sphere, or two tangent segments joined by a
great-circle arc in the plane through O, I and the centre: its length is

    L = sqrt(|O|^2 - r^2) + sqrt(|I|^2 - r^2) + r (gamma - acos(r/|O|) - acos(r/|I|)),

with gamma the angle from O to I about the plane normal. The straight segment is taken when that
arc angle is <= 0.

The path is the shortest one at every sample, whatever the neighbouring frames do: a frictionless
cable on the longer arc is in unstable equilibrium and slips to the short side, and the paper,
OpenSim and other tools compute the shortest path. Where O, I and the centre are collinear with the
centre between them (gamma = pi), every plane through the line gives the same, shortest, length:
that is the only place where the choice of plane is free. Along a sequence of frames
(``continuous_axis``) such a tie is broken by the neighbouring frame's plane, so that the normal,
the tangent points and the moment arms at the collinear frame are continuous with a neighbour; a
single pose takes the fixed, documented plane closest to ``fallback_normal``. Passing through a
collinear pose the length is continuous and the path changes side (its moment arm jumps), as the
shortest path must.

All inputs broadcast: points of shape (..., 3) and radii of shape (...).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shoulder_pin.errors import WrappingError

COLLINEAR_TOL = 1e-9
"""|sin(gamma)| below which O, I and the centre count as collinear (the plane is undefined)."""

DEFAULT_FALLBACK_NORMAL = np.array([1.0, 0.0, 0.0])
"""Preferred plane normal at an exactly collinear pose (then z if parallel to the origin)."""


@dataclasses.dataclass(frozen=True, eq=False)
class WrapState:
    """What the tie-breaking rule needs from the frame before a chunk of frames.

    Attributes:
        normal: the previous frame's plane normal, shape (..., 3).
        wrapped: whether the previous frame's path touched the sphere, shape (...).
    """

    normal: np.ndarray
    wrapped: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class SphereWrap:
    """The path of a muscle over its sphere, for every sample of the broadcast shape (...).

    Attributes:
        origin: O, shape (..., 3) [m].
        insertion: I, shape (..., 3) [m].
        radius: r, shape (...) [m].
        length: path length, shape (...) [m].
        wrapped: True where the path touches the sphere, shape (...).
        normal: unit normal of the path's plane (the arc turns positively about it), (..., 3).
        tangent_origin: where the path leaves the sphere towards O; the insertion where the path
            is straight, shape (..., 3) [m].
        tangent_insertion: where the path meets the sphere coming from I; the insertion where the
            path is straight, shape (..., 3) [m].
        arc_angle: angle of the great-circle arc, 0 where not wrapped, shape (...) [rad].
        direction_insertion: unit vector from I along the path (pull on the insertion), (..., 3).
        direction_origin: unit vector from the origin-side contact towards O (the direction of the
            muscle's net force on the bone that carries the sphere), shape (..., 3).
    """

    origin: np.ndarray
    insertion: np.ndarray
    radius: np.ndarray
    length: np.ndarray
    wrapped: np.ndarray
    normal: np.ndarray
    tangent_origin: np.ndarray
    tangent_insertion: np.ndarray
    arc_angle: np.ndarray
    direction_insertion: np.ndarray
    direction_origin: np.ndarray

    def end_state(self, axis: int = 0) -> WrapState:
        """The state at the last sample along ``axis``, to continue the sequence in another call.

        Pass it as ``previous`` to :func:`wrap_sphere` on the next chunk of frames: the result
        is then the same as one call on all frames (a collinear first frame takes its plane from
        the previous chunk's last frame).
        """
        return WrapState(
            normal=np.take(self.normal, -1, axis=axis % self.length.ndim),
            wrapped=np.take(self.wrapped, -1, axis=axis % self.length.ndim),
        )

    def moment_at_insertion(self) -> np.ndarray:
        """I x d_I: moment about the centre per unit tension, at the insertion, (..., 3) [m]."""
        return np.cross(self.insertion, self.direction_insertion)

    def moment_at_origin_tangent(self) -> np.ndarray:
        """T_O x d_O: the same moment computed at the origin-side contact point (..., 3) [m]."""
        contact = np.where(self.wrapped[..., None], self.tangent_origin, self.insertion)
        return np.cross(contact, self.direction_origin)

    def points(self, n_arc: int = 16) -> np.ndarray:
        """Polyline of the path from origin to insertion, shape (..., n_arc + 2, 3) [m].

        The arc is sampled at ``n_arc`` points from the origin-side tangent point to the
        insertion-side one; where the path is straight those points lie on the segment.
        """
        s = np.linspace(0.0, 1.0, n_arc)
        r = self.radius[..., None, None]
        u0 = self.tangent_origin / self.radius[..., None]
        v0 = np.cross(self.normal, u0)
        ang = self.arc_angle[..., None] * s  # (..., n_arc)
        arc = r * (
            u0[..., None, :] * np.cos(ang)[..., None] + v0[..., None, :] * np.sin(ang)[..., None]
        )
        line = self.origin[..., None, :] + (self.insertion - self.origin)[..., None, :] * s[:, None]
        mid = np.where(self.wrapped[..., None, None], arc, line)
        return np.concatenate(
            [self.origin[..., None, :], mid, self.insertion[..., None, :]], axis=-2
        )


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _rotate_in_plane(u: np.ndarray, n: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotate unit vectors u (perpendicular to n) by ``angle`` about n."""
    return u * np.cos(angle)[..., None] + np.cross(n, u) * np.sin(angle)[..., None]


def _fallback_normal(u_origin: np.ndarray, preferred: np.ndarray) -> np.ndarray:
    """Unit normal perpendicular to u_origin, closest to ``preferred`` (else to z)."""
    pref = np.broadcast_to(preferred, u_origin.shape)
    n = pref - np.sum(pref * u_origin, -1, keepdims=True) * u_origin
    alt = np.array([0.0, 0.0, 1.0]) - u_origin[..., 2:3] * u_origin
    weak = np.linalg.norm(n, axis=-1, keepdims=True) < 1e-6
    return _unit(np.where(weak, alt, n))


def _project_normal(
    neighbour: np.ndarray, u_origin: np.ndarray, fallback: np.ndarray
) -> np.ndarray:
    """The unit normal perpendicular to u_origin closest to ``neighbour`` (else ``fallback``)."""
    n = neighbour - np.sum(neighbour * u_origin, -1, keepdims=True) * u_origin
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(norm > 1e-6, n / np.where(norm > 0.0, norm, 1.0), fallback)


def _break_ties(
    n: np.ndarray,
    collinear: np.ndarray,
    u_origin: np.ndarray,
    axis: int,
    previous_normal: np.ndarray | None,
) -> np.ndarray:
    """Normals of the collinear frames taken from their neighbours along ``axis``.

    At a collinear frame every plane through the line is a shortest path (a tie): take the plane
    closest to the previous frame's (already chosen) plane, or to ``previous_normal`` for the
    first frame; a sequence that starts collinear takes the first later frame that is not. Other
    frames keep their own (shortest-path) normal. One pass over the frames that are collinear.
    """
    n = np.moveaxis(n.copy(), axis, 0)
    col = np.moveaxis(collinear, axis, 0)
    uo = np.moveaxis(u_origin, axis, 0)
    for k in np.flatnonzero(col.reshape(col.shape[0], -1).any(axis=1)):
        sel = col[k]
        if k > 0:
            neighbour = n[k - 1][sel]
        elif previous_normal is not None:
            neighbour = np.broadcast_to(previous_normal, n.shape[1:])[sel]
        else:  # the first later frame that is not collinear (its own normal), if any
            later = ~col
            first = np.argmax(later, axis=0)
            found = later.any(axis=0)
            ahead = np.take_along_axis(n, first[None, ..., None], axis=0)[0]
            neighbour = np.where(found[..., None], ahead, n[0])[sel]
        n[k][sel] = _project_normal(neighbour, uo[k][sel], n[k][sel])
    return np.moveaxis(n, 0, axis)


def wrap_sphere(
    origin: np.ndarray,
    insertion: np.ndarray,
    radius: np.ndarray | float,
    *,
    continuous_axis: int | None = None,
    fallback_normal: np.ndarray = DEFAULT_FALLBACK_NORMAL,
    names: tuple[str, ...] | None = None,
    previous: WrapState | None = None,
) -> SphereWrap:
    """Shortest path from ``origin`` to ``insertion`` over a sphere of ``radius`` centred at 0.

    Args:
        origin: O, shape (..., 3) [m], in any frame whose origin is the sphere's centre.
        insertion: I, shape (..., 3) [m], same frame.
        radius: r, shape broadcastable to (...) [m].
        continuous_axis: the axis of (...) that is a sequence of frames in time; at a collinear
            frame (a tie between planes) the plane is then taken from the neighbouring frame.
            The path is the shortest at every sample either way; None treats every sample alone.
        fallback_normal: the preferred plane normal where O, I and the centre are exactly
            collinear and no neighbouring frame decides.
        names: labels of the last axis of (...) (muscle names), used in error messages.
        previous: with ``continuous_axis``, the state of the frame just before the first one
            (:meth:`SphereWrap.end_state` of the previous chunk); None starts a new sequence
            (a collinear first frame then takes the plane of the first later frame that is not).

    Returns:
        The paths, as a :class:`SphereWrap`.

    Raises:
        WrappingError: a point lies inside (or on) its sphere, or is not finite.
    """
    O = np.asarray(origin, dtype=float)
    I = np.asarray(insertion, dtype=float)
    shape = np.broadcast_shapes(O.shape[:-1], I.shape[:-1], np.shape(radius))
    O = np.broadcast_to(O, (*shape, 3))
    I = np.broadcast_to(I, (*shape, 3))
    r = np.broadcast_to(np.asarray(radius, dtype=float), shape)
    a = np.linalg.norm(O, axis=-1)
    b = np.linalg.norm(I, axis=-1)
    for label, dist, pts in (("origin", a, O), ("insertion", b, I)):
        bad = ~(dist > r) | ~np.all(np.isfinite(pts), axis=-1) | ~np.isfinite(r) | ~(r > 0)
        if bad.any():
            where = tuple(int(i) for i in np.argwhere(bad)[0])
            who = f" of muscle {names[where[-1]]}" if names and len(where) else ""
            raise WrappingError(
                f"the {label}{who} at sample {where} is {dist[where]:.6g} m from the sphere"
                f" centre, not outside its sphere of radius {r[where]:.6g} m"
                " (points must lie outside their wrapping sphere, radius > 0, all finite)"
            )
    uo = O / a[..., None]
    ui = I / b[..., None]
    cross = np.cross(uo, ui)
    sin_g = np.linalg.norm(cross, axis=-1)
    cos_g = np.sum(uo * ui, -1)
    collinear = sin_g < COLLINEAR_TOL
    safe = np.where(collinear[..., None], 1.0, sin_g[..., None])
    n = np.where(collinear[..., None], _fallback_normal(uo, fallback_normal), cross / safe)
    alpha_o = np.arccos(r / a)
    alpha_i = np.arccos(r / b)
    # The angle from O to I about the raw normal, in [0, pi]. Not from n . cross: at a collinear
    # pose the fallback normal is perpendicular to a cross product of rounding size, whose sign
    # would make an antipodal pose -pi (a straight path through the sphere).
    gamma = np.arctan2(sin_g, cos_g)
    wrapped = gamma - alpha_o - alpha_i > 0.0
    if continuous_axis is not None and shape and collinear.any():
        ax = continuous_axis % len(shape)
        n = _break_ties(n, collinear, uo, ax, None if previous is None else previous.normal)
    arc = np.where(wrapped, gamma - alpha_o - alpha_i, 0.0)
    t_o = r[..., None] * _rotate_in_plane(uo, n, alpha_o)
    t_i = r[..., None] * _rotate_in_plane(ui, n, -alpha_i)
    seg_o = np.sqrt(a**2 - r**2)
    seg_i = np.sqrt(b**2 - r**2)
    straight = np.linalg.norm(I - O, axis=-1)
    length = np.where(wrapped, seg_o + seg_i + r * arc, straight)
    straight_dir = (O - I) / np.where(straight > 0, straight, 1.0)[..., None]
    d_ins = np.where(wrapped[..., None], (t_i - I) / seg_i[..., None], straight_dir)
    d_org = np.where(wrapped[..., None], (O - t_o) / seg_o[..., None], straight_dir)
    t_o = np.where(wrapped[..., None], t_o, I)
    t_i = np.where(wrapped[..., None], t_i, I)
    return SphereWrap(
        origin=O,
        insertion=I,
        radius=r,
        length=length,
        wrapped=wrapped,
        normal=n,
        tangent_origin=t_o,
        tangent_insertion=t_i,
        arc_angle=arc,
        direction_insertion=d_ins,
        direction_origin=d_org,
    )
