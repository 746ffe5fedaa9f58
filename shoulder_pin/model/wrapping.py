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


def _check_outside(label, dist, pts, r, names, start, shape, order) -> None:
    """Raise WrappingError naming the first sample where a point is not outside its sphere.

    ``dist``, ``pts`` (component first) and ``r`` are a block of the flattened samples that
    starts at flat index ``start`` of the samples flattened in the axis order ``order``.
    """
    bad = ~(dist > r) | ~(dist < np.inf) | ~(r > 0) | ~(r < np.inf)
    if not bad.any():
        return
    bad = bad | ~np.all(np.isfinite(pts), axis=0)
    k = int(np.argmax(bad))
    flat = np.unravel_index(start + k, tuple(shape[ax] for ax in order)) if shape else ()
    where = tuple(int(flat[order.index(ax)]) for ax in range(len(shape)))
    who = f" of muscle {names[where[-1]]}" if names and len(where) else ""
    raise WrappingError(
        f"the {label}{who} at sample {where} is {dist[k]:.6g} m from the sphere"
        f" centre, not outside its sphere of radius {r[k]:.6g} m"
        " (points must lie outside their wrapping sphere, radius > 0, all finite)"
    )


BLOCK = 4096
"""Samples computed together: the temporaries of a block stay in the processor's cache."""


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

    Computed component by component (x, y and z as separate contiguous arrays, no temporary of
    shape (..., 3)), in blocks of :data:`BLOCK` samples that stay in the cache; the vector
    attributes of the result are (..., 3) views of component-first buffers.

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
    O_in = np.asarray(origin, dtype=float)
    I_in = np.asarray(insertion, dtype=float)
    shape = np.broadcast_shapes(O_in.shape[:-1], I_in.shape[:-1], np.shape(radius))
    size = int(np.prod(shape))
    # Flatten the samples in the origins' memory order (free for component-first buffers).
    O3 = np.moveaxis(np.broadcast_to(O_in, (*shape, 3)), -1, 0)
    order = sorted(range(len(shape)), key=lambda ax: -abs(O3.strides[ax + 1]))
    perm = (0, *(ax + 1 for ax in order))
    O = O3.transpose(perm).reshape(3, size)
    I = np.moveaxis(np.broadcast_to(I_in, (*shape, 3)), -1, 0).transpose(perm).reshape(3, size)
    r_full = np.broadcast_to(np.asarray(radius, dtype=float), shape)
    r = r_full.transpose(order).reshape(size)
    flat_shape = tuple(shape[ax] for ax in order)
    back = tuple(np.argsort(order))
    out = _Buffers.empty(size)
    fallback = np.asarray(fallback_normal, dtype=float)

    def samples(buf: np.ndarray) -> np.ndarray:  # flat samples back to the sample shape
        return buf.reshape(flat_shape).transpose(back)

    def vec(buf: np.ndarray) -> np.ndarray:
        return np.moveaxis(
            buf.reshape(3, *flat_shape).transpose((0, *(a + 1 for a in back))), 0, -1
        )

    for start in range(0, size, BLOCK):
        sl = slice(start, min(start + BLOCK, size))
        _wrap_block(O[:, sl], I[:, sl], r[sl], out, sl, fallback, names, shape, order)
    if continuous_axis is not None and shape and out.collinear.any():
        # A tie (every plane through the line is shortest): the neighbouring frame's plane.
        uo = O * (1.0 / np.sqrt(np.sum(O * O, axis=0)))
        n = _break_ties(
            vec(out.n),
            samples(out.collinear),
            vec(uo),
            continuous_axis % len(shape),
            None if previous is None else previous.normal,
        )
        idx = np.flatnonzero(out.collinear)
        out.n[:, idx] = np.moveaxis(n, -1, 0).transpose(perm).reshape(3, size)[:, idx]
        _tangents(O[:, idx], I[:, idx], r[idx], uo[:, idx], out, idx)
    return SphereWrap(
        origin=np.broadcast_to(O_in, (*shape, 3)),
        insertion=np.broadcast_to(I_in, (*shape, 3)),
        radius=r_full,
        length=samples(out.length),
        wrapped=samples(out.wrapped),
        normal=vec(out.n),
        tangent_origin=vec(out.t_o),
        tangent_insertion=vec(out.t_i),
        arc_angle=samples(out.arc),
        direction_insertion=vec(out.d_ins),
        direction_origin=vec(out.d_org),
    )


@dataclasses.dataclass(frozen=True, eq=False)
class _Buffers:
    """The outputs of :func:`wrap_sphere` over the flattened samples (vectors component first)."""

    n: np.ndarray
    t_o: np.ndarray
    t_i: np.ndarray
    d_ins: np.ndarray
    d_org: np.ndarray
    length: np.ndarray
    arc: np.ndarray
    wrapped: np.ndarray
    collinear: np.ndarray

    @classmethod
    def empty(cls, size: int) -> _Buffers:
        vectors = [np.empty((3, size)) for _ in range(5)]
        scalars = [np.empty(size), np.empty(size)]
        flags = [np.empty(size, dtype=bool), np.empty(size, dtype=bool)]
        return cls(*vectors, *scalars, *flags)


def _wrap_block(O, I, r, out, sl, fallback, names, shape, order) -> None:
    """Fill ``out`` at the samples ``sl`` (a block): plane, arc, wrap state, tangents, length."""
    ox, oy, oz = O
    ix, iy, iz = I
    a = np.sqrt(ox * ox + oy * oy + oz * oz)
    b = np.sqrt(ix * ix + iy * iy + iz * iz)
    _check_outside("origin", a, O, r, names, sl.start, shape, order)
    _check_outside("insertion", b, I, r, names, sl.start, shape, order)
    inv_a, inv_b = 1.0 / a, 1.0 / b
    uo = O * inv_a
    ui = I * inv_b
    c = cross_rows(uo, ui)
    sin_g = np.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])
    cos_g = uo[0] * ui[0] + uo[1] * ui[1] + uo[2] * ui[2]
    collinear = sin_g < COLLINEAR_TOL
    out.collinear[sl] = collinear
    np.multiply(c, 1.0 / np.where(collinear, 1.0, sin_g), out=out.n[:, sl])
    if collinear.any():  # the fallback plane (the caller may then take a neighbour's)
        k = np.flatnonzero(collinear)
        n_fb = _fallback_normal(np.moveaxis(uo[:, k], 0, -1), fallback)
        out.n[:, sl.start + k] = np.moveaxis(n_fb, -1, 0)
    # The angle from O to I about the raw normal, in [0, pi]. Not from n . cross: at a collinear
    # pose the fallback normal is perpendicular to a cross product of rounding size, whose sign
    # would make an antipodal pose -pi (a straight path through the sphere).
    arc = np.arctan2(sin_g, cos_g) - np.arccos(r * inv_a) - np.arccos(r * inv_b)
    wrapped = arc > 0.0
    out.wrapped[sl] = wrapped
    out.arc[sl] = np.where(wrapped, arc, 0.0)
    _tangents(O, I, r, uo, out, sl, ui=ui, norms=(a, b, inv_a, inv_b))


def _tangents(O, I, r, uo, out, at, ui=None, norms=None) -> None:
    """Tangent points, directions and length at the samples ``at`` (slice or indices) of ``out``.

    Needs the plane normal, the arc and the wrap state already in ``out`` at those samples.
    """
    if norms is None:
        a, b = np.sqrt(np.sum(O * O, axis=0)), np.sqrt(np.sum(I * I, axis=0))
        norms = (a, b, 1.0 / a, 1.0 / b)
    a, b, inv_a, inv_b = norms
    ui = I * inv_b if ui is None else ui
    n, wrapped, r2 = out.n[:, at], out.wrapped[at], r * r
    seg_o = np.sqrt(a * a - r2)
    seg_i = np.sqrt(b * b - r2)
    # u rotated in the plane by +-alpha: cos(alpha) = r / |P|, sin(alpha) = seg / |P|.
    wo = cross_rows(n, uo) * (seg_o * inv_a)
    wi = cross_rows(n, ui) * (seg_i * inv_b)
    d = O - I
    straight = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    straight_dir = d / np.where(straight > 0, straight, 1.0)
    t_o = r * (uo * (r * inv_a) + wo)
    t_i = r * (ui * (r * inv_b) - wi)
    out.d_ins[:, at] = np.where(wrapped, (t_i - I) / np.where(wrapped, seg_i, 1.0), straight_dir)
    out.d_org[:, at] = np.where(wrapped, (O - t_o) / np.where(wrapped, seg_o, 1.0), straight_dir)
    out.t_o[:, at] = np.where(wrapped, t_o, I)
    out.t_i[:, at] = np.where(wrapped, t_i, I)
    out.length[at] = np.where(wrapped, seg_o + seg_i + r * out.arc[at], straight)


def cross_rows(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The cross products u x v of component-first arrays (3, ...)."""
    return np.stack(
        [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    )


def matvec_rows(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """M v for component-first arrays: M (3, 3, ...) and v (3, ...), broadcast; shape (3, ...).

    Written as sums of products of the components (no einsum over the short axes), so that with
    frames last the inner loops run over the frames.
    """
    out = np.empty((3, *np.broadcast_shapes(M.shape[2:], v.shape[1:])))
    for i in range(3):
        np.multiply(M[i, 0], v[0], out=out[i])
        out[i] += M[i, 1] * v[1]
        out[i] += M[i, 2] * v[2]
    return out
