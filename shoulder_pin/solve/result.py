"""The engine's answer: :class:`Recruitment` (forces, certified status, certificates)."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from shoulder_pin.solve.linalg import Scaled, null_space_basis
from shoulder_pin.solve.problem import INFEASIBLE, RecruitmentProblem

METHODS: tuple[str, ...] = (
    "pseudo-inverse",
    "predicted",
    "neighbour",
    "corrected",
    "qp",
    "exact",
    "best-effort",
    "none",
    "warm-start",
)
"""The proposer of a frame's F: F0 within the bounds; the face of the pseudo-inverse's violated
bounds; the face of the nearest solved frame; a primal-dual correction of a guess; PIQP on the
null-space QP, polished on its active set; the exact active-set method; the best effort of an
infeasible frame; nothing verified (status ``failed``); the face the caller guessed (a warm
start)."""

METHOD_CODE: dict[str, int] = {name: i for i, name in enumerate(METHODS)}
"""Index of each proposer in :data:`METHODS` (the engine's working codes)."""


@dataclasses.dataclass(frozen=True, eq=False)
class Recruitment:
    """Muscle forces over frames, with a certified status per frame.

    Attributes:
        F: muscle forces, shape (n, m) [N] (the best effort on infeasible frames).
        status: per frame, a :class:`~shoulder_pin.solve.problem.Status` value, shape (n,).
        method: per frame, one of :data:`METHODS`, shape (n,).
        residual: A F - b per frame, shape (n, k) [N m] (nonzero beyond rounding only where
            infeasible).
        multipliers: lambda of A F = b, shape (n, k); NaN where not solved.
        inequality_multipliers: eta of G F <= h, shape (n, p), >= 0; NaN where not solved.
        farkas_y, farkas_z: the Farkas certificate of infeasible frames, shapes (n, k) and
            (n, p); NaN elsewhere (see :func:`shoulder_pin.solve.certify.certify`).
        F0: the pseudo-inverse solution of step 1 (Eq. 8-9), shape (n, m) [N].
        rank: rank of A per frame, shape (n,).
        piqp_status: PIQP's status name per frame ("" where PIQP was not called), shape (n,).
        piqp_max_abs_diff_N: |F_piqp - F| per frame (the polish's correction; 0 where no PIQP
            answer was polished), shape (n,) [N].
        problem: the problems solved.
    """

    F: np.ndarray
    status: np.ndarray
    method: np.ndarray
    residual: np.ndarray
    multipliers: np.ndarray
    inequality_multipliers: np.ndarray
    farkas_y: np.ndarray
    farkas_z: np.ndarray
    F0: np.ndarray
    rank: np.ndarray
    piqp_status: np.ndarray
    piqp_max_abs_diff_N: np.ndarray
    problem: RecruitmentProblem

    @property
    def n_infeasible(self) -> int:
        """Number of infeasible frames."""
        return int(np.sum(self.status == INFEASIBLE))

    @property
    def n_qp(self) -> int:
        """Number of frames that needed the QP (F0 outside the bounds), whatever solved them."""
        return int(np.sum(self.method != "pseudo-inverse"))

    @property
    def n_piqp(self) -> int:
        """Number of frames where PIQP solved the null-space QP (PIQP calls)."""
        return int(np.sum(self.piqp_status != ""))

    @property
    def solution_kind(self) -> np.ndarray:
        """What F is, per frame, whatever proposed it (the same for any batching or solver).

        ``pseudo-inverse`` (F0 within the bounds), ``qp`` (the QP optimum), ``best-effort``
        (infeasible frame) or ``none`` (not verified); shape (n,).
        """
        kind = np.where(self.method == "pseudo-inverse", "pseudo-inverse", "qp")
        kind = np.where(self.method == "best-effort", "best-effort", kind)
        return np.where(self.method == "none", "none", kind)

    @property
    def residual_norm_Nm(self) -> np.ndarray:
        """|A F - b| per frame, shape (n,) [N m]."""
        return np.linalg.norm(self.residual, axis=-1)

    @functools.cached_property
    def null_space(self) -> np.ndarray:
        """N per frame, shape (n, m, m): columns rank.. span the null space of A, N^T E N = I.

        The first ``rank`` columns are zero. Computed on first access (Householder reflections,
        batched; not needed by the solve itself except for PIQP's frames).
        """
        sc = Scaled(self.problem)
        Q, _ = null_space_basis(sc.A)
        return Q * sc.s[:, :, None]

    @functools.cached_property
    def h(self) -> np.ndarray:
        """The h = F0^T E N of Eq. 14 per frame (zero up to rounding), shape (n, m)."""
        return np.einsum("nm,nm,nmk->nk", self.F0, self.problem.E, self.null_space)
