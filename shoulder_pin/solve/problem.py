"""The recruitment problem, the per-frame status and the engine's options (tolerances by name).

The problem of every frame j (frames are independent; batched along the first axis):

    minimize    sum_i E[j, i] F_i^2
    subject to  A[j] F = b[j]                (k equations, e.g. the 3 joint moments)
                lower[j] <= F <= upper[j]     (force bounds)
                G[j] F <= h[j]                (p extra linear inequalities, optional)

Multipliers follow one sign convention everywhere in :mod:`shoulder_pin.solve`: at an optimum

    2 E F - A^T lambda + G^T eta = nu,   eta >= 0,   eta_j (h - G F)_j = 0,

with nu_i >= 0 where F_i is at its lower bound, nu_i <= 0 at its upper bound and nu_i = 0 where F_i
is free. An infeasible frame is proven so by a Farkas certificate (y, z), z >= 0: with
c = A^T y - G^T z, every F in the bounds with G F <= h has y^T (b - A F) >= y^T b - z^T h -
max_{lower <= F <= upper} c^T F, so when that gap is positive no such F meets A F = b
(see :func:`shoulder_pin.solve.certify.certify`).
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from shoulder_pin.errors import ShoulderPinError


class RecruitmentInputError(ShoulderPinError, ValueError):
    """A recruitment problem's arrays have inconsistent shapes or non-finite values."""


class Status(str, enum.Enum):
    """Per-frame status, set only by :func:`shoulder_pin.solve.certify.certify`.

    A ``str`` enum: ``Status.SOLVED == "solved"``, and arrays of statuses are plain NumPy string
    arrays holding the values (``rec.status == Status.SOLVED`` and ``== "solved"`` both work).
    """

    SOLVED = "solved"
    """The KKT conditions of the returned F and multipliers hold (a verified optimum)."""
    INFEASIBLE = "infeasible"
    """A Farkas certificate proves no bounded F meets the constraints; F is the best effort."""
    FAILED = "failed"
    """Neither was verified (never reported as solved)."""

    def __str__(self) -> str:
        return self.value

    __format__ = str.__format__


SOLVED = Status.SOLVED
INFEASIBLE = Status.INFEASIBLE
FAILED = Status.FAILED
STATUSES: tuple[str, ...] = tuple(s.value for s in Status)
"""Per-frame status values: verified optimum; proven infeasible (best effort); not verified."""

SOLVERS: tuple[str, ...] = ("auto", "piqp")
"""``auto`` (default): the batched active-set predictions first (closed form, verified), PIQP on
the null-space QP only for the frames they do not solve. ``piqp``: the paper's method, PIQP on the
null-space QP of every frame whose pseudo-inverse solution violates a bound. Both end with the same
certifier and exact fallback, so they give the same forces and statuses."""


KERNELS: tuple[str, ...] = ("auto", "numpy", "numba")
"""``auto`` (default): the compiled kernel (:mod:`shoulder_pin.solve.kernel`, extra ``fast``)
where numba is installed, else NumPy; ``numpy``: the batched NumPy proposers and certifier only;
``numba``: the compiled kernel (an error without numba). Problems with extra rows G (or k != 3)
always take the NumPy path. Both give the same forces (to rounding) and statuses."""


@dataclasses.dataclass(frozen=True)
class RecruitmentOptions:
    """Tolerances and solver settings of the engine (one object; every tolerance named here).

    Attributes:
        residual_tol_Nm: A F = b holds when |A F - b|_inf <= this + ``residual_tol_rel`` |b|_inf
            [units of b, N m for moments].
        residual_tol_rel: relative part of that tolerance [-].
        bound_tol_N: F_i counts as at a bound within this distance, and the bounds as met when
            violated by at most this [N].
        inequality_tol: G F <= h holds when violated by at most this, and a row counts as active
            within it [units of h].
        stationarity_tol_rel: |nu_i| (free F_i), the wrong-signed part of nu_i (F_i at a bound)
            and of eta may be at most this times the size of the gradient terms [-].
        rank_rtol: eigenvalues of the scaled Gram matrix A E^-1 A^T below this times the largest
            count as zero (rank-deficient frames: gimbal lock, shared moment arms) [-].
        predict_rounds: rounds of batched active-set predictions (neighbour frames, then
            primal-dual corrections) before PIQP.
        piqp_max_iter: PIQP's iteration limit.
        exact_max_iter: iteration limit of the exact active-set method (per frame).
        solver: one of :data:`SOLVERS`.
        kernel: one of :data:`KERNELS` (``solver="piqp"`` runs NumPy's proposers, with the
            compiled certifier under ``auto``/``numba``).
    """

    residual_tol_Nm: float = 1e-9
    residual_tol_rel: float = 1e-10
    bound_tol_N: float = 1e-9
    inequality_tol: float = 1e-9
    stationarity_tol_rel: float = 1e-9
    rank_rtol: float = 1e-10
    predict_rounds: int = 6
    piqp_max_iter: int = 250
    exact_max_iter: int = 500
    solver: str = "auto"
    kernel: str = "auto"

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise ValueError(f"solver {self.solver!r}: must be one of {', '.join(SOLVERS)}")
        if self.kernel not in KERNELS:
            raise ValueError(f"kernel {self.kernel!r}: must be one of {', '.join(KERNELS)}")


def _row_max_abs(x: np.ndarray) -> np.ndarray:
    """Max |x| over the (short) last axis, column by column (faster than ``np.max(axis=1)``)."""
    out = np.abs(x[:, 0]) if x.shape[1] else np.zeros(x.shape[0])
    for j in range(1, x.shape[1]):
        np.maximum(out, np.abs(x[:, j]), out=out)
    return out


def _as_frames(name: str, x, n: int, shape: tuple[int, ...]) -> np.ndarray:
    """``x`` as a float array of shape (n, *shape), broadcasting a per-problem value."""
    arr = np.asarray(x, dtype=float)
    if arr.shape == shape:
        if not np.all(np.isfinite(arr)):
            raise RecruitmentInputError(f"{name}: not finite (at every frame)")
        return np.repeat(arr[None], n, axis=0)  # contiguous: fast elementwise ops
    if arr.shape != (n, *shape):
        raise RecruitmentInputError(f"{name}: shape {arr.shape}, expected {shape} or {(n, *shape)}")
    if not np.all(np.isfinite(arr)):
        j = int(np.argmax(~np.all(np.isfinite(arr.reshape(n, -1)), axis=1)))
        raise RecruitmentInputError(f"{name}: not finite at frame {j}")
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class RecruitmentProblem:
    """A batch of recruitment problems (see the module docstring for the problem and signs).

    Build it with :meth:`create`, which checks and broadcasts the arrays.

    Attributes:
        A: equality constraint matrices, shape (n, k, m) (W or B: [m]).
        b: right-hand sides, shape (n, k) (Q or M: [N m]).
        E: diagonal of the cost weight matrix per frame, shape (n, m), positive.
        lower, upper: force bounds per frame, shape (n, m) [N], lower <= upper.
        G: extra inequality rows (G F <= h), shape (n, p, m); p = 0 when there are none.
        h: their right-hand sides, shape (n, p).
    """

    A: np.ndarray
    b: np.ndarray
    E: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    G: np.ndarray
    h: np.ndarray

    @classmethod
    def create(
        cls,
        A,
        b,
        E,
        lower,
        upper,
        G=None,
        h=None,
    ) -> RecruitmentProblem:
        """Check and broadcast the arrays of a batch of problems.

        Args:
            A: shape (n, k, m) [m]; b: shape (n, k) [N m].
            E: diagonal of the cost weight, shape (m,) or (n, m), every entry > 0.
            lower, upper: bounds, shape (m,) or (n, m) [N].
            G: extra inequality rows G F <= h, shape (p, m) or (n, p, m); None for none.
            h: shape (p,) or (n, p); given exactly when G is.

        Raises:
            RecruitmentInputError: wrong shapes, non-finite values, E <= 0 or lower > upper
                (names the array and the frame).
        """
        A = np.asarray(A, dtype=float)
        if A.ndim != 3:
            raise RecruitmentInputError(f"A: shape {A.shape}, expected (n, k, m)")
        n, k, m = A.shape
        A = _as_frames("A", A, n, (k, m))
        b = _as_frames("b", b, n, (k,))
        E = _as_frames("E", E, n, (m,))
        lower = _as_frames("lower", lower, n, (m,))
        upper = _as_frames("upper", upper, n, (m,))
        if np.any(E <= 0.0):
            raise RecruitmentInputError(
                f"E: must be positive (frame {int(np.argmax(np.any(E <= 0, axis=1)))})"
            )
        if np.any(lower > upper):
            raise RecruitmentInputError(
                f"lower > upper at frame {int(np.argmax(np.any(lower > upper, axis=1)))}"
            )
        if (G is None) != (h is None):
            raise RecruitmentInputError("G and h: give both or neither")
        if G is None:
            G, h = np.zeros((n, 0, m)), np.zeros((n, 0))
        else:
            G = np.asarray(G, dtype=float)
            p = G.shape[-2] if G.ndim >= 2 else -1
            G = _as_frames("G", G, n, (p, m))
            h = _as_frames("h", h, n, (p,))
        return cls(A=A, b=b, E=E, lower=lower, upper=upper, G=G, h=h)

    @property
    def n(self) -> int:
        """Number of frames."""
        return self.A.shape[0]

    @property
    def k(self) -> int:
        """Number of equations per frame."""
        return self.A.shape[1]

    @property
    def m(self) -> int:
        """Number of forces (muscles)."""
        return self.A.shape[2]

    @property
    def p(self) -> int:
        """Number of extra inequality rows per frame (0: bounds only)."""
        return self.G.shape[1]

    def take(self, rows: np.ndarray) -> RecruitmentProblem:
        """The sub-batch of the given frames (indices or a boolean mask)."""
        return RecruitmentProblem(
            A=self.A[rows],
            b=self.b[rows],
            E=self.E[rows],
            lower=self.lower[rows],
            upper=self.upper[rows],
            G=self.G[rows],
            h=self.h[rows],
        )

    def with_b(self, b: np.ndarray) -> RecruitmentProblem:
        """The same problems with another right-hand side b, shape (n, k)."""
        return dataclasses.replace(self, b=np.asarray(b, dtype=float))

    def residual_tol(self, options: RecruitmentOptions) -> np.ndarray:
        """Per-frame tolerance on |A F - b|_inf, shape (n,)."""
        return options.residual_tol_Nm + options.residual_tol_rel * _row_max_abs(self.b)
