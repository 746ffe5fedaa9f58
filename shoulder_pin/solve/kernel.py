"""The compiled recruitment kernel (numba, optional extra ``fast``): one fused loop over frames.

:func:`sweep` does, frame after frame and in registers (scratch vectors allocated once), what the
batched NumPy proposers of :mod:`shoulder_pin.solve.predict` do in rounds:

1. the weighted pseudo-inverse F0 = W+ b (Eq. 8-9) by the adjugate of the 3 x 3 scaled Gram
   matrix, with the same Hadamard-ratio rank test as :func:`shoulder_pin.solve.linalg.solve_gram`
   (rank-deficient frames are left to NumPy); where F0 is within the bounds it is offered;
2. otherwise the face of the previous solved frame (consecutive frames almost always share it),
   then the pseudo-inverse's violated bounds, each followed by up to ``rounds`` primal-dual
   corrections; every face is solved in closed form (the Gram matrix of the free forces);
3. every candidate goes through :func:`kkt_frame`, the KKT conditions of
   :func:`shoulder_pin.solve.certify.kkt_conditions` for one frame (same tolerances), and is kept
   only if they hold.

Frames it does not settle go on to the NumPy proposers (least violation, PIQP, exact) as before,
and every status is set by :func:`shoulder_pin.solve.certify.certify` at the end, whose KKT part
has the compiled backend :func:`kkt_batch` (same conditions). Only problems with 3 equations and no
extra rows G come here (:func:`supports`); the others take the NumPy path.

Without numba installed this module imports, :data:`AVAILABLE` is False and nothing here is
called. Compiled functions are cached on disk (``cache=True``): the first call of a fresh install
compiles them (a few seconds), later runs load them.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading

import numpy as np

from shoulder_pin.errors import ShoulderPinError

try:
    import numba
except ImportError:  # the optional extra ``fast`` is not installed
    numba = None

AVAILABLE: bool = numba is not None
"""numba is importable, so ``kernel="auto"`` uses the compiled kernel."""

FREE, LOWER, UPPER = 0, 1, 2  # the codes of shoulder_pin.solve.linalg (a test checks)


def _jit(func=None, *, inline: bool = False):
    """numba.njit(cache=True) when numba is installed, else the plain Python function.

    ``inline``: inline the function into its compiled callers (numba IR inlining; saves the
    reference counting of the array arguments on every call, most of a frame's time).
    """
    if func is None:
        return lambda f: _jit(f, inline=inline)
    if numba is None:
        return func
    return numba.njit(
        cache=True, nogil=True, error_model="numpy", inline="always" if inline else "never"
    )(func)


def supports(problem) -> bool:
    """Whether :func:`sweep` and :func:`kkt_batch` handle the batch: k = 3 and no extra rows G."""
    return problem.k == 3 and problem.p == 0


@_jit(inline=True)
def kkt_frame(A, b, E, lo, hi, j, F, lam, q, tol, residual, nu):
    """The KKT conditions of frame j without extra rows (see ``certify.kkt_conditions``).

    Args:
        A (n, k, m), b (n, k), E, lo, hi (n, m): the batch; j: the frame.
        F (., m), lam (., k): the proposal in their row q.
        tol: (bound_tol_N, residual_tol_Nm, residual_tol_rel, stationarity_tol_rel).
        residual (., k), nu (., m): outputs in their row q, A F - b and 2 E F - A^T lambda
            (NaN residual for a non-finite F; NaN nu for a non-finite F or lambda).

    Returns:
        Whether they hold (False for non-finite F or lambda).
    """
    k, m = A.shape[1], A.shape[2]
    btol = tol[0]
    # Branch-free: x * 0 is 0 for finite x and NaN otherwise, comparisons combine with & (about
    # three times faster than early exits and short-circuit tests).
    F_bad = 0.0
    for i in range(m):
        F_bad += F[q, i] * 0.0
    lam_bad = 0.0
    for r in range(k):
        lam_bad += lam[q, r] * 0.0
    b_max = 0.0
    for r in range(k):
        b_max = max(b_max, abs(b[j, r]))
    res_tol = tol[1] + tol[2] * b_max
    ok = (F_bad == 0.0) & (lam_bad == 0.0)
    for r in range(k):
        res = 0.0
        for i in range(m):
            res += A[j, r, i] * F[q, i]
        residual[q, r] = res - b[j, r]
        ok &= abs(res - b[j, r]) <= res_tol
    g_max = 0.0
    a_max = 0.0
    for i in range(m):
        g = 2.0 * E[j, i] * F[q, i]
        at = 0.0
        for r in range(k):
            at += A[j, r, i] * lam[q, r]
        nu[q, i] = g - at
        g_max = max(g_max, abs(g))
        a_max = max(a_max, abs(at))
    stol = tol[3] * (g_max + a_max + 1e-300)
    for i in range(m):
        f, lo_i, hi_i, nu_i = F[q, i], lo[j, i], hi[j, i], nu[q, i]
        ok &= (f >= lo_i - btol) & (f <= hi_i + btol)
        ok &= (f >= hi_i - btol) | (nu_i >= -stol)  # at the upper bound, or nu not below -stol
        ok &= (f <= lo_i + btol) | (nu_i <= stol)  # at the lower bound, or nu not above stol
    if F_bad != 0.0:  # as certify.kkt_conditions: no residual or nu for a non-finite F
        for r in range(k):
            residual[q, r] = np.nan
    if F_bad != 0.0 or lam_bad != 0.0:
        for i in range(m):
            nu[q, i] = np.nan
    return ok


@_jit
def kkt_batch(A, b, E, lo, hi, F, lam, tol):
    """The certifier's KKT conditions on every frame: ok (n,), A F - b (n, k), nu (n, m).

    The compiled backend of ``certify.kkt_conditions`` for batches without extra rows: the
    conditions of :func:`kkt_frame`, written as one loop over the frames (the shapes hoisted
    out of it, the tests combined with &: about three times faster than a call of
    :func:`kkt_frame` per frame, which LLVM does not unroll as well). Tested equal to the NumPy
    certifier and to :func:`kkt_frame`.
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


@_jit(inline=True)
def _face(As, s, b, lo, hi, j, state, rtol, x, w):
    """Closed-form optimum of one frame on a face (scaled Gram of the free forces, 3 x 3).

    Writes F (unclipped) into x and lambda / 2 into w; returns the rank of the Gram matrix.
    Where the Hadamard-ratio test of ``linalg.solve_gram`` finds it rank-deficient (a face with
    fewer than 3 independent free forces, the gimbal lock), w is its min-norm solution by an
    eigen-decomposition with the same threshold, as there.
    """
    m = As.shape[1]
    r0, r1, r2 = b[j, 0], b[j, 1], b[j, 2]
    a = bb = c = d = e = f = 0.0
    for i in range(m):
        if state[i] == FREE:
            u0, u1, u2 = As[0, i], As[1, i], As[2, i]
            a += u0 * u0
            bb += u0 * u1
            c += u0 * u2
            d += u1 * u1
            e += u1 * u2
            f += u2 * u2
        else:
            xf = lo[j, i] / s[i] if state[i] == LOWER else hi[j, i] / s[i]
            r0 -= As[0, i] * xf
            r1 -= As[1, i] * xf
            r2 -= As[2, i] * xf
    c00 = d * f - e * e
    c01 = c * e - bb * f
    c02 = bb * e - c * d
    c11 = a * f - c * c
    c12 = bb * c - a * e
    c22 = a * d - bb * bb
    det = a * c00 + bb * c01 + c * c02
    diag = a * d * f
    ratio = det / diag if diag > 0.0 else 0.0
    rank = 3
    if ratio > 1e3 * rtol:
        inv_det = 1.0 / det if det != 0.0 else 1.0
        w[0] = (c00 * inv_det) * r0 + (c01 * inv_det) * r1 + (c02 * inv_det) * r2
        w[1] = (c01 * inv_det) * r0 + (c11 * inv_det) * r1 + (c12 * inv_det) * r2
        w[2] = (c02 * inv_det) * r0 + (c12 * inv_det) * r1 + (c22 * inv_det) * r2
    else:
        K = np.array([[a, bb, c], [bb, d, e], [c, e, f]])
        ev, V = np.linalg.eigh(K)
        rank = 0
        rhs = (r0, r1, r2)
        for q in range(3):
            w[q] = 0.0
        for t in range(3):
            if ev[t] > rtol * max(ev[2], 1e-300):
                rank += 1
                proj = (V[0, t] * rhs[0] + V[1, t] * rhs[1] + V[2, t] * rhs[2]) / ev[t]
                for q in range(3):
                    w[q] += V[q, t] * proj
    for i in range(m):
        if state[i] == FREE:
            x[i] = (As[0, i] * w[0] + As[1, i] * w[1] + As[2, i] * w[2]) * s[i]
        elif state[i] == LOWER:
            x[i] = (lo[j, i] / s[i]) * s[i]
        else:
            x[i] = (hi[j, i] / s[i]) * s[i]
    return rank


@_jit
def sweep(
    A, b, E, lo, hi, tol, rtol, rounds, codes, F, lam, state, method, solved, F0, lam0, rank, state0
):
    """The compiled proposer on every frame in order (see the module docstring).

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
    Fc = np.empty((1, m))
    nu = np.empty((1, m))
    res = np.empty((1, 3))
    w = np.empty(3)
    lv = np.empty((1, 3))
    st = np.zeros(m, dtype=np.int8)
    st0 = np.zeros(m, dtype=np.int8)
    prev = np.zeros(m, dtype=np.int8)
    has_prev = False
    for j in range(n):
        for i in range(m):
            s[i] = 1.0 / math.sqrt(E[j, i])
            for r in range(3):
                As[r, i] = A[j, r, i] * s[i]
        st[:] = FREE
        rank[j] = _face(As, s, b, lo, hi, j, st, rtol, x, w)
        inside = True
        for i in range(m):
            F0[j, i] = x[i]
            st0[i] = (
                LOWER if x[i] < lo[j, i] - btol else (UPPER if x[i] > hi[j, i] + btol else FREE)
            )
            inside = inside and st0[i] == FREE
            state0[j, i] = st0[i]
        for r in range(3):
            lam0[j, r] = 2.0 * w[r]
        done = False
        if inside:
            for i in range(m):
                Fc[0, i] = min(max(x[i], lo[j, i]), hi[j, i])
            for r in range(3):
                lv[0, r] = lam0[j, r]
            if kkt_frame(A, b, E, lo, hi, j, Fc, lv, 0, tol, res, nu):
                done = True
                method[j] = codes[0]
        for g in range(2):
            if done:
                break
            if g == 0:
                if not has_prev:
                    continue
                st[:] = prev
                code = codes[2]
            else:
                same = has_prev
                for i in range(m):
                    same = same and prev[i] == st0[i]
                if same:
                    continue
                st[:] = st0
                code = codes[1]
            for rnd in range(rounds):
                _face(As, s, b, lo, hi, j, st, rtol, x, w)
                for i in range(m):
                    Fc[0, i] = min(max(x[i], lo[j, i]), hi[j, i])
                for r in range(3):
                    lv[0, r] = 2.0 * w[r]
                if kkt_frame(A, b, E, lo, hi, j, Fc, lv, 0, tol, res, nu):
                    done = True
                    method[j] = code if rnd == 0 else codes[3]
                    break
                # primal-dual correction (predict._correct): free forces beyond a bound join
                # it, bound forces with a wrong-signed multiplier leave it
                nu_max = 0.0
                for i in range(m):
                    nu_max = max(nu_max, abs(nu[0, i]))
                tiny = 1e-12 * (nu_max + 1e-300)
                moved = False
                for i in range(m):
                    new = st[i]
                    if st[i] == FREE and x[i] < lo[j, i] - btol:
                        new = LOWER
                    elif st[i] == FREE and x[i] > hi[j, i] + btol:
                        new = UPPER
                    elif st[i] == LOWER and nu[0, i] < -tiny:
                        new = FREE
                    elif st[i] == UPPER and nu[0, i] > tiny:
                        new = FREE
                    moved = moved or new != st[i]
                    st[i] = new
                if not moved:
                    break
        if done:
            solved[j] = True
            for i in range(m):
                F[j, i] = Fc[0, i]
                prev[i] = (
                    LOWER
                    if Fc[0, i] <= lo[j, i] + btol
                    else (UPPER if Fc[0, i] >= hi[j, i] - btol else FREE)
                )
                state[j, i] = prev[i]
            for r in range(3):
                lam[j, r] = lv[0, r]
            has_prev = True


class KernelUnavailableError(ShoulderPinError, ImportError):
    """``kernel="numba"`` was asked for but numba is not installed (extra ``fast``)."""


def use_kernel(problem, options) -> bool:
    """Whether to run the compiled kernel on this batch with these options.

    ``kernel="numpy"``: never; ``"numba"``: always where :func:`supports` holds (raises
    :class:`KernelUnavailableError` without numba); ``"auto"``: where numba is installed.
    """
    if options.kernel == "numpy":
        return False
    if options.kernel == "numba" and not AVAILABLE:
        raise KernelUnavailableError(
            "kernel='numba' needs numba: pip install 'shoulder_pin[fast]' (or kernel='numpy')"
        )
    return AVAILABLE and supports(problem)


@contextlib.contextmanager
def _signals_deferred():
    """Hold Ctrl-C (SIGINT) until the compiled call returns, then interrupt as usual.

    numba compiles a function (or loads it from its disk cache) on its first call in a process,
    through ctypes callbacks that swallow a KeyboardInterrupt raised inside them (printing an
    "Exception ignored" traceback and running on): a Ctrl-C then would not stop the run. Here
    the signal is only noted during the call and handed to the previous handler after it (the
    compiled loops themselves take milliseconds). Outside the main thread (where Python runs
    no signal handler) nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    old = signal.getsignal(signal.SIGINT)
    if old is None:  # a handler installed outside Python: leave it alone
        yield
        return
    signal.signal(signal.SIGINT, lambda signum, frame: noted.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
    if noted and callable(old):
        old(signal.SIGINT, None)  # the default handler raises KeyboardInterrupt
    elif noted and old == signal.SIG_DFL:
        raise KeyboardInterrupt


def kkt_tolerances(options) -> np.ndarray:
    """The tolerances :func:`kkt_frame` takes, in its order."""
    return np.array(
        [
            options.bound_tol_N,
            options.residual_tol_Nm,
            options.residual_tol_rel,
            options.stationarity_tol_rel,
        ]
    )


def kkt_conditions(problem, F, lam, options):
    """``certify.kkt_conditions`` by :func:`kkt_batch` (a batch without extra rows)."""
    c = np.ascontiguousarray
    with _signals_deferred():
        return kkt_batch(
            c(problem.A),
            c(problem.b),
            c(problem.E),
            c(problem.lower),
            c(problem.upper),
            c(F, dtype=float),
            c(lam, dtype=float),
            kkt_tolerances(options),
        )


def run_sweep(problem, options, cand, codes) -> tuple[np.ndarray, ...]:
    """Run :func:`sweep` on the batch, filling the candidates ``cand`` in place.

    Args:
        problem: the batch (k = 3, no extra rows); options: tolerances and ``predict_rounds``;
        cand: the engine's :class:`~shoulder_pin.solve.predict.Candidates` (all unsolved);
        codes: method codes of (pseudo-inverse, predicted, neighbour, corrected).

    Returns:
        F0 (n, m) [N], lambda0 (n, 3) of the pseudo-inverse solution, the rank of A (n,) and
        the codes of the bounds F0 violates (n, m).
    """
    n, m = problem.n, problem.m
    c = np.ascontiguousarray
    F0 = np.empty((n, m))  # every row written by the sweep
    lam0 = np.empty((n, 3))
    rank = np.zeros(n, dtype=np.int64)
    state0 = np.zeros((n, m), dtype=np.int8)
    with _signals_deferred():
        sweep(
            c(problem.A),
            c(problem.b),
            c(problem.E),
            c(problem.lower),
            c(problem.upper),
            kkt_tolerances(options),
            options.rank_rtol,
            options.predict_rounds,
            np.asarray(codes, dtype=np.int64),
            cand.F,
            cand.lam,
            cand.state,
            cand.method,
            cand.solved,
            F0,
            lam0,
            rank,
            state0,
        )
    return F0, lam0, rank, state0
