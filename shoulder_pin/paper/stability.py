"""The stability section of the reproduction: the four movements with and without stability.

The paper leaves glenohumeral stability out and only checks afterwards that the reaction is
"directed towards the glenoid fossa". :func:`stability_study` runs the movements with the border
off (the paper), as a constraint (circle and ellipse) and as a penalty, and reports per movement
and mode: the reaction maximum, the statuses, each muscle's peak force on solved frames and how
it changes from the paper's, and the after-the-fact check measured on every frame (the reaction
pushes the head into the glenoid: angle to the normal below 90 deg; and lies within the border).
:func:`render_stability_section` writes the report's section from it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.paper.cases import MOVEMENTS, run_movements
from shoulder_pin.results import Results

MODES: dict[str, dict[str, Any]] = {
    "off": {"stability.mode": "off"},
    "circle": {"stability.mode": "constraint", "stability.shape": "circle"},
    "ellipse": {"stability.mode": "constraint", "stability.shape": "ellipse"},
    "penalty": {"stability.mode": "penalty"},
}
"""The variants compared, as overrides of the parameters in force (their half angles and weight)."""

ROTATOR_CUFF: tuple[str, ...] = ("SS", "SC", "IS")
"""The rotator cuff muscles of the paper's model (the ones expected to rise with stability); a
model with another muscle set sums those of them it has, and says which."""


def _mode_numbers(res: Results, off: Results) -> dict[str, Any]:
    solved = res.status == "solved"
    both = solved & (off.status == "solved")
    names = res.params.muscle_names
    peak = {m: float(res.F[solved, i].max()) if solved.any() else None for i, m in enumerate(names)}
    mean_change = {
        m: float(np.mean(res.F[both, i] - off.F[both, i])) if both.any() else None
        for i, m in enumerate(names)
    }
    cuff = [m for m in ROTATOR_CUFF if m in mean_change]  # those of the model's muscle set
    s = res.summary()
    glen = res.glenoid
    return {
        "max_R_bw_pct_solved": s.max_R_bw_pct_solved,
        "n_frames": res.n_frames,
        "n_solved": s.n_solved,
        "n_infeasible": s.n_infeasible,
        "n_unstable": s.n_unstable,
        "peak_force_N": peak,
        "mean_force_change_N": mean_change,
        "rotator_cuff_muscles": cuff,
        "rotator_cuff_mean_change_N": (
            float(sum(mean_change[m] for m in cuff if mean_change[m] is not None))
            if both.any() and cuff
            else None
        ),
        "n_towards_glenoid": int(np.sum(glen.angle_rad < np.pi / 2)),
        "n_within_border": int(np.sum(glen.inside)),
        "max_angle_to_normal_deg": float(np.degrees(glen.angle_rad.max())),
        "max_angle_solved_deg": (
            float(np.degrees(glen.angle_rad[solved].max())) if solved.any() else None
        ),
    }


def stability_study(params: ModelParameters, n_frames: int) -> dict[str, Any]:
    """The four movements in each of :data:`MODES` (no load in the hand).

    Args:
        params: the parameters in force (their ``[stability]`` half angles and weight are used;
            the mode and shape are those of each variant).
        n_frames: frames per movement.

    Returns:
        {"border": the border's half angles [deg] and weight, "movements": {movement: {mode:
        numbers}}}: plain numbers for summary.json and the report.
    """
    runs = {
        mode: run_movements(params.with_overrides(over), n_frames) for mode, over in MODES.items()
    }
    st = params.stability
    out: dict[str, Any] = {
        "border": {
            "half_angle_deg": float(np.degrees(st.half_angle_rad)),
            "half_angle_si_deg": float(np.degrees(st.half_angle_si_rad)),
            "half_angle_ap_deg": float(np.degrees(st.half_angle_ap_rad)),
            "penalty_weight": st.penalty_weight,
            "shape": st.shape,
            "n_frames": n_frames,
        },
        "movements": {},
    }
    for name in MOVEMENTS:
        off = runs["off"][name]
        out["movements"][name] = {mode: _mode_numbers(runs[mode][name], off) for mode in MODES}
    return out


def _f(x: Any, nd: int = 1) -> str:
    return "-" if x is None else f"{x:.{nd}f}"


def render_stability_section(study: dict[str, Any]) -> list[str]:
    """The report's stability section (markdown lines) from :func:`stability_study`'s numbers."""
    b = study["border"]
    lines = [
        "## Glenohumeral stability (not in the paper)",
        "",
        "The paper's model has no stability; it checks afterwards that the reaction is directed"
        " towards the glenoid. Here the reaction is kept inside a border about the glenoid"
        f" normal: a circle of {b['half_angle_deg']:.1f} deg, or an ellipse of"
        f" {b['half_angle_si_deg']:.1f} deg superior-inferior and {b['half_angle_ap_deg']:.1f}"
        " deg anterior-posterior (stability ratios of concavity-compression tests; see"
        " `[stability]` in the parameter file), exactly (cutting planes, every solved frame within"
        f" 1e-3 deg), or penalized (weight {b['penalty_weight']:g}). {b['n_frames']} frames per"
        " movement, no load.",
        "",
        "| movement | mode | max R, solved [% BW] | solved / infeasible (of which only with the"
        " border) | rotator cuff mean change [N] | largest mean change | towards the glenoid"
        " | within the border | max angle to the normal, solved [deg] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, modes in study["movements"].items():
        for mode, r in modes.items():
            changes = {m: v for m, v in r["mean_force_change_N"].items() if v is not None}
            top = max(changes, key=lambda m: abs(changes[m])) if changes else None
            largest = "-" if mode == "off" or top is None else f"{top} {changes[top]:+.1f} N"
            cuff = "-" if mode == "off" else _f(r["rotator_cuff_mean_change_N"])
            if mode != "off" and r["rotator_cuff_muscles"] != list(ROTATOR_CUFF):
                summed = "+".join(r["rotator_cuff_muscles"]) or "none of " + "+".join(ROTATOR_CUFF)
                cuff += f" ({summed})"
            lines.append(
                f"| {name} | {mode} | {_f(r['max_R_bw_pct_solved'])} |"
                f" {r['n_solved']} / {r['n_infeasible']} ({r['n_unstable']}) | {cuff} |"
                f" {largest} | {r['n_towards_glenoid']} of {r['n_frames']} |"
                f" {r['n_within_border']} of {r['n_frames']} | {_f(r['max_angle_solved_deg'])} |"
            )
    lines += [
        "",
        '"Towards the glenoid" is the paper\'s after-the-fact check, measured on every frame: the'
        " reaction presses the head into the fossa (angle to the outward normal below 90 deg)."
        " With the arm hanging at the start of each movement the reaction carries the arm's"
        ' weight almost along the glenoid plane, so the first frames fail it. "Within the border"'
        f" is measured against the border of each row (the {b['shape']} of the parameters in the"
        " off and penalty rows). Frames infeasible only with the border carry the forces of"
        " least violation (best effort) and count as infeasible; the mean changes compare frames"
        " solved in both runs. Peak forces per muscle and mode are in summary.json (`stability`).",
        "",
    ]
    return lines
