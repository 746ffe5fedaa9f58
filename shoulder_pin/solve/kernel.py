"""The compiled recruitment kernel (numba, optional extra ``fast``): one fused loop over frames.

:func:`sweep` does, frame after frame and in registers (scratch vectors allocated once), what the
batched NumPy proposers of :mod:`shoulder_pin.solve.predict` do in rounds:

1. the weighted pseudo-inverse F0 = W+ b (Eq. 8-9) by the adjugate of the 3 x 3 scaled Gram
   matrix, with the same Hadamard-ratio rank test as :func:`shoulder_pin.solve.linalg.solve_gram`
   (rank-deficient Gram matrices by an eigen-decomposition, as there); where F0 is within the
   bounds it is offered;
2. otherwise the face of the previous solved frame (consecutive frames almost always share it),
   then the pseudo-inverse's violated bounds, each followed by up to ``rounds`` primal-dual
   corrections; every face is solved in closed form (the Gram matrix of the free forces);
3. every candidate goes through the KKT conditions of
   :func:`shoulder_pin.solve.certify.kkt_conditions` (same tolerances, written as in
   :func:`kkt_batch`), and is kept only if they hold.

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
import signal
import threading

import numpy as np

from shoulder_pin.errors import ShoulderPinError
from shoulder_pin.solve.kernel_loops import AVAILABLE as _NUMBA
from shoulder_pin.solve.kernel_loops import FREE, LOWER, UPPER, kkt_batch, sweep

__all__ = ["AVAILABLE", "FREE", "LOWER", "UPPER", "kkt_batch", "sweep"]

AVAILABLE: bool = _NUMBA
"""numba is importable, so ``kernel="auto"`` uses the compiled kernel."""


def supports(problem) -> bool:
    """Whether :func:`sweep` and :func:`kkt_batch` handle the batch: k = 3 and no extra rows G."""
    return problem.k == 3 and problem.p == 0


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
    """The tolerances :func:`kkt_batch` and :func:`sweep` take, in their order."""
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
