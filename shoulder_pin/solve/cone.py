"""A second-order cone on an affine map of the forces, solved exactly by cutting planes.

The constraint of every frame j: z = C[j] F + d[j] (shape 1 + q) lies in the second-order cone
|z[1:]| <= z[0]. The recruitment engine solves QPs with linear inequalities G F <= h, so the cone is
replaced by a polyhedral outer approximation refined at the violated direction (Kelley's cutting
planes): solve without cuts; on every frame where z is outside, add the supporting half-space of
the cone at z's azimuth w = z[1:] / |z[1:]|,

    w . z[1:] <= z[0],   i.e.   (w^T C[1:] - C[0]) F <= d[0] - w^T d[1:],

and solve again, until every frame's z is inside to ``tol`` (relative to |z|). A frame whose first
solve is inside gets no cut: with a cone wide enough the answer is exactly the unconstrained one.

Each frame's cuts are its own rows, so a neighbour's face (row by row) says little about a frame
once their cuts differ. From the second cut on, the engine is given each frame's own last face
with only its new cut active as a guess (``solve(..., guess=...)``): consecutive cuts of a frame
are at nearby azimuths, almost parallel, and the older ones are usually slack at the new optimum.
A guess only proposes; the certifier judges every frame as before. A frame's last round already
had all its final cuts, so its answer there (forces, multipliers, certificates) is re-certified
on the problem with every frame's final cuts (the same rows, more padding) instead of solved
again: the engine's certifier sets every status of that problem in one call.

Why the answer is exact: the polyhedron contains the cone, so the optimum over it costs no more
than the cone's optimum; the certified optimum of the cut problem (the engine's certifier: KKT)
that also lies in the cone (to ``tol``) is therefore the cone's optimum. A frame whose cut problem
is proven infeasible (Farkas) has no force in the cone either (the cone is inside the polyhedron).

Those cone-infeasible frames keep the engine's ``infeasible`` status and get a best effort: a
slack sigma >= 0 relaxes the cone to |z[1:]| <= z[0] + sigma, a cone in (F, sigma) that some
sigma always meets, with sigma^2 weighted ``slack_weight`` times the largest cost weight: the
forces of (nearly) least violation and, among those, least cost, solved by the same cutting
planes. Nothing here knows what the forces or the cone stand for.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from shoulder_pin.solve.engine import certified, solve
from shoulder_pin.solve.predict import face_states
from shoulder_pin.solve.problem import RecruitmentOptions, RecruitmentProblem
from shoulder_pin.solve.result import METHOD_CODE, Recruitment

logger = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True)
class ConeOptions:
    """Settings of the cutting-plane loop.

    Attributes:
        tol: a frame is inside when (|z[1:]| - z[0]) <= tol * |z| [-].
        max_rounds: rounds of cuts before a frame still outside is ``failed``.
        slack_weight: cost weight of the best effort's cone slack, relative to the largest cost
            weight of the problem [-].
    """

    tol: float = 1e-9
    max_rounds: int = 60
    slack_weight: float = 1e6


@dataclasses.dataclass(frozen=True, eq=False)
class ConeReport:
    """How the cone was met, per frame.

    Attributes:
        n_cuts: cuts added per frame, shape (n,) (0: the answer without the cone was inside).
        violation: (|z[1:]| - z[0]) / |z| of the returned F, shape (n,) [-] (<= tol where solved).
        cone_infeasible: frames feasible without the cone but proven infeasible with it (their F
            is the best effort), shape (n,).
        rounds: rounds of cuts run.
    """

    n_cuts: np.ndarray
    violation: np.ndarray
    cone_infeasible: np.ndarray
    rounds: int


def cone_violation(z: np.ndarray) -> np.ndarray:
    """(|z[1:]| - z[0]) / |z| per row of z (shape (n, 1 + q)); 0 where z = 0."""
    norm = np.linalg.norm(z, axis=1)
    v = np.linalg.norm(z[:, 1:], axis=1) - z[:, 0]
    return np.where(norm > 0, v / np.where(norm > 0, norm, 1.0), 0.0)


def _azimuth(z: np.ndarray) -> np.ndarray:
    """W = z[1:] / |z[1:]| per row, shape (k, q) (any unit w where z[1:] = 0)."""
    zt = z[:, 1:]
    norm = np.linalg.norm(zt, axis=1, keepdims=True)
    w = np.where(norm > 0, zt / np.where(norm > 0, norm, 1.0), 0.0)
    w[norm[:, 0] == 0, 0] = 1.0  # z[1:] = 0 with z[0] < 0: any azimuth separates
    return w


def cut_rows(
    C: np.ndarray, d: np.ndarray, W: np.ndarray, count: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The cuts w . z[1:] <= z[0] of each frame's azimuths, padded with rows 0 F <= 1.

    Args:
        C: shape (k, 1 + q, m); d: shape (k, 1 + q).
        W: the azimuths, unit vectors, shape (k, r, q): frame j's first ``count[j]`` rows.
        count: azimuths per frame, shape (k,).

    Returns:
        G, shape (k, p, m), and h, shape (k, p), p the largest count.
    """
    p = int(count.max()) if count.size else 0
    W = W[:, :p]
    G = np.einsum("krq,kqm->krm", W, C[:, 1:]) - C[:, None, 0]
    h = d[:, None, 0] - np.einsum("krq,kq->kr", W, d[:, 1:])
    pad = np.arange(p)[None, :] >= count[:, None]
    G[pad] = 0.0
    h[pad] = 1.0
    return G, h


def _with_rows(problem: RecruitmentProblem, G: np.ndarray, h: np.ndarray) -> RecruitmentProblem:
    """The problems with extra rows G F <= h appended to their own."""
    return RecruitmentProblem.create(
        problem.A,
        problem.b,
        problem.E,
        problem.lower,
        problem.upper,
        np.concatenate([problem.G, G], axis=1),
        np.concatenate([problem.h, h], axis=1),
    )


def solve_in_cone(
    problem: RecruitmentProblem,
    C: np.ndarray,
    d: np.ndarray,
    options: RecruitmentOptions | None = None,
    cone_options: ConeOptions | None = None,
    free: Recruitment | None = None,
) -> tuple[Recruitment, ConeReport]:
    """The recruitment with |z[1:]| <= z[0], z = C F + d, on every frame, by cutting planes.

    Args:
        problem: the batch without the cone (its own rows G F <= h are kept).
        C: shape (n, 1 + q, m); d: shape (n, 1 + q).
        options: the engine's tolerances.
        cone_options: the loop's tolerances and limits.
        free: the engine's answer to ``problem`` if already computed (reused, not re-solved).

    Returns:
        The engine's answer to the problem with every frame's final cuts (its certifier sets the
        statuses; a frame still outside the cone to ``tol`` is downgraded to ``failed``; a
        cone-infeasible frame carries the best effort, with its residual), and the report.
        Frames not solved without the cone keep that answer (no cut).
    """
    opt = cone_options or ConeOptions()
    eng = options or RecruitmentOptions()
    n = problem.n
    free = free if free is not None else solve(problem, options)
    F = np.array(free.F, dtype=float)
    solved = free.status == "solved"  # per frame, in its last solve
    infeasible = np.zeros(n, dtype=bool)
    violation = np.zeros(n)  # of F, per frame
    azimuths = np.zeros((n, 4, C.shape[1] - 1))  # frame k's cuts: its first count[k] rows
    count = np.zeros(n, dtype=int)
    # each frame's face (force codes, active rows) in its last solve: the warm start of the next
    state = np.zeros((n, problem.m), dtype=np.int8)
    active = np.zeros((n, azimuths.shape[1]), dtype=bool)
    parts = []  # (frames, the engine's answer to their problem with cuts), round by round
    todo = np.arange(n)
    rounds = 0
    while True:
        z = np.einsum("nim,nm->ni", C[todo], F[todo]) + d[todo]
        violation[todo] = cone_violation(z)
        out = solved[todo] & (violation[todo] > opt.tol)
        todo = todo[out]
        if todo.size == 0 or rounds == opt.max_rounds:
            break
        if rounds == azimuths.shape[1]:  # room for more rounds
            azimuths = np.concatenate([azimuths, np.zeros_like(azimuths)], axis=1)
            active = np.concatenate([active, np.zeros_like(active)], axis=1)
        azimuths[todo, count[todo]] = _azimuth(z[out])
        count[todo] += 1
        G, h = cut_rows(C[todo], d[todo], azimuths[todo], count[todo])
        # From the second cut on, the guess is the frame's last face with its new cut as the one
        # active row (its earlier cuts, at nearby azimuths, are almost parallel to it and
        # usually slack at the optimum). The first cut changes the face more: the engine's own
        # predictions (a neighbour's face, the same single row) do better there.
        guess = None
        if rounds:
            new = np.zeros((todo.size, G.shape[1]), dtype=bool)
            new[np.arange(todo.size), count[todo] - 1] = True
            guess = (state[todo], new)
        sub = _with_rows(problem.take(todo), G, h)
        rec = solve(sub, options, guess=guess)
        parts.append((todo, rec))
        F[todo] = rec.F
        solved[todo], infeasible[todo] = rec.status == "solved", rec.status == "infeasible"
        st, act = face_states(sub, rec.F, eng.bound_tol_N, eng)
        state[todo], active[todo, : act.shape[1]] = st, act
        rounds += 1
    cone_infeasible = (free.status == "solved") & infeasible
    final = free
    cut = np.flatnonzero(count > 0)
    if cut.size:
        G, h = cut_rows(C[cut], d[cut], azimuths[cut], count[cut])
        G_all = np.zeros((n, G.shape[1], problem.m))  # frames without cuts: rows 0 F <= 1
        h_all = np.ones((n, G.shape[1]))
        G_all[cut], h_all[cut] = G, h
        full = _with_rows(problem, G_all, h_all)
        final = _merge(free, _recertified(full.take(cut), cut, parts, eng), cut, full)
    F_final = np.array(final.F, dtype=float)
    residual = final.residual
    bad = np.flatnonzero(cone_infeasible & (final.status == "infeasible"))
    if bad.size:
        logger.info("%d frame(s) infeasible with the cone: least violation", bad.size)
        F_final[bad] = _best_effort(problem.take(bad), C[bad], d[bad], options, opt)
        residual = residual.copy()
        residual[bad] = np.einsum("nkm,nm->nk", problem.A[bad], F_final[bad]) - problem.b[bad]
    again = np.union1d(cut, bad)  # frames whose F is not the one their violation was taken of
    z = np.einsum("nim,nm->ni", C[again], F_final[again]) + d[again]
    violation[again] = cone_violation(z)
    outside = (final.status == "solved") & (violation > opt.tol)
    status = np.where(outside, "failed", final.status) if outside.any() else final.status
    rec = dataclasses.replace(final, F=F_final, status=status, residual=residual)
    report = ConeReport(
        n_cuts=count,
        violation=violation,
        cone_infeasible=cone_infeasible,
        rounds=rounds,
    )
    return rec, report


def _padded(rec: Recruitment, name: str, p: int) -> np.ndarray:
    """Field ``name`` of rec; the row-wise ones (eta, Farkas z) padded to p columns.

    The padding rows 0 F <= 1 are inactive: their multipliers are 0 where the certificate (KKT,
    Farkas) exists, NaN where it does not.
    """
    a = getattr(rec, name)
    if name not in ("inequality_multipliers", "farkas_z") or a.shape[1] == p:
        return a
    if name == "inequality_multipliers":
        ok = rec.status == "solved"
    else:
        ok = np.all(np.isfinite(rec.farkas_y), axis=1)
    pad = np.where(ok[:, None], 0.0, np.nan)
    return np.concatenate([a, np.repeat(pad, p - a.shape[1], axis=1)], axis=1)


def _recertified(sub: RecruitmentProblem, rows: np.ndarray, parts, opt) -> Recruitment:
    """The cut frames ``rows`` (sorted) with their final cuts (``sub``), re-certified.

    Each frame's proposal is the engine's answer of the last round it took part in (the same
    cuts, fewer padding rows), and the certifier judges it again on ``sub``: the statuses of the
    problem with every frame's final cuts come from one certification, as from a solve.
    """
    fields = {}
    for f in dataclasses.fields(Recruitment):
        if f.name in ("problem", "status", "residual"):
            continue
        out = None
        for frames, rec in parts:  # later rounds override earlier ones
            a = _padded(rec, f.name, sub.p)
            if out is None:
                out = np.zeros((rows.size, *a.shape[1:]), dtype=a.dtype)
            elif a.dtype != out.dtype:
                out = out.astype(np.result_type(a.dtype, out.dtype))
            out[np.searchsorted(rows, frames)] = a
        fields[f.name] = out
    names, inverse = np.unique(fields["method"], return_inverse=True)
    codes = np.array([METHOD_CODE[x] for x in names], dtype=np.int8)[inverse]
    return certified(
        sub,
        fields["F"],
        fields["multipliers"],
        fields["inequality_multipliers"],
        fields["farkas_y"],
        fields["farkas_z"],
        codes,
        opt,
        F0=fields["F0"],
        rank=fields["rank"],
        piqp_status=fields["piqp_status"],
        piqp_diff=fields["piqp_max_abs_diff_N"],
    )


def _merge(free: Recruitment, sub: Recruitment, rows: np.ndarray, full) -> Recruitment:
    """The free answer with the frames ``rows`` replaced by ``sub`` (their answer with cuts).

    The frames without cuts are the free problem's answers to the problem with cuts too: their
    padded rows 0 F <= 1 are inactive (multiplier 0), so their certificates still hold.
    """
    fields = {}
    for f in dataclasses.fields(Recruitment):
        if f.name == "problem":
            continue
        a, b = _padded(free, f.name, full.p), getattr(sub, f.name)
        out = a.astype(np.result_type(a.dtype, b.dtype))  # strings: room for the longer
        out[rows] = b
        fields[f.name] = out
    return Recruitment(**fields, problem=full)


def _best_effort(sub, C, d, options, opt):
    """Forces of least cone violation, then least cost: a weighted slack on the cone.

    Returns:
        The forces, shape (k, m).
    """
    k, m = sub.n, sub.m
    # sigma never needs more than the largest |z| a bounded F reaches.
    reach = np.linalg.norm(d, axis=1) + np.einsum(
        "nim,nm->n", np.abs(C), np.maximum(np.abs(sub.lower), np.abs(sub.upper))
    )
    aug = RecruitmentProblem.create(
        np.concatenate([sub.A, np.zeros((k, sub.k, 1))], axis=2),
        sub.b,
        np.concatenate([sub.E, opt.slack_weight * sub.E.max(axis=1, keepdims=True)], axis=1),
        np.concatenate([sub.lower, np.zeros((k, 1))], axis=1),
        np.concatenate([sub.upper, 2.0 * reach[:, None] + 1.0], axis=1),
        np.concatenate([sub.G, np.zeros((k, sub.p, 1))], axis=2),
        sub.h,
    )
    slack = np.zeros((k, C.shape[1], 1))
    slack[:, 0, 0] = 1.0  # z[0] + sigma
    rec, _ = solve_in_cone(aug, np.concatenate([C, slack], axis=2), d, options, opt)
    return rec.F[:, :m]
