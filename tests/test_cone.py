"""The cone's cutting planes with warm-started faces: the exact cone optimum, on every path.

Each round of cuts (and the final solve with every frame's cuts) hands the engine each frame's
last face as a guess (:func:`shoulder_pin.solve.engine.solve`'s ``guess``). A guess only proposes:
these tests hold the answers equal to the same loop without guesses, to PIQP on every frame, and
to an independent second-order-cone solve (Clarabel), on random problems and on the movements.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference import random_problems
from soc_reference import cone_qp_reference, soc_reference

import shoulder_pin.solve.cone as cone
from shoulder_pin.paper.movements import BUILTIN_MOTIONS, builtin_motion
from shoulder_pin.pipeline import analyze
from shoulder_pin.solve.cone import solve_in_cone
from shoulder_pin.solve.engine import solve
from shoulder_pin.solve.linalg import FREE, LOWER, UPPER
from shoulder_pin.solve.predict import face_states
from shoulder_pin.solve.recruitment import RecruitmentOptions, RecruitmentProblem

PIQP = RecruitmentOptions(solver="piqp")


def _random_cone_problems(n, m, seed):
    """Random frames and cones z = C F + d: a known force inside, most free optima outside.

    Every sixteenth frame's known force is outside its cone instead (ratio 1.6), so that some
    frames are infeasible with the cone while feasible without it (the best effort of such a
    frame takes many rounds of cuts, hence so few).
    """
    A, b, e, lo, hi = random_problems(n, m, seed)
    rng = np.random.default_rng(seed + 1)
    F_known = np.array(
        [np.clip(np.linalg.lstsq(A[j], b[j], rcond=None)[0], lo, hi) for j in range(n)]
    )
    b = np.einsum("nkm,nm->nk", A, F_known)  # F_known meets the equations and the bounds
    C = rng.normal(size=(n, 3, m)) * np.array([1.0, 4.0, 4.0])[:, None]  # narrow cones
    z_known = np.einsum("nim,nm->ni", C, F_known)
    size = np.linalg.norm(z_known, axis=1) + 1.0
    ratio = rng.uniform(0.5, 0.95, n)
    ratio[::16] = 1.6
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    target = size[:, None] * np.stack([np.ones(n), ratio * np.cos(phi), ratio * np.sin(phi)], 1)
    d = target - z_known
    return RecruitmentProblem.create(A, b, e, lo, hi), C, d


def _without_guess(monkeypatch):
    """Make the loop call the engine without its guesses (the path before warm starts)."""
    monkeypatch.setattr(
        cone, "solve", lambda problem, options=None, guess=None: solve(problem, options)
    )


def _assert_same(a, b, tol_N=1e-6):
    """Identical statuses; forces equal to tol_N on every frame (best efforts included)."""
    assert np.array_equal(a.status, b.status)
    assert np.max(np.abs(a.F - b.F), initial=0.0) <= tol_N


def _assert_equals_reference(rec, F_ref, feasible, rel=1e-4):
    """Solved exactly where the cone problem is feasible; F within rel of the largest force.

    The loop stops when z is outside the cone by at most tol = 1e-9 of |z|. On a cut tangent to
    the cone, a point that far out can lie sqrt(2 tol) |z| (4.5e-5 |z|) along the cut from where
    the cut touches, so the forces agree with the cone's optimum to about that share: rel = 1e-4.
    """
    solved = rec.status == "solved"
    assert np.array_equal(solved, feasible)
    scale = np.abs(F_ref[feasible]).max(initial=1.0)
    assert np.max(np.abs(rec.F[solved] - F_ref[solved]), initial=0.0) <= rel * scale


@pytest.mark.parametrize(("m", "seed"), [(6, 3), (6, 7), (12, 1), (12, 4)])
def test_random_cone_problems_equal_the_independent_cone_solve(m, seed):
    """On random cones the solved frames are Clarabel's cone optima (to 1e-4 of the forces).

    Frames are solved exactly where Clarabel finds the cone problem feasible; the others are
    ``infeasible`` (never solved) and their best effort is no further outside than the free one.
    """
    problem, C, d = _random_cone_problems(80, m, seed)
    rec, report = solve_in_cone(problem, C, d)
    F_ref, feasible = cone_qp_reference(
        problem.A, problem.b, problem.E, problem.lower, problem.upper, C, d
    )
    assert feasible.sum() > 60 and np.sum(report.n_cuts > 0) >= 10, "the cones bind"
    if m == 6:  # with 6 muscles these seeds have frames the cone makes infeasible
        assert (~feasible).any()
    _assert_equals_reference(rec, F_ref, feasible)
    assert np.all(rec.status[~feasible] == "infeasible")
    assert np.all(report.violation[rec.status == "solved"] <= 1e-9)


@pytest.mark.parametrize(("m", "seed"), [(6, 3), (12, 1)])
def test_random_cone_problems_give_the_answers_without_guesses_and_of_piqp(m, seed, monkeypatch):
    """The warm-started loop, the same loop without guesses and PIQP on every frame agree.

    Identical statuses and cuts per frame (the guesses change no answer, so no cut); forces
    equal to 1e-6 N on every frame.
    """
    problem, C, d = _random_cone_problems(80, m, seed)
    warm, warm_report = solve_in_cone(problem, C, d)
    piqp, _ = solve_in_cone(problem, C, d, PIQP)
    _without_guess(monkeypatch)
    cold, cold_report = solve_in_cone(problem, C, d)
    _assert_same(warm, cold)
    _assert_same(warm, piqp)
    assert np.array_equal(warm_report.n_cuts, cold_report.n_cuts)


@pytest.mark.parametrize("shape", ["circle", "ellipse"])
@pytest.mark.parametrize("name", list(BUILTIN_MOTIONS))
def test_the_movements_with_a_border_equal_piqp_and_the_independent_cone_solve(name, shape, params):
    """On the four movements (300 frames), both borders: the PIQP path's answers, to 1e-6 N.

    Identical statuses; solved exactly where Clarabel's cone problem is feasible, with its
    forces to 1e-4 of the largest force. Where the border binds, at least 95 % of the cut frames
    are settled by face predictions (the warm start, a neighbour's face, a correction), not by
    PIQP or the exact method.
    """
    p = params.with_overrides({"stability.mode": "constraint", "stability.shape": shape})
    motion = builtin_motion(name, 300)
    res = analyze(motion, p)
    res_piqp = analyze(motion, p, options=PIQP)
    _assert_same(res.recruitment, res_piqp.recruitment)
    F_ref, feasible = soc_reference(res)
    _assert_equals_reference(res.recruitment, F_ref, feasible)
    cut = res.cone.n_cuts > 0
    if cut.sum() >= 10:
        faces = ["warm-start", "neighbour", "corrected", "predicted", "pseudo-inverse"]
        assert np.mean(np.isin(res.recruitment.method[cut], faces)) >= 0.95


def test_a_wrong_guess_changes_no_answer():
    """Any guessed face, right or wrong, gives the same statuses and forces (1e-6 N).

    The right face (the answer's own) settles at least 90 % of the frames at once, as
    ``warm-start``, and none goes to PIQP (the others: a correction, where a row at zero slack
    has a zero multiplier).
    """
    problem, C, d = _random_cone_problems(80, 6, 7)
    rec, _ = solve_in_cone(problem, C, d)
    cut_problem = rec.problem
    base = solve(cut_problem)
    rng = np.random.default_rng(0)
    n, m, p = cut_problem.n, cut_problem.m, cut_problem.p
    wrong = (
        rng.choice(np.array([FREE, LOWER, UPPER], dtype=np.int8), size=(n, m)),
        rng.uniform(size=(n, p)) < 0.5,
    )
    right = face_states(cut_problem, base.F, 1e-9, RecruitmentOptions())
    for guess in (wrong, right):
        _assert_same(solve(cut_problem, guess=guess), base)
    settled = (base.status == "solved") & (base.method != "pseudo-inverse")
    method = solve(cut_problem, guess=right).method[settled]
    assert np.mean(method == "warm-start") >= 0.9 and not np.any(method == "qp")
