"""The muscle geometry compiled by numba (optional): rotations, wrapping, B and W, frame by frame.

The same equations as :func:`~shoulder_pin.model.wrapping.wrap_sphere` and
:func:`~shoulder_pin.model.moment_arms.moment_arms` (the NumPy path, which stays the reference),
fused in one loop over frames and muscles that keeps every intermediate in registers. It covers
the common case, spheres centred on the joint; :func:`muscle_geometry` returns None where it does
not apply (numba missing, an off-centre sphere) or where a frame needs the NumPy path's care: a
point inside its sphere or not finite (the NumPy path names it in its error) and a collinear pose
(whose plane the NumPy path takes from the neighbouring frame). The tests hold both paths equal.

numba comes with the ``fast`` extra (``pip install "shoulder-pin[fast]"``); without it the
package runs the NumPy path.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from shoulder_pin.model.wrapping import COLLINEAR_TOL

KERNELS: tuple[str, ...] = ("auto", "numpy", "numba")
"""``auto``: numba where installed, else NumPy; ``numpy``; ``numba`` (an error if missing)."""

_compiled: Any = None


def numba_available() -> bool:
    """Whether numba can be imported (the ``fast`` extra)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _geometry_loop(
    R,
    sc,
    origins,
    insertions,
    radii,
    origin_side,
    length,
    arc,
    c_arc,
    wrap,
    direction,
    B,
    W,
    end_normal,
):
    """Fill the outputs for every frame j and muscle i; returns the count of samples to redo.

    One pass, frames outer, so that every output is written in the order of its (frames-first)
    layout and each frame's rotation is loaded once. ``R`` (n, 3, 3) is the humerus rotation,
    ``sc`` (4, n) holds sin and cos psi, sin and cos k theta. The arc angle is written as its sine
    and cosine, arc = atan2(s, c) with gamma - (alpha_o + alpha_i) expanded, into ``arc`` (s) and
    ``c_arc`` (c); the caller takes the vectorized atan2 (a scalar one is far slower here) and
    adds r arc to ``length``. A frame is wrapped where s > 0 (the arc is in (-pi, pi)). Only the
    force side's directions are written (``origin_side``; the insertion's otherwise), with B, W
    and ``end_normal`` (m, 3) the plane at the last frame. A sample with a point not outside its
    sphere, not finite, or collinear is counted (then nothing is used).
    """
    n, m = R.shape[0], origins.shape[0]
    bad = 0
    for j in range(n):
        sp, cp, ks, kc = sc[0, j], sc[1, j], sc[2, j], sc[3, j]
        r00, r01, r02 = R[j, 0, 0], R[j, 0, 1], R[j, 0, 2]
        r10, r11, r12 = R[j, 1, 0], R[j, 1, 1], R[j, 1, 2]
        r20, r21, r22 = R[j, 2, 0], R[j, 2, 1], R[j, 2, 2]
        for i in range(m):
            r = radii[i]
            o1, o2 = origins[i, 1], origins[i, 2]
            p0, p1, p2 = insertions[i, 0], insertions[i, 1], insertions[i, 2]
            ox = origins[i, 0]
            oy = kc * o1 - ks * o2
            oz = ks * o1 + kc * o2
            ix = r00 * p0 + r01 * p1 + r02 * p2
            iy = r10 * p0 + r11 * p1 + r12 * p2
            iz = r20 * p0 + r21 * p1 + r22 * p2
            a = math.sqrt(ox * ox + oy * oy + oz * oz)
            b = math.sqrt(ix * ix + iy * iy + iz * iz)
            inv_a, inv_b = 1.0 / a, 1.0 / b
            uox, uoy, uoz = ox * inv_a, oy * inv_a, oz * inv_a
            uix, uiy, uiz = ix * inv_b, iy * inv_b, iz * inv_b
            cx = uoy * uiz - uoz * uiy
            cy = uoz * uix - uox * uiz
            cz = uox * uiy - uoy * uix
            sin_g = math.sqrt(cx * cx + cy * cy + cz * cz)
            cos_g = uox * uix + uoy * uiy + uoz * uiz
            ok = (a > r) & (b > r) & (a < math.inf) & (b < math.inf) & (sin_g >= COLLINEAR_TOL)
            if not ok:
                bad += 1
                continue
            inv_s = 1.0 / sin_g
            nx, ny, nz = cx * inv_s, cy * inv_s, cz * inv_s
            if j == n - 1:  # the plane at the last frame: the state a next chunk starts from
                end_normal[i, 0], end_normal[i, 1], end_normal[i, 2] = nx, ny, nz
            seg_o = math.sqrt(a * a - r * r)
            seg_i = math.sqrt(b * b - r * r)
            co, so = r * inv_a, seg_o * inv_a  # cos and sin of alpha_o
            ci, si = r * inv_b, seg_i * inv_b
            cb, sb = co * ci - so * si, so * ci + co * si  # cos and sin of alpha_o + alpha_i
            s = sin_g * cb - cos_g * sb  # sin(gamma - alpha_o - alpha_i)
            w = s > 0.0
            dx, dy, dz = ox - ix, oy - iy, oz - iz
            if w:
                # tangent points: u rotated by +alpha_o (origin) and -alpha_i (insertion) about n
                tox = r * (uox * co + (ny * uoz - nz * uoy) * so)
                toy = r * (uoy * co + (nz * uox - nx * uoz) * so)
                toz = r * (uoz * co + (nx * uoy - ny * uox) * so)
                tix = r * (uix * ci - (ny * uiz - nz * uiy) * si)
                tiy = r * (uiy * ci - (nz * uix - nx * uiz) * si)
                tiz = r * (uiz * ci - (nx * uiy - ny * uix) * si)
                inv_i, inv_o = 1.0 / seg_i, 1.0 / seg_o
                dix, diy, diz = (tix - ix) * inv_i, (tiy - iy) * inv_i, (tiz - iz) * inv_i
                dox, doy, doz = (ox - tox) * inv_o, (oy - toy) * inv_o, (oz - toz) * inv_o
                length[j, i] = seg_o + seg_i
                arc[j, i], c_arc[j, i] = s, cos_g * cb + sin_g * sb
            else:
                straight = math.sqrt(dx * dx + dy * dy + dz * dz)
                inv = 1.0 / (straight if straight > 0.0 else 1.0)
                dix, diy, diz = dx * inv, dy * inv, dz * inv
                dox, doy, doz = dix, diy, diz
                length[j, i] = straight
                arc[j, i], c_arc[j, i] = 0.0, 1.0
            wrap[j, i] = w
            if origin_side:
                direction[j, i, 0], direction[j, i, 1], direction[j, i, 2] = dox, doy, doz
            else:
                direction[j, i, 0], direction[j, i, 1], direction[j, i, 2] = dix, diy, diz
            # moment per unit tension I x d_I (fixed frame), B = R^T m, W = P B (P = J^T)
            mx = iy * diz - iz * diy
            my = iz * dix - ix * diz
            mz = ix * diy - iy * dix
            b0 = r00 * mx + r10 * my + r20 * mz
            b1 = r01 * mx + r11 * my + r21 * mz
            b2 = r02 * mx + r12 * my + r22 * mz
            B[j, 0, i], B[j, 1, i], B[j, 2, i] = b0, b1, b2
            W[j, 0, i] = r10 * b0 + r11 * b1 + r12 * b2  # row 1 of R is P's row 0
            W[j, 1, i] = cp * b0 + sp * b2
            W[j, 2, i] = b1
    return bad


def _kernel():
    global _compiled
    if _compiled is None:
        import numba

        _compiled = numba.njit(cache=True, nogil=True, error_model="numpy")(_geometry_loop)
    return _compiled


def use_numba(kernel: str) -> bool:
    """Whether ``kernel`` (one of :data:`KERNELS`) selects the compiled path here.

    Raises:
        ValueError: an unknown kernel, or ``"numba"`` without numba installed.
    """
    if kernel not in KERNELS:
        raise ValueError(f"kernel {kernel!r}: must be one of {', '.join(KERNELS)}")
    if kernel == "numpy":
        return False
    if numba_available():
        return True
    if kernel == "numba":
        raise ValueError(
            'kernel "numba": numba is not installed (pip install "shoulder-pin[fast]")'
        )
    return False


@dataclasses.dataclass(frozen=True, eq=False)
class CompiledGeometry:
    """What the compiled kernel computes, in the NumPy path's shapes.

    Attributes:
        length: path lengths, (n, m) [m]; wrapped: on the sphere, (n, m); arc: arc angle,
        (n, m) [rad]; side: the force side (``reaction.force_side``) whose directions are kept;
        direction: unit directions on that side, (n, m, 3) (the other side's are the NumPy
        path's, on demand); B, W: moment arms, (n, 3, m) [m] (see
        :class:`~shoulder_pin.model.moment_arms.MomentArms`); end_normal: the plane normal of each
        path at the last frame, (m, 3).
    """

    length: np.ndarray
    wrapped: np.ndarray
    arc: np.ndarray
    side: str
    direction: np.ndarray
    B: np.ndarray
    W: np.ndarray
    end_normal: np.ndarray


def muscle_geometry(params, q: np.ndarray, R_humerus: np.ndarray) -> CompiledGeometry | None:
    """The compiled geometry of every frame, or None where the NumPy path must do it.

    Args:
        params: the model (:class:`~shoulder_pin.model.parameters.ModelParameters`).
        q: humerus angles, shape (n, 3) [rad].
        R_humerus: their rotations, shape (n, 3, 3) (from
            :func:`~shoulder_pin.model.kinematics.humerus_rotation`).

    Returns:
        The geometry; None if a sphere is off-centre or some frame needs the NumPy path.
    """
    if np.any(params.wrap_centres_humerus_m):
        return None
    q = np.asarray(q, dtype=float)
    n, m = q.shape[0], len(params.muscle_names)
    length, arc, c_arc = np.empty((n, m)), np.empty((n, m)), np.empty((n, m))
    wrapped, direction = np.empty((n, m), dtype=bool), np.empty((n, m, 3))
    B, W, end_normal = np.empty((n, 3, m)), np.empty((n, 3, m)), np.empty((m, 3))
    kq = params.scapular_ratio * q[:, 1]
    sc = np.stack([np.sin(q[:, 2]), np.cos(q[:, 2]), np.sin(kq), np.cos(kq)])
    radii = np.ascontiguousarray(params.wrap_radii_m, dtype=float)
    bad = _kernel()(
        np.ascontiguousarray(R_humerus, dtype=float),
        sc,
        np.ascontiguousarray(params.origins_scapula_m),
        np.ascontiguousarray(params.insertions_humerus_m),
        radii,
        params.force_side == "origin",
        length,
        arc,
        c_arc,
        wrapped,
        direction,
        B,
        W,
        end_normal,
    )
    if bad:
        return None
    np.arctan2(arc, c_arc, out=arc)  # 0 where straight (s = 0, c = 1)
    np.multiply(arc, radii, out=c_arc)
    length += c_arc  # the wrapped length: the two segments plus r times the arc
    return CompiledGeometry(
        length=length,
        wrapped=wrapped,
        arc=arc,
        side=params.force_side,
        direction=direction,
        B=B,
        W=W,
        end_normal=end_normal,
    )
