"""Tests of report.md: every number and verdict comes from the run's own data and parameters."""

from __future__ import annotations

import json

import pytest

from shoulder_pin.model.presets import PRESETS
from shoulder_pin.paper.reproduction import reproduce

PARAMETER_SETS = {
    "heavier-closer": {"body.weight_N": 900.0, "load.distance_m": 0.4},
    "textbook-rhythm": dict(PRESETS["textbook-rhythm"].overrides),
}


@pytest.fixture(scope="module", params=list(PARAMETER_SETS))
def run(request, params, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param)
    p = params.with_overrides(PARAMETER_SETS[request.param])
    reproduce(out, p, n_frames=24, sensitivity_frames=8, figures=False)
    summary = json.loads((out / "summary.json").read_text())
    return p, summary, (out / "report.md").read_text()


def test_report_states_the_runs_parameters_not_the_defaults(run):
    """Body weight, load distance and rhythm in the report are the run's; no default is claimed."""
    p, _, report = run
    assert f"body weight {p.body_weight_N:g} N" in report
    assert f"rhythm k = {p.scapular_ratio:.4g}" in report
    assert f"{p.load_distance_m:.2f} m" in report
    if p.body_weight_N != 750.0:
        assert "Body weight 900 N (set for this run" in report
        assert "Dempster" not in report


def test_report_headline_cells_are_the_runs_numbers(run):
    """Each movement's row gives the run's maximum, its infeasible count and its 45 deg values."""
    _, summary, report = run
    for name, h in summary["headlines"].items():
        s = h["summary"]
        ours = "-" if h["max_R_bw_pct"] is None else f"{h['max_R_bw_pct']:.1f}"
        row = next(line for line in report.splitlines() if line.startswith(f"| {name}: max"))
        cells = [c.strip() for c in row.split("|")]
        assert cells[3] == ours
        assert cells[5] == f"{s['n_infeasible']} of {s['n_frames']}"
        assert ("infeasible from" in row) == bool(s["n_infeasible"])
    for case in summary["cases_45"]:
        assert f"{case['moving_R_bw_pct']:.1f} (static pose: {case['static_R_bw_pct']:.1f})" in (
            report
        )
        bad = int(case["moving_status"] != "solved") + int(case["static_status"] != "solved")
        assert f"| {bad} of 2 |" in report


def test_report_counts_the_checks_that_hold(run):
    """The shape sentence counts the run's passing qualitative checks, not a canned claim."""
    _, summary, report = run
    n_pass = sum(bool(c["passed"]) for c in summary["qualitative"])
    assert f"Shape: {n_pass} of {len(summary['qualitative'])} qualitative" in report


def test_report_crossings_are_the_runs(run):
    """The AD/PD crossing rows are the run's values beside the paper's Fig. 3 angles."""
    _, summary, report = run
    for c in summary["moment_arm_crossings"]:
        assert f"| {c['muscle']} | {c['elevation_deg']:.1f} | {c['paper_deg']:g} |" in report
