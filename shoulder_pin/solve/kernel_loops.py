"""The compiled loops of the recruitment kernel (numba): :func:`sweep` and :func:`kkt_batch`.

Only :mod:`shoulder_pin.solve.kernel` calls them (it documents what they do and holds the
options, the signal handling and the fallbacks). Each is one loop over the frames without calls
to other compiled functions in it (a call costs the reference counting of its array arguments,
which was most of a frame's time), on contiguous float64 arrays. Without numba installed these
are plain Python functions that nothing calls.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba
except ImportError:  # the optional extra ``fast`` is not installed
    numba = None

AVAILABLE: bool = numba is not None
"""numba is importable, so ``kernel="auto"`` uses the compiled kernel."""

FREE, LOWER, UPPER = 0, 1, 2  # the codes of shoulder_pin.solve.linalg (a test checks)


def _jit(func):
    """numba.njit(cache=True) when numba is installed, else the plain Python function."""
    if numba is None:
        return func
    return numba.njit(cache=True, nogil=True, error_model="numpy")(func)


@_jit
def kkt_batch(A, b, E, lo, hi, F, lam, tol):
    """The certifier's KKT conditions on every frame: ok (n,), A F - b (n, k), nu (n, m).

    The compiled backend of ``certify.kkt_conditions`` for batches without extra rows, one loop
    over the frames without calls (a call per frame costs the reference counting of its array
    arguments; tests combined with &). :func:`sweep` checks its candidates with the same lines
    (a call would cost as much); this one decides, and is tested equal to the NumPy certifier.
    """
    n, k, m = A.shape
    ok = np.zeros(n, dtype=np.bool_)
    residual = np.empty((n, k))
    nu = np.empty((n, m))
    btol = tol[0]
    for j in range(n):
        F_bad = 0.0  # x * 0 is 0 for a finite x, NaN otherwise
        for i in range(m):
            F_bad += F[j, i] * 0.0
        lam_bad = 0.0
        for r in range(k):
            lam_bad += lam[j, r] * 0.0
        b_max = 0.0
        for r in range(k):
            b_max = max(b_max, abs(b[j, r]))
        res_tol = tol[1] + tol[2] * b_max
        good = (F_bad == 0.0) & (lam_bad == 0.0)
        for r in range(k):
            res = 0.0
            for i in range(m):
                res += A[j, r, i] * F[j, i]
            residual[j, r] = res - b[j, r]
            good &= abs(res - b[j, r]) <= res_tol
        g_max = 0.0
        a_max = 0.0
        for i in range(m):
            g = 2.0 * E[j, i] * F[j, i]
            at = 0.0
            for r in range(k):
                at += A[j, r, i] * lam[j, r]
            nu[j, i] = g - at
            g_max = max(g_max, abs(g))
            a_max = max(a_max, abs(at))
        stol = tol[3] * (g_max + a_max + 1e-300)
        for i in range(m):
            f, lo_i, hi_i, v = F[j, i], lo[j, i], hi[j, i], nu[j, i]
            good &= (
                (f >= lo_i - btol)
                & (f <= hi_i + btol)
                & ((f >= hi_i - btol) | (v >= -stol))
                & ((f <= lo_i + btol) | (v <= stol))
            )
        ok[j] = good
        if F_bad != 0.0:
            for r in range(k):
                residual[j, r] = np.nan
        if F_bad != 0.0 or lam_bad != 0.0:
            for i in range(m):
                nu[j, i] = np.nan
    return ok, residual, nu


@_jit
def _min_norm_eigh(a, bb, c, d, e, f, r0, r1, r2, rtol, w):
    """Min-norm w of a rank-deficient Gram system K w = r, and its rank.

    K = [[a, bb, c], [bb, d, e], [c, e, f]] (symmetric 3 x 3), by its eigen-decomposition with
    the threshold of ``linalg.solve_gram``.
    """
    ev, V = np.linalg.eigh(np.array([[a, bb, c], [bb, d, e], [c, e, f]]))
    rank = 0
    for q in range(3):
        w[q] = 0.0
    for t in range(3):
        if ev[t] > rtol * max(ev[2], 1e-300):
            rank += 1
            proj = (V[0, t] * r0 + V[1, t] * r1 + V[2, t] * r2) / ev[t]
            for q in range(3):
                w[q] += V[q, t] * proj
    return rank


@_jit
def sweep(
    A, b, E, lo, hi, tol, rtol, rounds, codes, F, lam, state, method, solved, F0, lam0, rank, state0
):
    """The compiled proposer on every frame in order (see the module docstring).

    Written as one loop without calls (a call per face or check costs the reference counting
    of its array arguments, most of a frame's time). Per frame, the faces tried are: all forces
    free (F0, offered when within the bounds), then the previous solved frame's face, then F0's
    violated bounds, each followed by primal-dual corrections (``rounds`` faces per start).
    Each face: the closed-form optimum by the adjugate of the scaled 3 x 3 Gram matrix of the
    free forces (rank-deficient ones by :func:`_min_norm_eigh`, as ``linalg.solve_gram``), F
    clipped to the bounds, then the KKT conditions of :func:`kkt_batch` (the certifier's).

    Args:
        A (n, 3, m), b (n, 3), E, lo, hi (n, m): the batch (contiguous float64).
        tol: (bound_tol_N, residual_tol_Nm, residual_tol_rel, stationarity_tol_rel); rtol: rank
            threshold; rounds: faces tried per starting face.
        codes: method codes of (pseudo-inverse, predicted, neighbour, corrected).
        F, lam, state, method, solved: the candidates (written where a frame is settled).
        F0, lam0, rank, state0: outputs, the pseudo-inverse solution, the rank of A and the
            pseudo-inverse's violated bounds (codes per force).
    """
    n, _, m = A.shape
    btol = tol[0]
    s = np.empty(m)
    As = np.empty((3, m))
    x = np.empty(m)
    Fc = np.empty(m)
    nu = np.empty(m)
    w = np.empty(3)
    st = np.zeros(m, dtype=np.int8)
    prev = np.zeros(m, dtype=np.int8)
    has_prev = False
    for j in range(n):
        for i in range(m):
            s[i] = 1.0 / math.sqrt(E[j, i])
            for r in range(3):
                As[r, i] = A[j, r, i] * s[i]
        b_max = max(abs(b[j, 0]), abs(b[j, 1]), abs(b[j, 2]))
        res_tol = tol[1] + tol[2] * b_max
        for i in range(m):
            st[i] = FREE
        stage = 0  # 0: all free (F0); 1: the previous frame's face; 2: F0's violated bounds
        rnd = 0  # faces tried from this stage's start
        code = codes[0]
        done = False
        inside = False
        while True:
            # the optimum on the face st, in closed form (scaled variables)
            r0, r1, r2 = b[j, 0], b[j, 1], b[j, 2]
            a = bb = c = d = e = f = 0.0
            for i in range(m):
                u0, u1, u2 = As[0, i], As[1, i], As[2, i]
                if st[i] == FREE:
                    a += u0 * u0
                    bb += u0 * u1
                    c += u0 * u2
                    d += u1 * u1
                    e += u1 * u2
                    f += u2 * u2
                else:
                    xf = lo[j, i] / s[i] if st[i] == LOWER else hi[j, i] / s[i]
                    r0 -= u0 * xf
                    r1 -= u1 * xf
                    r2 -= u2 * xf
            c00 = d * f - e * e
            c01 = c * e - bb * f
            c02 = bb * e - c * d
            c11 = a * f - c * c
            c12 = bb * c - a * e
            c22 = a * d - bb * bb
            det = a * c00 + bb * c01 + c * c02
            diag = a * d * f
            ratio = det / diag if diag > 0.0 else 0.0
            rk = 3
            if ratio > 1e3 * rtol:
                inv_det = 1.0 / det if det != 0.0 else 1.0
                w[0] = (c00 * inv_det) * r0 + (c01 * inv_det) * r1 + (c02 * inv_det) * r2
                w[1] = (c01 * inv_det) * r0 + (c11 * inv_det) * r1 + (c12 * inv_det) * r2
                w[2] = (c02 * inv_det) * r0 + (c12 * inv_det) * r1 + (c22 * inv_det) * r2
            else:
                rk = _min_norm_eigh(a, bb, c, d, e, f, r0, r1, r2, rtol, w)
            for i in range(m):
                if st[i] == FREE:
                    x[i] = (As[0, i] * w[0] + As[1, i] * w[1] + As[2, i] * w[2]) * s[i]
                elif st[i] == LOWER:
                    x[i] = (lo[j, i] / s[i]) * s[i]
                else:
                    x[i] = (hi[j, i] / s[i]) * s[i]
            if stage == 0:  # F0, its rank and violated bounds
                rank[j] = rk
                inside = True
                for i in range(m):
                    F0[j, i] = x[i]
                    v = FREE
                    if x[i] < lo[j, i] - btol:
                        v = LOWER
                    elif x[i] > hi[j, i] + btol:
                        v = UPPER
                    state0[j, i] = v
                    inside = inside and v == FREE
                for r in range(3):
                    lam0[j, r] = 2.0 * w[r]
            if stage > 0 or inside:
                # the candidate within the bounds, and the certifier's KKT conditions
                g_max = 0.0
                a_max = 0.0
                good = (w[0] * 0.0 + w[1] * 0.0 + w[2] * 0.0) == 0.0  # finite multipliers
                for i in range(m):
                    Fc[i] = min(max(x[i], lo[j, i]), hi[j, i])
                for r in range(3):
                    res = 0.0
                    for i in range(m):
                        res += A[j, r, i] * Fc[i]
                    good &= abs(res - b[j, r]) <= res_tol
                for i in range(m):
                    g = 2.0 * E[j, i] * Fc[i]
                    at = A[j, 0, i] * (2.0 * w[0]) + A[j, 1, i] * (2.0 * w[1])
                    at += A[j, 2, i] * (2.0 * w[2])
                    nu[i] = g - at
                    g_max = max(g_max, abs(g))
                    a_max = max(a_max, abs(at))
                stol = tol[3] * (g_max + a_max + 1e-300)
                for i in range(m):
                    fi, lo_i, hi_i, v = Fc[i], lo[j, i], hi[j, i], nu[i]
                    good &= (
                        (fi >= lo_i - btol)
                        & (fi <= hi_i + btol)
                        & ((fi >= hi_i - btol) | (v >= -stol))
                        & ((fi <= lo_i + btol) | (v <= stol))
                    )
                if good:
                    done = True
                    break
            moved = False
            if stage > 0 and rnd + 1 < rounds:
                # primal-dual correction (predict._correct): free forces beyond a bound join
                # it, bound forces with a wrong-signed multiplier leave it
                nu_max = 0.0
                for i in range(m):
                    nu_max = max(nu_max, abs(nu[i]))
                tiny = 1e-12 * (nu_max + 1e-300)
                for i in range(m):
                    new = st[i]
                    if st[i] == FREE and x[i] < lo[j, i] - btol:
                        new = LOWER
                    elif st[i] == FREE and x[i] > hi[j, i] + btol:
                        new = UPPER
                    elif st[i] == LOWER and nu[i] < -tiny:
                        new = FREE
                    elif st[i] == UPPER and nu[i] > tiny:
                        new = FREE
                    moved = moved or new != st[i]
                    st[i] = new
            if moved:
                rnd += 1
                code = codes[3]
                continue
            # the next starting face: the previous frame's, then F0's violated bounds
            if stage == 0 and has_prev:
                stage, rnd, code = 1, 0, codes[2]
                for i in range(m):
                    st[i] = prev[i]
                continue
            if stage <= 1:
                same = stage == 1
                for i in range(m):
                    same = same and prev[i] == state0[j, i]
                if not same:
                    stage, rnd, code = 2, 0, codes[1]
                    for i in range(m):
                        st[i] = state0[j, i]
                    continue
            break
        if done:
            solved[j] = True
            method[j] = code
            for i in range(m):
                F[j, i] = Fc[i]
                v = FREE
                if Fc[i] <= lo[j, i] + btol:
                    v = LOWER
                elif Fc[i] >= hi[j, i] - btol:
                    v = UPPER
                prev[i] = v
                state[j, i] = v
            for r in range(3):
                lam[j, r] = 2.0 * w[r]
            has_prev = True
