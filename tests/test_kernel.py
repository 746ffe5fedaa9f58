"""The compiled kernel (numba, extra ``fast``): the NumPy path's answers, and optional."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from reference import assert_same_certification, random_problems

from shoulder_pin.paper.movements import BUILTIN_MOTIONS, builtin_motion
from shoulder_pin.pipeline import analyze
from shoulder_pin.solve import kernel, linalg
from shoulder_pin.solve.certify import certify
from shoulder_pin.solve.recruitment import (
    RecruitmentOptions,
    RecruitmentProblem,
    recruit,
    solve,
)

needs_numba = pytest.mark.skipif(
    not kernel.AVAILABLE and not os.environ.get("CI"), reason="numba (extra fast) not installed"
)
NUMPY = RecruitmentOptions(kernel="numpy")
NUMBA = RecruitmentOptions(kernel="numba")


def _random_problems(n, m, seed):
    """Feasible frames with forces at both bounds, out-of-reach frames, rank-deficient ones."""
    args = random_problems(n, m, seed, infeasible_every=7, rank_deficient=True)
    return RecruitmentProblem.create(*args)


def _assert_same_answers(a, b, tol_N=1e-9):
    """Identical statuses and kinds of solution; forces equal to tol_N on the solved frames."""
    assert np.array_equal(a.status, b.status)
    assert np.array_equal(a.solution_kind, b.solution_kind)
    solved = a.status == "solved"
    assert np.max(np.abs(a.F[solved] - b.F[solved]), initial=0.0) <= tol_N
    assert np.max(np.abs(a.F0 - b.F0)) <= 1e-9 * (1.0 + np.abs(a.F0).max())
    assert np.array_equal(a.rank, b.rank)


def test_ci_installs_numba():
    """Under CI the compiled kernel is importable, so its tests run there (never skipped)."""
    if os.environ.get("CI"):
        assert kernel.AVAILABLE


def test_face_codes_are_the_engine_codes():
    """The kernel's force codes (free, lower, upper) are those of the NumPy linear algebra."""
    assert (kernel.FREE, kernel.LOWER, kernel.UPPER) == (linalg.FREE, linalg.LOWER, linalg.UPPER)


@needs_numba
@pytest.mark.parametrize("name", list(BUILTIN_MOTIONS))
def test_the_kernel_equals_numpy_on_the_movements(name, params):
    """On the four paper movements (400 frames) numba and NumPy agree to 1e-9 N, same statuses.

    The kernel settles almost every frame itself (pseudo-inverse, the previous frame's face or
    a correction of it): at most 5 % go on to the NumPy proposers.
    """
    problem = analyze(builtin_motion(name, 400), params).recruitment.problem
    a, b = solve(problem, NUMPY), solve(problem, NUMBA)
    _assert_same_answers(a, b)
    assert np.mean(np.isin(b.method, ["pseudo-inverse", "neighbour", "corrected"])) >= 0.95


@needs_numba
@pytest.mark.parametrize("m", [6, 12])
def test_the_kernel_equals_numpy_on_random_problems(m):
    """Random 6- and 12-muscle frames: the same statuses, solved forces equal to 1e-9 N.

    Infeasible and rank-deficient frames are among them; both solvers (``auto`` and ``piqp``).
    """
    problem = _random_problems(300, m, seed=40 + m)
    a, b = solve(problem, NUMPY), solve(problem, NUMBA)
    _assert_same_answers(a, b)
    assert {"solved", "infeasible"} <= set(a.status)
    piqp = RecruitmentOptions(solver="piqp", kernel="numba")
    _assert_same_answers(a, solve(problem, piqp), tol_N=1e-6)


@needs_numba
def test_extra_rows_take_the_numpy_path():
    """With extra rows G F <= h the numba option gives exactly the NumPy path's answer."""
    problem = _random_problems(60, 6, seed=3)
    rng = np.random.default_rng(4)
    G = rng.normal(size=(60, 2, 6))
    h = np.einsum("npm,nm->np", G, solve(problem, NUMPY).F) - rng.uniform(-1.0, 3.0, (60, 2))
    args = (problem.A, problem.b, problem.E, problem.lower, problem.upper)
    a, b = recruit(*args, NUMPY, G=G, h=h), recruit(*args, NUMBA, G=G, h=h)
    assert np.array_equal(a.status, b.status) and np.array_equal(a.F, b.F)


@needs_numba
@pytest.mark.parametrize("m", [6, 12])
def test_the_certifier_backends_agree_on_random_proposals(m):
    """The compiled certifier's verdicts, residuals and nu are the NumPy certifier's.

    On optima, perturbed optima, wrong-signed and NaN multipliers, points outside the bounds.
    """
    problem = _random_problems(300, m, seed=m)
    rec = solve(problem, NUMPY)
    rng = np.random.default_rng(m)
    lam = np.where(np.isnan(rec.multipliers), 0.0, rec.multipliers)
    scale = problem.upper.max()
    nan_rows = rng.uniform(size=problem.n) < 0.1
    proposals = [
        (rec.F, lam),
        (rec.F, -lam),
        (rec.F + 1e-7 * scale * rng.normal(size=rec.F.shape), lam),
        (rec.F + 1e-13 * scale * rng.normal(size=rec.F.shape), lam * (1 + 1e-12)),
        (np.clip(rec.F, problem.lower, problem.upper) - 1e-3, lam),
        (rng.uniform(0, scale, rec.F.shape), rng.normal(size=lam.shape)),
        (np.where(nan_rows[:, None], np.nan, rec.F), lam),
        (rec.F, np.where(nan_rows[:, None], np.nan, lam)),
    ]
    verdicts = set()
    for F, mult in proposals:
        out = [certify(problem, F, mult, options=o) for o in (NUMPY, NUMBA)]
        assert_same_certification(*out, problem)
        verdicts |= set(out[0].status)
    assert {"solved", "failed"} <= verdicts


def test_auto_without_numba_runs_numpy(monkeypatch):
    """With numba absent, ``kernel="auto"`` runs NumPy only and ``"numba"`` is a clear error.

    The kernel is never called; the error names the extra to install.
    """
    problem = _random_problems(40, 6, seed=1)
    monkeypatch.setattr(kernel, "AVAILABLE", False)

    def fail(*args, **kwargs):
        raise AssertionError("the compiled kernel ran")

    monkeypatch.setattr(kernel, "run_sweep", fail)
    monkeypatch.setattr(kernel, "kkt_conditions", fail)
    rec = solve(problem)
    assert np.array_equal(rec.status, solve(problem, NUMPY).status)
    with pytest.raises(kernel.KernelUnavailableError, match="fast"):
        solve(problem, NUMBA)


def test_the_package_imports_and_runs_without_numba():
    """A Python where ``import numba`` fails imports the package and recruits (NumPy path)."""
    code = (
        "import sys; sys.modules['numba'] = None\n"
        "import numpy as np\n"
        "from shoulder_pin.solve import kernel\n"
        "from shoulder_pin.solve.recruitment import recruit\n"
        "import shoulder_pin\n"
        "assert not kernel.AVAILABLE\n"
        "A = np.random.default_rng(0).normal(scale=0.02, size=(50, 3, 6))\n"
        "rec = recruit(A, A @ np.full(6, 50.0), np.ones(6), np.zeros(6), np.full(6, 400.0))\n"
        "assert np.all(rec.status == 'solved')\n"
        "print('ok')\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_ctrl_c_during_a_compiled_call_interrupts_after_it():
    """A SIGINT inside the kernel's call (numba may be compiling) interrupts once it returns.

    numba's compiler callbacks would swallow the KeyboardInterrupt; the kernel notes the signal
    and hands it to the previous handler (here Python's: KeyboardInterrupt) after the call.
    """
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with kernel._signals_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler runs here: it must not raise
            reached.append(True)
    assert reached == [True]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
