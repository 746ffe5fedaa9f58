"""report.md: the paper's numbers beside ours, with reasons, built from the reproduction summary."""

from __future__ import annotations

from typing import Any

from shoulder_pin.model.muscle_parameters import MUSCLE_NAMES as PAPER_MUSCLES
from shoulder_pin.paper.cases import MOVEMENTS
from shoulder_pin.paper.stability import render_stability_section


def _fmt(x: Any, nd: int = 1) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{nd}f}"
    return str(x)


_FIGURE_CAPTIONS = {
    "moment_arms.png": "Fig. 3",
    "forces.png": "Fig. 4",
    "kinematics.png": "Fig. 2",
}


def _figures_line(summary: dict[str, Any]) -> str:
    """The figures this run drew (``summary["figures"]``), or that it drew none."""
    drawn = summary.get("figures", list(_FIGURE_CAPTIONS))
    if not drawn:
        return "No figures (matplotlib is not installed: the `plots` extra)."
    return (
        "Figures: " + ", ".join(f"`{f}` ({_FIGURE_CAPTIONS.get(f, 'figure')})" for f in drawn) + "."
    )


def _verdict(check: dict[str, Any]) -> str:
    """yes, **no**, n/a (the model lacks a muscle the statement names) or not evaluated."""
    passed = check["passed"]
    if passed is None:
        return "n/a" if str(check["evidence"]).startswith("not applicable") else "not evaluated"
    return "yes" if passed else "**no**"


def _muscle_set_line(summary: dict[str, Any]) -> str:
    names = summary.get("muscles", list(PAPER_MUSCLES))
    line = f"Muscles ({len(names)}, in column order): {', '.join(names)}."
    if tuple(names) != PAPER_MUSCLES:
        line += (
            f" Not the paper's six ({', '.join(PAPER_MUSCLES)}): its statements about muscles"
            " this model lacks are marked n/a, and the paper's numbers are for its own muscles."
        )
    return line


def _crossings_line(summary: dict[str, Any]) -> str:
    names = summary.get("muscles", list(PAPER_MUSCLES))
    crossings = summary["moment_arm_crossings"]
    k = summary["parameters"]["rhythm.scapular_ratio"]
    if "AD" not in names or "PD" not in names:
        return (
            "The paper's AD and PD sign changes (about 30 and 110 deg): not applicable, the model"
            " has no muscle named AD or PD."
        )
    return (
        f"AD becomes elevating from {_fmt(crossings['AD_elevating_from_deg'])}"
        f" deg and PD from {_fmt(crossings['PD_elevating_from_deg'])} deg"
        f" with k = {k:.3g} (paper: about 30 and 110 deg). The sensitivity"
        " table shows the crossings for k = 1/2."
    )


def render_report(summary: dict[str, Any]) -> str:
    """The text of report.md (markdown) from the summary that ``reproduce`` builds."""
    p = summary["parameters"]
    paper = summary["paper"]
    st = summary["static_45deg"]
    lines = [
        "# Reproduction of section 3 of Terrier et al. (2010)",
        "",
        f"Made by `shoulder-pin reproduce` (shoulder_pin {summary['version']}) on"
        f" {summary['created']}, {p['n_frames']} frames per movement,"
        f" formulation `{p['formulation']}`. {_figures_line(summary)} Tables: `<movement>.csv`.",
        "",
        _muscle_set_line(summary),
        "",
        "## Headline numbers",
        "",
        "| quantity | paper [% BW] | ours [% BW] | at elevation [deg] | infeasible frames"
        " | why they differ |",
        "|---|---|---|---|---|---|",
    ]
    reasons = summary["reasons"]
    for name in MOVEMENTS:
        s = summary[name]
        solved = s.get("max_R_bw_pct_solved")
        ours = _fmt(s["max_R_bw_pct"])
        if s["n_infeasible"]:
            ours += f" (solved frames only: {_fmt(solved)})"
        lines.append(
            f"| {name}: max reaction | {_fmt(paper[name]['max_R_bw_pct'], 0)} | {ours} |"
            f" {_fmt(s['elevation_at_max_deg'], 0)} | {s['n_infeasible']} of {s['n_frames']} |"
            f" {reasons.get(name, '')} |"
        )
    lines.append(
        f"| 45 deg static, no load | {_fmt(paper['static_45deg']['no_load_R_bw_pct'], 0)}"
        f" (in vivo 50) | {_fmt(st['no_load_R_bw_pct'])} | 45 | 0 | {reasons['static_no_load']} |"
    )
    lines.append(
        f"| 45 deg static, 2 kg in the hand | {_fmt(paper['static_45deg']['load_2kg_R_bw_pct'], 0)}"
        f" (in vivo 90) | {_fmt(st['load_2kg_R_bw_pct'])} | 45 | 0 | {reasons['static_load']} |"
    )
    lines += [
        "",
        "Infeasible frames are frames where no set of forces within 0 <= F <= F_max produces the"
        " required moment; their forces are the best effort (least moment violation) and they are"
        " counted above, never dropped. The maximum over all frames includes them; the maximum"
        " over solved frames is given beside it.",
        "",
        "## Moment arms (section 3.1)",
        "",
        _crossings_line(summary),
        "",
        "Elevation moment arms beside the cadaveric data (a band for SS, single curves for the"
        " others, IS left out by the source; abductor positive, mm; glenohumeral"
        " angle converted to elevation with the rhythm):",
        "",
        "| muscle | GH angle [deg] | ours [mm] | literature [mm] | within 2 mm |",
        "|---|---|---|---|---|",
    ]
    for row in summary["literature_moment_arms"]:
        band = (
            f"{row['low_mm']:g}"
            if row["low_mm"] == row["high_mm"]
            else f"{row['low_mm']:g} to {row['high_mm']:g}"
        )
        lines.append(
            f"| {row['muscle']} | {row['glenohumeral_deg']:g} | {row['ours_mm']:.1f} | {band} |"
            f" {'yes' if row['within_2mm'] else 'no'} |"
        )
    lines += [
        "",
        "## Qualitative statements of sections 3.2-3.5",
        "",
        f"Checked with the parameters above (k = {p['rhythm.scapular_ratio']:.3g}) and again with"
        " the other reading of the rhythm, k = 1/2.",
        "",
        "| section | statement | holds | evidence | holds, k = 1/2 | evidence, k = 1/2 |",
        "|---|---|---|---|---|---|",
    ]
    for c, c2 in zip(summary["qualitative"], summary["qualitative_rhythm_one_half"], strict=True):
        lines.append(
            f"| {c['section']} | {c['statement']} | {_verdict(c)} |"
            f" {c['evidence']} | {_verdict(c2)} | {c2['evidence']} |"
        )
    lines += [
        "",
        "## Sensitivity to the ambiguous choices",
        "",
        f"One choice changed at a time from the defaults ({summary['sensitivity_frames']} frames"
        " per movement). Reaction maxima in % BW; (n) = infeasible frames.",
        "",
        "| choice | value | slow | slow + rotation | fast | in vivo-like | 45 deg | 45 deg + 2 kg |"
        " AD / PD elevating from [deg] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in summary["sensitivity"]:
        cells = []
        for name in MOVEMENTS:
            v = _fmt(r[f"{name}.max_R_bw_pct"])
            n = r[f"{name}.n_infeasible"]
            cells.append(v + (f" ({n})" if n else ""))
        mark = " (default)" if r["default"] else ""
        lines.append(
            f"| {r['choice']} | {r['value']}{mark} | "
            + " | ".join(cells)
            + f" | {_fmt(r['static_45deg.no_load_R_bw_pct'])}"
            f" | {_fmt(r['static_45deg.load_2kg_R_bw_pct'])}"
            f" | {_fmt(r['AD_elevating_from_deg'], 0)} / {_fmt(r['PD_elevating_from_deg'], 0)} |"
        )
    d95 = summary.get("load_distance_for_paper_2kg_m")
    if "stability" in summary:
        lines += ["", *render_stability_section(summary["stability"])]
    lines += [
        "",
        "## Notes",
        "",
        "- The paper's 95 % BW with 2 kg at 45 deg is reached with the load at"
        f" {_fmt(d95, 2)} m from the joint; we keep {_fmt(st['load_distance_m'], 2)} m"
        " (anthropometry: the hand's centre for a 1.75 m adult) and do not tune it.",
        "- The in vivo curve of movement 4 was not published: `invivo-abduction` is our"
        " minimum-jerk substitute (0 to 150 deg in 1 s, zero velocity and acceleration at the"
        " start). Any recorded curve can be run with `shoulder-pin simulate FILE`.",
        "- Body weight 750 N (the arm's 37.5 N is 5 % BW in Dempster's tables) is not stated in"
        " the paper; every % BW scales with it.",
        "",
        "## Parameters used",
        "",
        "| key | value |",
        "|---|---|",
    ]
    for key, value in p.items():
        lines.append(f"| `{key}` | {value} |")
    return "\n".join(lines) + "\n"


def reasons_for(summary: dict[str, Any]) -> dict[str, str]:
    """Why each headline number differs from the paper's, keyed by movement or static case."""
    rot = summary["slow-abduction-rotation"]
    st = summary["static_45deg"]
    d95 = summary.get("load_distance_for_paper_2kg_m")
    return {
        "slow-abduction": "unstated BW (750 N) and rhythm; shape matches (see checks)",
        "slow-abduction-rotation": (
            f"{rot['n_infeasible']} frames above"
            f" {_fmt(rot.get('infeasible_elevation_range_deg', [None])[0], 0)} deg are infeasible"
            " here (external rotation at high elevation needs more IS/AD than F_max allows); the"
            " paper reports no such frames"
            if rot["n_infeasible"]
            else "see sensitivity"
        ),
        "fast-abduction": "same model; the maximum again near 80-90 deg",
        "invivo-abduction": "our substitute curve, not the unpublished recording",
        "static_no_load": "unstated BW and rhythm (see sensitivity)",
        "static_load": (
            f"unstated load distance: {_fmt(st['load_distance_m'], 2)} m here; the paper's value"
            f" corresponds to {_fmt(d95, 2)} m"
        ),
    }
