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
    R, sc, origins, insertions, radii, stage, angles, vec, length, arc, wrap, B, W, end_normal
):
    """Fill the outputs for every muscle i and frame j; returns the count of samples to redo.

    Frames are the inner loop (contiguous loads and stores; the loop is not vectorized by the
    compiler, each sample is computed in scalar registers). The transcendental functions are
    left to NumPy's vectorized ones, far faster than scalar calls here: ``R`` (3, 3, n) is the
    humerus rotation, ``sc`` (5, n) holds cos theta, sin and cos psi, sin and cos k theta.
    Stage 0 writes sin(gamma), cos(gamma), r/|O| and r/|I| into ``angles`` (4, m, n), which the
    caller turns into the arc angle with the NumPy path's formula (in ``arc``). Stage 1 does the
    rest, writing only what the pipeline needs (fewer streams of stores, which bound the loop's
    speed): ``vec`` (2, 3, m, n) the directions at the insertion and at the origin, ``length``
    and ``wrap`` (m, n), B and W (3, m, n), and ``end_normal`` (m, 3) the plane at the last
    frame. A sample with a point not outside its sphere, not finite, or collinear is counted
    (then nothing is used).
    """
    m, n = origins.shape[0], R.shape[2]
    bad = 0
    for i in range(m):
        r = radii[i]
        o0, o1, o2 = origins[i, 0], origins[i, 1], origins[i, 2]
        p0, p1, p2 = insertions[i, 0], insertions[i, 1], insertions[i, 2]
        for j in range(n):
            ct, sp, cp, ks, kc = sc[0, j], sc[1, j], sc[2, j], sc[3, j], sc[4, j]
            ox = o0
            oy = kc * o1 - ks * o2
            oz = ks * o1 + kc * o2
            ix = R[0, 0, j] * p0 + R[0, 1, j] * p1 + R[0, 2, j] * p2
            iy = R[1, 0, j] * p0 + R[1, 1, j] * p1 + R[1, 2, j] * p2
            iz = R[2, 0, j] * p0 + R[2, 1, j] * p1 + R[2, 2, j] * p2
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
            bad += 0 if ok else 1
            if stage == 0:
                angles[0, i, j], angles[1, i, j] = sin_g, cos_g
                angles[2, i, j], angles[3, i, j] = r * inv_a, r * inv_b
                continue
            inv_s = 1.0 / sin_g
            nx, ny, nz = cx * inv_s, cy * inv_s, cz * inv_s
            if j == n - 1:  # the plane at the last frame: the state a next chunk starts from
                end_normal[i, 0], end_normal[i, 1], end_normal[i, 2] = nx, ny, nz
            w = arc[i, j] > 0.0
            seg_o = math.sqrt(a * a - r * r)
            seg_i = math.sqrt(b * b - r * r)
            co, so = r * inv_a, seg_o * inv_a
            ci, si = r * inv_b, seg_i * inv_b
            # tangent points: u rotated by +alpha_o (origin) and -alpha_i (insertion) about n
            tox = r * (uox * co + (ny * uoz - nz * uoy) * so)
            toy = r * (uoy * co + (nz * uox - nx * uoz) * so)
            toz = r * (uoz * co + (nx * uoy - ny * uox) * so)
            tix = r * (uix * ci - (ny * uiz - nz * uiy) * si)
            tiy = r * (uiy * ci - (nz * uix - nx * uiz) * si)
            tiz = r * (uiz * ci - (nx * uiy - ny * uix) * si)
            dx, dy, dz = ox - ix, oy - iy, oz - iz
            straight = math.sqrt(dx * dx + dy * dy + dz * dz)
            inv = 1.0 / (straight if straight > 0.0 else 1.0)
            inv_i = 1.0 / (seg_i if w else 1.0)
            inv_o = 1.0 / (seg_o if w else 1.0)
            dix = (tix - ix) * inv_i if w else dx * inv
            diy = (tiy - iy) * inv_i if w else dy * inv
            diz = (tiz - iz) * inv_i if w else dz * inv
            vec[0, 0, i, j], vec[0, 1, i, j], vec[0, 2, i, j] = dix, diy, diz
            vec[1, 0, i, j] = (ox - tox) * inv_o if w else dx * inv
            vec[1, 1, i, j] = (oy - toy) * inv_o if w else dy * inv
            vec[1, 2, i, j] = (oz - toz) * inv_o if w else dz * inv
            length[i, j] = seg_o + seg_i + r * arc[i, j] if w else straight
            wrap[i, j] = w
            # moment per unit tension I x d_I (fixed frame), B = R^T m, W = P B (P = J^T)
            mx = iy * diz - iz * diy
            my = iz * dix - ix * diz
            mz = ix * diy - iy * dix
            b0 = R[0, 0, j] * mx + R[1, 0, j] * my + R[2, 0, j] * mz
            b1 = R[0, 1, j] * mx + R[1, 1, j] * my + R[2, 1, j] * mz
            b2 = R[0, 2, j] * mx + R[1, 2, j] * my + R[2, 2, j] * mz
            B[0, i, j], B[1, i, j], B[2, i, j] = b0, b1, b2
            W[0, i, j] = R[1, 0, j] * b0 + ct * b1 + R[1, 2, j] * b2  # row 1 of R is P's row 0
            W[1, i, j] = cp * b0 + sp * b2
            W[2, i, j] = b1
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
    """What the compiled kernel computes, in the NumPy path's shapes (views of its buffers).

    Attributes:
        length: path lengths, (n, m) [m]; wrapped: on the sphere, (n, m); arc: arc angle,
        (n, m) [rad]; direction_insertion, direction_origin: unit directions, (n, m, 3);
        B, W: moment arms, (n, 3, m) [m] (see :class:`~shoulder_pin.model.moment_arms.MomentArms`);
        end_normal: the plane normal of each path at the last frame, (m, 3).
    """

    length: np.ndarray
    wrapped: np.ndarray
    arc: np.ndarray
    direction_insertion: np.ndarray
    direction_origin: np.ndarray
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
    q = np.ascontiguousarray(q, dtype=float)
    n, m = q.shape[0], len(params.muscle_names)
    directions, length, arc = np.empty((2, 3, m, n)), np.empty((m, n)), np.empty((m, n))
    wrapped, B, W = np.empty((m, n), dtype=bool), np.empty((3, m, n)), np.empty((3, m, n))
    kq = params.scapular_ratio * q[:, 1]
    sc = np.stack([np.cos(q[:, 1]), np.sin(q[:, 2]), np.cos(q[:, 2]), np.sin(kq), np.cos(kq)])
    angles = np.empty((4, m, n))
    args = (
        np.ascontiguousarray(np.moveaxis(R_humerus, 0, -1)),
        sc,
        np.ascontiguousarray(params.origins_scapula_m),
        np.ascontiguousarray(params.insertions_humerus_m),
        np.ascontiguousarray(params.wrap_radii_m, dtype=float),
    )
    end_normal = np.empty((m, 3))
    outputs = (directions, length, arc, wrapped, B, W, end_normal)
    kernel = _kernel()
    if kernel(*args, 0, angles, *outputs):
        return None
    a = np.arctan2(angles[0], angles[1]) - np.arccos(angles[2]) - np.arccos(angles[3])
    np.copyto(arc, np.where(a > 0.0, a, 0.0))
    kernel(*args, 1, angles, *outputs)
    return CompiledGeometry(
        length=length.T,
        wrapped=wrapped.T,
        arc=arc.T,
        direction_insertion=directions[0].transpose(2, 1, 0),
        direction_origin=directions[1].transpose(2, 1, 0),
        B=B.transpose(2, 0, 1),
        end_normal=end_normal,
        W=W.transpose(2, 0, 1),
    )
