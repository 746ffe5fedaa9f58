"""Shortest path of a muscle over a sphere centred on the joint (pure NumPy, vectorized).

The path from an origin O to an insertion I over a sphere of radius r centred at 0 is either the
straight segment, when that segment does not enter the sphere, or two tangent segments joined by a
great-circle arc in the plane through O, I and the centre: its length is

    L = sqrt(|O|^2 - r^2) + sqrt(|I|^2 - r^2) + r (gamma - acos(r/|O|) - acos(r/|I|)),

with gamma the angle from O to I about the plane normal. The straight segment is taken when that
arc angle is <= 0.

When O, I and the centre become collinear (gamma -> pi) the plane is undefined and the shortest
path jumps from one side of the sphere to the other. Along a sequence of frames,
``continuous_axis`` keeps the side the path had (the plane normal stays continuous; past the
collinear pose the path is the longer geodesic on the same side, as a real muscle would stay on its
side of the humeral head). At an exactly collinear single pose the side is chosen by a fixed,
documented rule (the normal closest to ``fallback_normal``).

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
    """What the side-keeping rule needs from the frame before a chunk of frames.

    Attributes:
        normal: the previous frame's plane normal (after side keeping), shape (..., 3).
        wrapped: whether the previous frame's path (on its kept side) touched the sphere, (...).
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
        is then the same as one call on all frames (the side of every path is kept).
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


def _keep_side(
    sign_flip: np.ndarray,
    gamma: np.ndarray,
    alpha_sum: np.ndarray,
    axis: int,
    wrapped_before: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signs (+-1) that keep the plane normal continuous along ``axis`` while the path wraps.

    sigma_k = sigma_{k-1} * f_k where frame k-1 was wrapped on its kept side, else +1 (a straight
    path has no side to keep); f_k = sign(n_k . n_{k-1}) of the raw normals (for k = 0, against
    the previous chunk's kept normal, used when ``wrapped_before`` is given). On a kept side
    sigma = -1 the arc goes the long way, gamma' = 2 pi - gamma, and the frame is wrapped if
    gamma' > alpha_O + alpha_I: the wrap state is that of the kept side, not of the shortest path
    (else a path carried past the collinear pose would snap back when the short way unwraps).
    Where no normal flips (the usual case) sigma = 1 everywhere and nothing loops; otherwise one
    pass over the frames (vectorized over the other axes).

    Returns:
        sigma, the kept-side angle gamma' and the kept-side wrap state, all shaped like gamma.
    """
    f = np.moveaxis(sign_flip, axis, 0)
    g = np.moveaxis(gamma, axis, 0)
    al = np.moveaxis(np.broadcast_to(alpha_sum, gamma.shape), axis, 0)
    first_flip = wrapped_before is not None and bool(np.any(f[0] < 0))
    if not first_flip and not np.any(f[1:] < 0):
        return np.ones(gamma.shape), gamma, gamma - np.broadcast_to(alpha_sum, gamma.shape) > 0.0
    sigma = np.ones(g.shape)
    wrapped = np.zeros(g.shape, dtype=bool)
    for k in range(g.shape[0]):
        if k:
            sigma[k] = np.where(wrapped[k - 1], sigma[k - 1] * f[k], 1.0)
        elif wrapped_before is not None:
            sigma[0] = np.where(wrapped_before, f[0], 1.0)
        gk = np.where(sigma[k] > 0.0, g[k], 2.0 * np.pi - g[k])
        wrapped[k] = gk - al[k] > 0.0
    kept_gamma = np.where(sigma > 0.0, g, 2.0 * np.pi - g)
    return (
        np.moveaxis(sigma, 0, axis),
        np.moveaxis(kept_gamma, 0, axis),
        np.moveaxis(wrapped, 0, axis),
    )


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
        continuous_axis: the axis of (...) that is a sequence of frames in time; the path then
            keeps its side of the sphere through collinear poses. None treats every sample alone.
        fallback_normal: the preferred plane normal where O, I and the centre are exactly collinear.
        names: labels of the last axis of (...) (muscle names), used in error messages.
        previous: with ``continuous_axis``, the state of the frame just before the first one
            (:meth:`SphereWrap.end_state` of the previous chunk); None starts a new sequence.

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
    if (
        continuous_axis is not None
        and shape
        and (shape[continuous_axis] > 1 or previous is not None)
    ):
        ax = continuous_axis % len(shape)
        if previous is not None:  # the frame before: its normal is already side-kept
            n_before = np.concatenate(
                [np.expand_dims(previous.normal, ax), np.delete(n, -1, axis=ax)], axis=ax
            )
        else:
            n_before = np.roll(n, 1, axis=ax)
        flip = np.where(np.sum(n * n_before, -1) < 0.0, -1.0, 1.0)
        sigma, gamma, wrapped = _keep_side(
            flip,
            gamma,
            alpha_o + alpha_i,
            ax,
            None if previous is None else previous.wrapped,
        )
        n = n * sigma[..., None]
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
