"""Batched active-set predictions: guess each frame's face, solve it in closed form, check in batch.

A face is the set of forces held at a bound (and of extra rows held as equalities); on the right
face the optimum is the min-norm solution of the face's equations
(:func:`shoulder_pin.solve.linalg.face_solution`), so a correct guess solves a frame in a few
batched small linear-algebra operations. The guesses, in order, for the frames still unsolved:

- the first guess given by the caller (the pseudo-inverse's violated bounds, or the active set
  of PIQP's answer);
- the face of the nearest solved frame (before it, else after it): consecutive frames of a
  movement almost always share their active bounds;
- a primal-dual correction of the last guess (free forces beyond a bound join it; bound forces
  with a wrong-signed multiplier are freed; likewise for the extra rows).

Every candidate goes through :func:`shoulder_pin.solve.certify.kkt_conditions`; only the
certifier's verdict counts, here and at the end of :func:`shoulder_pin.solve.engine.solve`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from shoulder_pin.solve.certify import kkt_conditions
from shoulder_pin.solve.linalg import (
    FREE,
    LOWER,
    UPPER,
    Scaled,
    face_solution,
    row_any,
    row_max,
)
from shoulder_pin.solve.problem import RecruitmentOptions, RecruitmentProblem
from shoulder_pin.solve.result import METHOD_CODE


@dataclasses.dataclass(eq=False)
class Candidates:
    """The engine's working answer per frame (filled by the proposers, judged by the certifier).

    Attributes:
        F (n, m) [N]; lam (n, k); eta (n, p); farkas_y (n, k); farkas_z (n, p): the proposal;
        method (n,): the proposer of F, as an index into
        :data:`~shoulder_pin.solve.result.METHODS`; solved (n,): its KKT conditions held when
        offered;
        state (n, m) and rows (n, p): the face of the solved frames (for their neighbours).
    """

    F: np.ndarray
    lam: np.ndarray
    eta: np.ndarray
    farkas_y: np.ndarray
    farkas_z: np.ndarray
    method: np.ndarray
    solved: np.ndarray
    state: np.ndarray
    rows: np.ndarray

    @classmethod
    def empty(cls, n: int, k: int, m: int, p: int) -> Candidates:
        """No proposal yet for any of n frames."""
        return cls(
            F=np.full((n, m), np.nan),
            lam=np.full((n, k), np.nan),
            eta=np.zeros((n, p)),
            farkas_y=np.full((n, k), np.nan),
            farkas_z=np.zeros((n, p)),
            method=np.full(n, METHOD_CODE["none"], dtype=np.int8),
            solved=np.zeros(n, dtype=bool),
            state=np.zeros((n, m), dtype=np.int8),
            rows=np.zeros((n, p), dtype=bool),
        )

    def offer(
        self, problem, idx, F, lam, eta, name, opt, sub=None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Keep the proposals of frames ``idx`` that meet the KKT conditions (unsolved ones only).

        F is clipped to the bounds first (a proposal may overshoot them by rounding).
        ``sub`` is ``problem.take(idx)`` when the caller has it already.

        Returns:
            ok (len(idx),) and nu (len(idx), m) of the proposals.
        """
        idx = np.asarray(idx, dtype=int)
        if idx.size == 0:
            return np.zeros(0, dtype=bool), np.zeros((0, problem.m))
        sub = problem.take(idx) if sub is None else sub
        F = np.clip(F, sub.lower, sub.upper)  # within bound_tol_N: checked, then exact bounds
        ok, _, nu = kkt_conditions(sub, F, lam, eta, opt)
        new = ok & ~self.solved[idx]
        j = idx[new]
        self.F[j], self.lam[j], self.eta[j] = F[new], lam[new], eta[new]
        self.method[j] = METHOD_CODE[name]
        self.solved[j] = True
        st, act = face_states(sub, F, opt.bound_tol_N, opt)
        self.state[j], self.rows[j] = st[new], act[new]
        return ok, nu


def face_states(
    problem: RecruitmentProblem, F: np.ndarray, tol, opt: RecruitmentOptions
) -> tuple[np.ndarray, np.ndarray]:
    """The face of forces F: code per force (FREE/LOWER/UPPER) and the active extra rows.

    Args:
        problem: the batch of F; F: (n, m) [N]; tol: distance to a bound counted as at it [N].
    """
    lo, hi = problem.lower, problem.upper
    st = np.where(F <= lo + tol, LOWER, np.where(F >= hi - tol, UPPER, FREE)).astype(np.int8)
    if problem.p:
        act = problem.h - np.einsum("npm,nm->np", problem.G, F) <= opt.inequality_tol
    else:
        act = np.zeros((problem.n, 0), dtype=bool)
    return st, act


def neighbour_faces(solved: np.ndarray, prefer_next: bool) -> np.ndarray:
    """Index of the nearest solved frame before (else after) each frame, -1 where none."""
    n = solved.size
    idx = np.arange(n)
    prev = np.maximum.accumulate(np.where(solved, idx, -1))
    nxt = np.minimum.accumulate(np.where(solved, idx, n)[::-1])[::-1]
    if prefer_next:
        return np.where(nxt < n, nxt, prev)
    return np.where(prev >= 0, prev, np.where(nxt < n, nxt, -1))


def _correct(problem, idx, F, nu, eta, state, rows, opt):
    """One primal-dual correction of a face guess (frames ``idx``) from its KKT violations."""
    lo, hi = problem.lower[idx], problem.upper[idx]
    btol = opt.bound_tol_N
    tiny = 1e-12 * (row_max(np.where(np.isnan(nu), 0.0, np.abs(nu)))[:, None] + 1e-300)
    new = state.copy()
    free = state == FREE
    new[free & (F < lo - btol)] = LOWER
    new[free & (F > hi + btol)] = UPPER
    new[(state == LOWER) & (nu < -tiny)] = FREE
    new[(state == UPPER) & (nu > tiny)] = FREE
    new_rows = rows.copy()
    if problem.p:
        slack = problem.h[idx] - np.einsum("npm,nm->np", problem.G[idx], F)
        new_rows[~rows & (slack < -opt.inequality_tol)] = True
        new_rows[rows & (eta < 0.0)] = False
    return new, new_rows


def predict(
    problem: RecruitmentProblem,
    sc: Scaled,
    rows: np.ndarray,
    state: np.ndarray,
    active: np.ndarray,
    cand: Candidates,
    opt: RecruitmentOptions,
    *,
    first: str,
    later: str | None = None,
    neighbours: bool = True,
    rounds: int | None = None,
) -> None:
    """Rounds of face guesses for the frames ``rows`` (in order), solved and checked in batch.

    Args:
        problem, sc: the whole batch and its scaled form; rows: frames to work on (sorted).
        state, active: the first guess per frame of ``rows``, shapes (q, m) and (q, p).
        cand: the engine's candidates (updated in place).
        opt: options (``predict_rounds`` rounds).
        first: method name of the frames solved by the first guess; later: of the corrected
            guesses (default ``"corrected"``); neighbours: try the nearest solved frame's face.
        rounds: number of rounds (default ``opt.predict_rounds``).
    """
    later = later or "corrected"
    rows = np.asarray(rows, dtype=int)
    state, active = state.copy(), active.copy()
    for r in range(opt.predict_rounds if rounds is None else rounds):
        keep = ~cand.solved[rows]
        rows, state, active = rows[keep], state[keep], active[keep]
        if rows.size == 0:
            return
        sub = sc.take(rows)
        F, lam, eta = face_solution(sub, state, active, opt.rank_rtol)
        name = first if r == 0 else later
        ok, nu = cand.offer(problem, rows, F, lam, eta, name, opt, sub=sub.problem)
        if neighbours and not ok.all():
            src = neighbour_faces(cand.solved, prefer_next=r % 2 == 1)[rows]
            try_nb = ~ok & (src >= 0)
            if try_nb.any():
                nb_state = cand.state[src[try_nb]]
                nb_rows = cand.rows[src[try_nb]]
                differ = row_any(nb_state != state[try_nb]) | row_any(nb_rows != active[try_nb])
                sel = np.flatnonzero(try_nb)[differ]
                if sel.size:
                    nb = sc.take(rows[sel])
                    Fn, ln, en = face_solution(nb, nb_state[differ], nb_rows[differ], opt.rank_rtol)
                    cand.offer(problem, rows[sel], Fn, ln, en, "neighbour", opt, sub=nb.problem)
        left = ~cand.solved[rows]
        if not left.any():
            return
        new_state, new_active = _correct(
            problem, rows[left], F[left], nu[left], eta[left], state[left], active[left], opt
        )
        moved = row_any(new_state != state[left]) | row_any(new_active != active[left])
        if not moved.any():
            return
        idx = np.flatnonzero(left)[moved]
        rows = rows[idx]
        state, active = new_state[moved], new_active[moved]
