"""Muscle sets other than the paper's six, end to end: the eight-muscle example and 12 heads.

Every output follows the muscle set of the parameter file (the CSV and .sto columns, the figures,
the viewer's scene, the report), and a 12-muscle model keeps the per-frame guarantees: every frame
solved (checked here by a duality gap computed with SciPy, independent of the engine) or
infeasible (checked by a SciPy linear program).
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from shoulder_pin import cli
from shoulder_pin.model.moment_arms import ROWS
from shoulder_pin.model.muscle_sets import split_into_heads
from shoulder_pin.model.parameters import (
    MUSCLE_NAMES,
    ModelParameters,
    default_parameters_path,
    load_parameters,
)
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.pipeline import analyze
from shoulder_pin.results import Results

EIGHT_FILE = default_parameters_path().with_name("eight_muscles.toml")
EIGHT = ("MD", "AD", "PD", "SS", "SC", "ISP", "TMIN", "TMAJ")


@pytest.fixture(scope="module")
def eight() -> ModelParameters:
    return load_parameters(EIGHT_FILE)


def _csv_header(path) -> list[str]:
    with open(path, encoding="utf-8") as fh:
        rows = (line for line in fh if not line.startswith("#"))
        return next(csv.reader(rows))


def _muscle_columns(names) -> list[str]:
    return (
        [f"W_{r}_{m}_mm" for r in ROWS for m in names]
        + [f"F_{m}_N" for m in names]
        + [f"F_{m}_pct_max" for m in names]
    )


def test_eight_muscle_reproduce_follows_the_muscle_set(eight, tmp_path, capsys):
    """`reproduce` with the eight-muscle file writes every output for its eight muscles.

    The four movements' CSV columns, the figures, and a report that names the set and marks the
    statements about the paper's IS "n/a", never "no".
    """
    out = tmp_path / "out"
    argv = ["reproduce", "--out", str(out), "--frames", "20", "--sensitivity-frames", "6"]
    assert cli.main([*argv, "--params", str(EIGHT_FILE)]) == 0
    for movement in (
        "slow-abduction",
        "slow-abduction-rotation",
        "fast-abduction",
        "invivo-abduction",
    ):
        header = _csv_header(out / f"{movement}.csv")
        for col in _muscle_columns(EIGHT):
            assert col in header, (movement, col)
        assert not [c for c in header if c.startswith("F_IS_")]
    for png in ("moment_arms.png", "forces.png", "kinematics.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["muscles"] == list(EIGHT)
    verdicts = {c["statement"]: c["passed"] for c in summary["qualitative"]}
    about_is = [s for s in verdicts if " IS" in s]
    assert about_is and all(verdicts[s] is None for s in about_is)
    assert any(v is not None for v in verdicts.values())  # the others are still checked
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "Muscles (8, in column order): MD, AD, PD, SS, SC, ISP, TMIN, TMAJ." in report
    assert "| n/a | not applicable: no muscle named IS" in report


def test_default_report_has_every_check_applicable(params):
    """With the paper's six muscles no qualitative statement is "not applicable"."""
    from shoulder_pin.paper.cases import run_movements
    from shoulder_pin.paper.checks import qualitative_checks

    assert params.muscle_names == MUSCLE_NAMES
    checks = qualitative_checks(run_movements(params, 20))
    assert all(c["passed"] is not None for c in checks)


@pytest.fixture(scope="module")
def eight_slow(eight) -> Results:
    return analyze(builtin_motion("slow-abduction", 30), eight)


def test_eight_muscle_sto_and_csv_columns_follow_the_file(eight, tmp_path, capsys):
    """`simulate --sto` with the eight-muscle file writes one force column per muscle, in order."""
    argv = ["simulate", "slow-abduction-rotation", "--frames", "25", "--sto", "--out"]
    assert cli.main([*argv, str(tmp_path), "--params", str(EIGHT_FILE)]) == 0
    header = _csv_header(tmp_path / "slow-abduction-rotation.results.csv")
    assert [c for c in header if c.startswith("F_") and c.endswith("_N")] == [
        f"F_{m}_N" for m in EIGHT
    ]
    lines = (
        (tmp_path / "slow-abduction-rotation.results.sto").read_text(encoding="utf-8").splitlines()
    )
    sto_header = lines[lines.index("endheader") + 1].split("\t")
    assert [c for c in sto_header if c.startswith("F_") and c.endswith("_N")] == [
        f"F_{m}_N" for m in EIGHT
    ]


def test_eight_muscle_viewer_scene_draws_every_muscle(eight, eight_slow):
    """The viewer's scene has a path and a tube for each of the file's muscles, and no others."""
    pytest.importorskip("meshcat")
    from shoulder_pin.viz.viewer import ShoulderViewer

    with ShoulderViewer(eight, open_server=False) as viewer:
        viewer.show_frame(eight_slow, 10)
        scene = viewer.scene()
    root = "/meshcat/shoulder/muscles/"
    drawn = {k[len(root) :].split("/")[0] for k in scene if k.startswith(root)}
    assert drawn == set(EIGHT)
    for name in EIGHT:
        assert scene[f"{root}{name}/tube"]["object"] is not None


def test_viewer_puts_an_off_centre_sphere_at_its_centre(params):
    """A sphere off the joint centre gets its own node, translated to its centre (humerus frame)."""
    pytest.importorskip("meshcat")
    from shoulder_pin.model.parameters import parameters_from_dict
    from shoulder_pin.viz.scene import sphere_nodes

    raw = dict(params.raw)
    raw["muscles"] = {
        **raw["muscles"],
        "SC": {**raw["muscles"]["SC"], "wrap_centre_mm": [0, -3, 2]},
    }
    off = parameters_from_dict(raw)
    nodes = sphere_nodes(off)
    assert set(nodes) == {"r30mm", "r26mm", "r22mm", "r22mm_at_-3_2_0mm"}
    r, centre = nodes["r22mm_at_-3_2_0mm"]
    assert r == pytest.approx(0.022)
    assert centre == pytest.approx([-0.003, 0.002, 0.0])  # (Y, Z, X) of the file, in m


def test_plots_give_every_muscle_its_own_style():
    """Figures give each muscle of any set (here 30) a distinct colour and line style."""
    pytest.importorskip("matplotlib")
    from shoulder_pin.viz.plots import MUSCLE_COLORS, muscle_styles

    names = [*MUSCLE_NAMES, *(f"M{i}" for i in range(24))]
    styles = muscle_styles(names)
    looks = {(s["color"], s["linestyle"]) for s in styles.values()}
    assert len(looks) == len(names)
    assert all(styles[n]["color"] == MUSCLE_COLORS[n] for n in MUSCLE_NAMES)


# -- 12 muscles: the per-frame guarantees --------------------------------------------------------


def _frame_problem(res: Results, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) of frame k as the engine solved it: (B, M) in body form, (W, Q) in Euler form."""
    if res.constraint_form[k] == "euler":
        return res.W[k], res.Q[k]
    return res.B[k], res.M[k]


def _duality_gap(A, b, e, lo, hi, F) -> float:
    """cost(F) - max_lambda g(lambda), relative to cost(F), for the QP min sum e F^2 s.t. A F = b.

    g(lambda) = min over the box of sum e F^2 - lambda^T (A F - b), a lower bound of the optimum
    for every lambda (weak duality), is maximized with SciPy (BFGS; g is concave and C^1).
    """

    def F_of(lam):
        return np.clip(A.T @ lam / (2 * e), lo, hi)

    def neg_g(lam):
        Fl = F_of(lam)
        return -(np.sum(e * Fl * Fl) - lam @ (A @ Fl - b))

    def neg_grad(lam):
        return A @ F_of(lam) - b

    lam0 = np.linalg.lstsq(A.T, 2 * e * F, rcond=None)[0]
    best = minimize(neg_g, lam0, jac=neg_grad, method="BFGS", options={"gtol": 1e-12})
    cost = float(np.sum(e * F * F))
    return (cost + min(best.fun, neg_g(lam0))) / max(cost, 1e-300)


def _least_violation(A, b, lo, hi) -> float:
    """The least violation, min over the box of |A F - b|_inf, by a SciPy LP (HiGHS) [N m]."""
    m, k = A.shape[1], A.shape[0]
    c = np.r_[np.zeros(m), 1.0]
    ones = np.ones((k, 1))
    A_ub = np.block([[A, -ones], [-A, -ones]])
    b_ub = np.r_[b, -b]
    bounds = [*zip(lo, hi, strict=True), (0, None)]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    assert res.status == 0, res.message
    return float(res.x[-1])


def test_twelve_muscles_keep_the_per_frame_guarantees(params):
    """A 12-muscle model certifies every frame of the slow abduction with conjunct rotation.

    Each muscle in two heads; every frame is solved (optimal: a duality gap below 1e-6, by SciPy)
    or infeasible (no bounded F reaches the moment: a SciPy LP's least violation is positive).
    """
    twelve = split_into_heads(params, heads=2)
    assert twelve.n_muscles == 12
    res = analyze(builtin_motion("slow-abduction-rotation", 60), twelve)
    status = np.asarray(res.status).astype(str)
    assert set(status) <= {"solved", "infeasible"}
    e, lo, hi = twelve.cost_diagonal, twelve.f_min_vector_N, twelve.f_max_N
    for k in range(res.n_frames):
        A, b = _frame_problem(res, k)
        F = res.F[k]
        assert np.all(np.isfinite(F)) and np.all(F >= lo - 1e-9 * hi) and np.all(F <= hi * 1.000001)
        scale = np.max(np.abs(A)) * np.max(hi) + np.max(np.abs(b))
        if status[k] == "solved":
            assert np.max(np.abs(A @ F - b)) <= 1e-7 * scale, k
            assert _duality_gap(A, b, e, lo, hi, F) < 1e-6, k
        else:
            assert _least_violation(A, b, lo, hi) > 1e-9 * scale, k
    assert np.count_nonzero(status == "solved") > res.n_frames // 2
