"""The recruitment engine: proposers in order, one certifier for every frame's status.

:func:`solve` runs on a :class:`~shoulder_pin.solve.problem.RecruitmentProblem` batch:

1. the weighted pseudo-inverse F0 of Eq. 8-9 (closed form, batched); where F0 is within the
   bounds (and meets G F <= h) it is the optimum; then the caller's face guess, if any (a
   warm start, e.g. from an earlier solve of a nearby problem);
2. ``solver="auto"``: batched active-set predictions (:mod:`shoulder_pin.solve.predict`): the
   pseudo-inverse's violated bounds, the active set of the nearest solved frame (consecutive
   frames of a movement almost always share it) and primal-dual corrections, each solved in
   closed form on its face and checked in batch;
3. the least moment violation (:mod:`shoulder_pin.solve.least_violation`) of the frames left,
   whose residual direction is the Farkas certificate of the infeasible ones;
4. PIQP on the paper's null-space QP (:mod:`shoulder_pin.solve.piqp_qp`), polished on the active
   set PIQP found; with ``solver="piqp"`` on every frame that step 1 did not solve, before 2-3;
5. the exact active-set method (:mod:`shoulder_pin.solve.exact`) for any frame left.

Proposers only propose; :func:`shoulder_pin.solve.certify.certify` sets every status at the end.
An infeasible frame's F is the best effort: the least moment violation and, among the forces
that reach it, the least cost (with extra rows G: the least L1 violation of :func:`phase_one`).
"""

from __future__ import annotations

import logging

import numpy as np

from shoulder_pin.solve import kernel
from shoulder_pin.solve.certify import certify, farkas_conditions, kkt_conditions
from shoulder_pin.solve.exact import phase_one, primal_active_set
from shoulder_pin.solve.least_violation import least_violation
from shoulder_pin.solve.linalg import (
    FREE,
    LOWER,
    UPPER,
    Scaled,
    pseudo_inverse_solution,
    row_all,
    row_any,
)
from shoulder_pin.solve.piqp_qp import piqp_null_space
from shoulder_pin.solve.predict import Candidates, face_states, neighbour_faces, predict
from shoulder_pin.solve.problem import RecruitmentOptions, RecruitmentProblem
from shoulder_pin.solve.result import METHOD_CODE, METHODS, Recruitment

logger = logging.getLogger(__name__)

SEED_STRIDE = 16
"""Every SEED_STRIDE-th unsolved frame is solved first; the others start from its face."""


def solve(
    problem: RecruitmentProblem,
    options: RecruitmentOptions | None = None,
    guess: tuple[np.ndarray, np.ndarray] | None = None,
) -> Recruitment:
    """Solve a batch of recruitment problems; every status is set by the certifier.

    Args:
        problem: the batch (see :class:`~shoulder_pin.solve.problem.RecruitmentProblem`).
        options: tolerances and solver (default :class:`RecruitmentOptions`).
        guess: a caller's face per frame, tried (with corrections) right after the
            pseudo-inverse by ``solver="auto"``: the force codes (FREE/LOWER/UPPER), shape (n, m),
            and the active extra rows, shape (n, p) bool (e.g. each frame's face in an earlier
            solve of a nearby problem). Only a guess: the certifier still judges every frame.

    Returns:
        Forces, statuses, multipliers, certificates and diagnostics (:class:`Recruitment`).
    """
    opt = options or RecruitmentOptions()
    sc = Scaled(problem)
    n, k, m, p = problem.n, problem.k, problem.m, problem.p
    cand = Candidates.empty(n, k, m, p)
    compiled = opt.solver == "auto" and kernel.use_kernel(problem, opt)
    lo, hi = problem.lower, problem.upper
    btol = opt.bound_tol_N
    if compiled:  # the compiled kernel settles most frames (and computes F0) in one sweep
        codes = [METHOD_CODE[c] for c in ("pseudo-inverse", "predicted", "neighbour", "corrected")]
        F0, lam0, rank, state0 = kernel.run_sweep(problem, opt, cand, codes)
        rows0 = np.zeros((n, 0), dtype=bool)
        left = np.flatnonzero(~cand.solved)
        inside = left[row_all(state0[left] == FREE)]
    else:
        F0, lam0, rank = pseudo_inverse_solution(sc, opt.rank_rtol)
        state0 = np.where(F0 < lo - btol, LOWER, np.where(F0 > hi + btol, UPPER, FREE))
        rows0 = (
            np.einsum("npm,nm->np", problem.G, F0) - problem.h > opt.inequality_tol
            if p
            else np.zeros((n, 0), dtype=bool)
        )
        inside = np.flatnonzero(row_all(state0 == FREE) & ~row_any(rows0))
    cand.offer(
        problem,
        inside,
        np.clip(F0[inside], lo[inside], hi[inside]),
        lam0[inside],
        np.zeros((inside.size, p)),
        "pseudo-inverse",
        opt,
    )
    piqp_status: dict[int, str] = {}  # frame -> PIQP's status name
    piqp_diff = np.zeros(n)
    proven = np.zeros(n, dtype=bool)  # infeasibility proven by a Farkas certificate
    F_ls = np.full((n, m), np.nan)
    unique = np.zeros(n, dtype=bool)

    def run_piqp(rows: np.ndarray) -> None:
        if rows.size == 0:
            return
        F_qp, names = piqp_null_space(sc.take(rows), F0[rows], opt.piqp_max_iter)
        piqp_status.update(zip(rows.tolist(), names, strict=True))
        st, act = face_states(problem.take(rows), F_qp, 1e-6 * np.maximum(hi[rows], 1.0), opt)
        predict(problem, sc, rows, st, act, cand, opt, first="qp", later="qp", neighbours=False)
        got = rows[cand.solved[rows]]
        piqp_diff[got] = np.max(np.abs(F_qp[cand.solved[rows]] - cand.F[got]), axis=1)
        cand.F[rows[~cand.solved[rows]]] = F_qp[~cand.solved[rows]]

    def screen(rows: np.ndarray) -> None:
        """Least violation of the given frames (bounds only); proven-infeasible ones marked."""
        if rows.size == 0 or p:
            return
        sub = problem.take(rows)
        # Seeds first (every SEED_STRIDE-th frame), then the others from the face of their
        # nearest seed (infeasible frames come in runs too).
        seeds = np.zeros(rows.size, dtype=bool)
        seeds[::SEED_STRIDE] = True
        F_ls[rows[seeds]], unique[rows[seeds]] = least_violation(
            sub.A[seeds], sub.b[seeds], sub.lower[seeds], sub.upper[seeds]
        )
        rest = ~seeds
        if rest.any():
            state_ls = np.where(
                F_ls[rows] <= sub.lower + opt.bound_tol_N,
                LOWER,
                np.where(F_ls[rows] >= sub.upper - opt.bound_tol_N, UPPER, FREE),
            )
            pos = np.arange(rows.size)
            near = pos[seeds][np.clip(np.searchsorted(pos[seeds], pos[rest]) - 1, 0, None)]
            F_ls[rows[rest]], unique[rows[rest]] = least_violation(
                sub.A[rest], sub.b[rest], sub.lower[rest], sub.upper[rest], state_ls[near]
            )
        y = sub.b - np.einsum("nkm,nm->nk", sub.A, F_ls[rows])
        ok, _ = farkas_conditions(sub, F_ls[rows], y, None, opt)
        proven[rows[ok]] = True
        cand.farkas_y[rows[ok]] = y[ok]

    if guess is not None and opt.solver == "auto":
        todo = np.flatnonzero(~cand.solved)
        g_state, g_rows = guess
        predict(problem, sc, todo, g_state[todo], g_rows[todo], cand, opt, first="warm-start")
    todo = np.flatnonzero(~cand.solved)
    if opt.solver == "piqp":
        run_piqp(todo)
        screen(np.flatnonzero(~cand.solved))
    elif compiled:
        # Frames the kernel did not settle (it tried the previous frame's face and the
        # pseudo-inverse's violated bounds, with corrections): least violation first, then the
        # batched predictions (with neighbours on both sides), then PIQP.
        screen(todo)
        todo = np.flatnonzero(~cand.solved & ~proven)
        predict(problem, sc, todo, state0[todo], rows0[todo], cand, opt, first="predicted")
        run_piqp(np.flatnonzero(~cand.solved & ~proven))
    else:
        # Seeds first (every SEED_STRIDE-th frame, all rounds), then every other frame from the
        # face of its nearest solved frame (consecutive frames almost always share it), two
        # rounds; then the infeasible frames are set aside (they would fail every guess), then
        # the remaining rounds.
        seeds = todo[::SEED_STRIDE]
        predict(problem, sc, seeds, state0[seeds], rows0[seeds], cand, opt, first="predicted")
        todo = np.flatnonzero(~cand.solved)
        src = neighbour_faces(cand.solved, prefer_next=False)[todo]
        has = src >= 0
        guess = np.where(has[:, None], cand.state[np.maximum(src, 0)], state0[todo])
        guess_rows = np.where(has[:, None], cand.rows[np.maximum(src, 0)], rows0[todo])
        predict(
            problem,
            sc,
            todo,
            guess,
            guess_rows,
            cand,
            opt,
            first="neighbour",
            rounds=min(2, opt.predict_rounds),
        )
        screen(np.flatnonzero(~cand.solved))
        todo = np.flatnonzero(~cand.solved & ~proven)
        predict(
            problem,
            sc,
            todo,
            state0[todo],
            rows0[todo],
            cand,
            opt,
            first="predicted",
            rounds=max(opt.predict_rounds - 2, 0),
        )
        run_piqp(np.flatnonzero(~cand.solved & ~proven))
    _exact(problem, sc, np.flatnonzero(~cand.solved & ~proven), F_ls, proven, cand, opt)
    _best_effort(problem, sc, np.flatnonzero(proven), F_ls, unique, cand, opt)
    never = ~row_all(np.isfinite(cand.F))  # no proposal at all: F0 within the bounds
    cand.F[never] = np.clip(F0[never], lo[never], hi[never])
    np.clip(cand.F, lo, hi, out=cand.F)  # proposals may overshoot a bound by rounding (1e-14 N)
    return certified(
        problem,
        cand.F,
        cand.lam,
        cand.eta,
        cand.farkas_y,
        cand.farkas_z,
        cand.method,
        opt,
        F0=F0,
        rank=rank,
        piqp_status=_names(n, piqp_status),
        piqp_diff=piqp_diff,
    )


def certified(
    problem: RecruitmentProblem,
    F: np.ndarray,
    lam: np.ndarray,
    eta: np.ndarray,
    farkas_y: np.ndarray,
    farkas_z: np.ndarray,
    method: np.ndarray,
    opt: RecruitmentOptions,
    *,
    F0: np.ndarray,
    rank: np.ndarray,
    piqp_status: np.ndarray,
    piqp_diff: np.ndarray,
) -> Recruitment:
    """The answer to ``problem`` from proposals, every status set by the certifier.

    Args:
        problem: the batch (n frames); F (n, m) [N], lam (n, k), eta (n, p), farkas_y (n, k),
            farkas_z (n, p): the proposals (NaN rows propose no multipliers or certificate);
            method: proposer codes (:data:`METHOD_CODE`), shape (n,); opt: the tolerances.
        F0, rank, piqp_status, piqp_diff: the diagnostics carried into the answer, shape (n, m)
            and (n,).

    Returns:
        The :class:`Recruitment`: multipliers only where the KKT conditions hold, certificates
        only where the Farkas conditions do, method ``none`` where neither is verified.
    """
    cert = certify(problem, F, lam, eta, farkas_y, farkas_z, opt)
    solved = cert.kkt_ok
    method = np.where(solved | cert.farkas_ok, method, METHOD_CODE["none"])
    method[cert.farkas_ok] = METHOD_CODE["best-effort"]
    n_bad = int(np.sum(cert.status == "failed"))
    if n_bad:
        logger.debug("%d frame(s) not verified", n_bad)
    return Recruitment(
        F=F,
        status=cert.status,
        method=np.asarray(METHODS)[method],
        residual=cert.residual,
        multipliers=_only(solved, lam),
        inequality_multipliers=_only(solved, eta),
        farkas_y=_only(cert.farkas_ok, farkas_y),
        farkas_z=_only(cert.farkas_ok, farkas_z),
        F0=F0,
        rank=rank,
        piqp_status=piqp_status,
        piqp_max_abs_diff_N=piqp_diff,
        problem=problem,
    )


def _only(rows: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Copy of x (n, c) with NaN rows where ``rows`` (n,) is False (x itself where none is)."""
    if rows.all():
        return x
    out = x.copy()
    out[~rows] = np.nan
    return out


def _names(n: int, names: dict[int, str]) -> np.ndarray:
    """A string array of n names, "" except at the given frames."""
    out = np.full(n, "", dtype=f"<U{max(map(len, names.values()), default=1)}")
    if names:
        out[list(names)] = list(names.values())
    return out


def _exact(problem, sc, rows, F_ls, proven, cand, opt) -> None:
    """The exact active-set method on each frame left (feasible start or a Farkas proof)."""
    tol = problem.residual_tol(opt)
    for j in rows:
        A, b, lo, hi = problem.A[j], problem.b[j], problem.lower[j], problem.upper[j]
        G, h = problem.G[j], problem.h[j]
        if problem.p == 0:
            if not np.all(np.isfinite(F_ls[j])):
                F_ls[j] = least_violation(A[None], b[None], lo[None], hi[None])[0][0]
            start, gap = F_ls[j], np.max(np.abs(A @ F_ls[j] - b))
            y, z = b - A @ start, np.zeros(0)
        else:
            start, gap, y, z = phase_one(A, b, lo, hi, G, h)
        if gap > tol[j]:
            cand.F[j] = start  # the best effort (bounded), whether or not a proof follows
            if np.all(np.isfinite(y)):
                sub = problem.take([j])
                ok, _ = farkas_conditions(sub, start[None], y[None], z[None], opt)
                if ok[0]:
                    proven[j] = True
                    cand.farkas_y[j], cand.farkas_z[j] = y, z
                    cand.F[j] = start
            continue
        s = sc.s[j]
        x, lam, eta, done = primal_active_set(
            sc.A[j], b, sc.lo[j], sc.hi[j], sc.G[j], h, start / s, opt.exact_max_iter
        )
        if done:
            cand.offer(problem, np.array([j]), (x * s)[None], lam[None], eta[None], "exact", opt)
        if not cand.solved[j]:
            cand.F[j] = np.clip(x * s, lo, hi) if np.all(np.isfinite(x)) else start


def _best_effort(problem, sc, rows, F_ls, unique, cand, opt) -> None:
    """Infeasible frames: the least-cost force among those of least violation (bounds only)."""
    if rows.size == 0 or problem.p:
        return
    cand.F[rows] = F_ls[rows]
    cand.method[rows] = METHOD_CODE["best-effort"]
    multi = rows[~unique[rows]]
    if multi.size == 0:
        return
    b_star = np.einsum("nkm,nm->nk", problem.A[multi], F_ls[multi])
    sub = problem.take(multi).with_b(b_star)
    inner = Candidates.empty(multi.size, problem.k, problem.m, problem.p)
    st, act = face_states(sub, F_ls[multi], opt.bound_tol_N, opt)
    sub_sc = Scaled(sub)
    predict(sub, sub_sc, np.arange(multi.size), st, act, inner, opt, first="best-effort")
    for i in np.flatnonzero(~inner.solved):
        x, lam, eta, done = primal_active_set(
            sub_sc.A[i],
            b_star[i],
            sub_sc.lo[i],
            sub_sc.hi[i],
            sub_sc.G[i],
            sub_sc.h[i],
            F_ls[multi[i]] / sub_sc.s[i],
            opt.exact_max_iter,
        )
        if done:
            inner.offer(
                sub,
                np.array([i]),
                (x * sub_sc.s[i])[None],
                lam[None],
                eta[None],
                "best-effort",
                opt,
            )
    ok, _, _ = kkt_conditions(sub, inner.F, inner.lam, inner.eta, opt)
    cand.F[multi[ok]] = inner.F[ok]
