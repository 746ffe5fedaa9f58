"""report.md: the paper's numbers beside ours, built only from the run's data and parameters.

Every number and every verdict in the report comes from the summary that
:func:`~shoulder_pin.paper.reproduction.reproduce` builds (the run's results and parameters); the
fixed prose is only what is true for any input (definitions, what the paper says).
"""

from __future__ import annotations

from typing import Any

from shoulder_pin.model.muscle_parameters import MUSCLE_NAMES as PAPER_MUSCLES
from shoulder_pin.model.parameters import load_parameters
from shoulder_pin.paper.movements import INVIVO_DURATION_S, MOVEMENTS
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


def _default_note(key: str, value: float, why: str) -> str:
    """``why`` when ``value`` is the packaged default's, else a note that the run set it."""
    default = load_parameters().summary()[key]
    if abs(float(value) - float(default)) <= 1e-12 * max(1.0, abs(float(default))):
        return why
    return f"set for this run (the packaged default is {default:g})"


def _headline_rows(summary: dict[str, Any]) -> list[str]:
    paper = summary["paper"]
    n_checks = len(summary["qualitative"])
    n_pass = sum(bool(c["passed"]) for c in summary["qualitative"])
    lines = []
    for name, h in summary["headlines"].items():
        s = h.summary
        notes = []
        if s.n_infeasible:
            bands = ", ".join(f"{lo:.1f}-{hi:.1f} deg" for lo, hi in h.bands_deg)
            notes.append(
                f"infeasible from {bands} (edges located by bisection in time); the paper"
                " reports no infeasible frame"
            )
            if h.at_band_edge:
                notes.append("the maximum is the limit of the feasible reaction at a band's edge")
            notes.append(f"all frames with best-effort forces: {s.max_R_bw_pct:.1f} % BW")
        if s.n_failed:
            notes.append(f"{s.n_failed} frames failed (not verified)")
        ours, ref = h.max_R_bw_pct, paper.max_R_bw_pct[name]
        if ours is not None:
            notes.append(f"{ours - ref:+.1f} % BW from the paper")
        lines.append(
            f"| {name}: max reaction | {ref:.0f} | {_fmt(ours)} | {_fmt(h.elevation_at_max_deg, 0)}"
            f" | {s.n_infeasible} of {s.n_frames} | {'; '.join(notes)} |"
        )
    for case, ref, vivo in zip(
        summary["cases_45"],
        (paper.case_no_load_R_bw_pct, paper.case_load_R_bw_pct),
        (paper.in_vivo_no_load_R_bw_pct, paper.in_vivo_load_R_bw_pct),
        strict=True,
    ):
        what = (
            "no load"
            if case.load_mass_kg == 0
            else f"{case.load_mass_kg:g} kg at {case.load_distance_m:.2f} m"
        )
        n_bad = int(case.moving_status != "solved") + int(case.static_status != "solved")
        lines.append(
            f"| {paper.case_elevation_deg:g} deg, {what} | {ref:.0f} (in vivo {vivo:.0f}) |"
            f" {case.moving_R_bw_pct:.1f} (static pose: {case.static_R_bw_pct:.1f}) |"
            f" {paper.case_elevation_deg:g} | {n_bad} of 2 | frame of the slow abduction at"
            f" t = {case.time_s:.2f} s (arm moving), static pose beside it;"
            f" {case.moving_R_bw_pct - ref:+.1f} % BW from the paper |"
        )
    lines.append("")
    lines.append(
        f"Shape: {n_pass} of {n_checks} qualitative statements of the paper hold with these"
        " parameters (see below)."
    )
    return lines


def _crossing_lines(summary: dict[str, Any]) -> list[str]:
    k = summary["parameters"]["rhythm.scapular_ratio"]
    if not summary["moment_arm_crossings"]:
        return [
            "The paper's AD and PD sign changes (about 30 and 110 deg): not applicable, the model"
            " has no muscle named AD or PD."
        ]
    lines = [
        "| muscle | elevating from [deg] | paper (Fig. 3) [deg] | difference [deg] |"
        " glenohumeral angle [deg] | k that puts it at the paper's angle |",
        "|---|---|---|---|---|---|",
    ]
    for c in summary["moment_arm_crossings"]:
        diff = None if c.elevation_deg is None else c.elevation_deg - c.paper_deg
        implied = None if c.glenohumeral_deg is None else 1.0 - c.glenohumeral_deg / c.paper_deg
        lines.append(
            f"| {c.muscle} | {_fmt(c.elevation_deg)} | {c.paper_deg:g} | {_fmt(diff, 1)} |"
            f" {_fmt(c.glenohumeral_deg)} | {_fmt(implied, 3)} |"
        )
    lines += [
        "",
        f"This run uses k = {k:.4g}. The glenohumeral angle of a crossing does not depend on k"
        " (the scapula's rotation is common to origin and sphere); the humerothoracic angle is"
        " glenohumeral / (1 - k).",
    ]
    return lines


def render_report(summary: dict[str, Any]) -> str:
    """The text of report.md (markdown) from the summary that ``reproduce`` builds."""
    p = summary["parameters"]
    paper = summary["paper"]
    lines = [
        "# Reproduction of section 3 of Terrier et al. (2010)",
        "",
        f"Made by `shoulder-pin reproduce` (shoulder_pin {summary['version']}) on"
        f" {summary['created']}, {p['n_frames']} frames per movement,"
        f" formulation `{p['formulation']}`, rhythm k = {p['rhythm.scapular_ratio']:.4g},"
        f" body weight {p['body.weight_N']:g} N. {_figures_line(summary)}"
        " Tables: `<movement>.csv`.",
        "",
        _muscle_set_line(summary),
        "",
        "## Headline numbers",
        "",
        "Our maximum is over the feasible part of each movement: its solved frames and, where a"
        " band of frames is infeasible (no forces within 0 <= F <= F_max produce the required"
        " moment), the limit of the reaction at the band's edges, located by bisection in time so"
        " that it does not depend on the sampling. Infeasible frames keep their best-effort"
        " forces in the tables and are counted, never dropped.",
        "",
        "| quantity | paper [% BW] | ours [% BW] | at elevation [deg] | infeasible frames"
        " | notes |",
        "|---|---|---|---|---|---|",
        *_headline_rows(summary),
        "",
        "## Moment arms (section 3.1)",
        "",
        *_crossing_lines(summary),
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
    k2 = summary["other_rhythm_k"]
    lines += [
        "",
        "## Qualitative statements of sections 3.2-3.5",
        "",
        f"Checked with the parameters above (k = {p['rhythm.scapular_ratio']:.4g}) and again with"
        f" the other reading of the rhythm, k = {k2:.4g}.",
        "",
        f"| section | statement | holds | evidence | holds, k = {k2:.3g} |"
        f" evidence, k = {k2:.3g} |",
        "|---|---|---|---|---|---|",
    ]
    for c, c2 in zip(summary["qualitative"], summary["qualitative_other_rhythm"], strict=True):
        lines.append(
            f"| {c['section']} | {c['statement']} | {_verdict(c)} |"
            f" {c['evidence']} | {_verdict(c2)} | {c2['evidence']} |"
        )
    labels = [MOVEMENTS[name].label for name in summary["headlines"]]
    lines += [
        "",
        "## Sensitivity to the ambiguous choices",
        "",
        f"One choice changed at a time from this run's parameters ({summary['sensitivity_frames']}"
        " frames per movement). Reaction maxima over the feasible part (solved frames and band"
        f" edges) in % BW; (n) = infeasible frames; the {paper.case_elevation_deg:g} deg cases"
        " are the slow movement's frame.",
        "",
        "| choice | value | "
        + " | ".join(labels)
        + f" | {paper.case_elevation_deg:g} deg | {paper.case_elevation_deg:g} deg +"
        f" {paper.load_mass_kg:g} kg | AD / PD elevating from [deg] |",
        "|---|---|" + "---|" * len(labels) + "---|---|---|",
    ]
    for r in summary["sensitivity"]:
        cells = []
        for name in summary["headlines"]:
            n = r[f"{name}.n_infeasible"]
            cells.append(_fmt(r[f"{name}.max_R_bw_pct"]) + (f" ({n})" if n else ""))
        mark = " (this run)" if r["default"] else ""
        lines.append(
            f"| {r['choice']} | {r['value']}{mark} | "
            + " | ".join(cells)
            + f" | {_fmt(r['case_45.no_load_R_bw_pct'])} | {_fmt(r['case_45.load_R_bw_pct'])}"
            f" | {_fmt(r.get('AD_elevating_from_deg'), 0)}"
            f" / {_fmt(r.get('PD_elevating_from_deg'), 0)} |"
        )
    if "stability" in summary:
        lines += ["", *render_stability_section(summary["stability"])]
    lines += [
        "",
        "## The in vivo stand-in's duration",
        "",
        "The recorded curve of movement 4 is not published; the paper says it lasted about as"
        f" long as the fast movement ({MOVEMENTS['fast-abduction'].end_time_s:.2f} s to"
        " 150 deg). Our stand-in is a minimum-jerk rise to 150 deg (zero velocity and"
        f" acceleration at the start) of {INVIVO_DURATION_S:g} s. Its maximum reaction against"
        " its duration, with these parameters:",
        "",
        "| duration [s] | max reaction [% BW] | at elevation [deg] | infeasible frames |",
        "|---|---|---|---|",
    ]
    for d, h in summary["invivo_durations"]:
        lines.append(
            f"| {d:g} | {_fmt(h.max_R_bw_pct)} | {_fmt(h.elevation_at_max_deg, 0)} |"
            f" {h.summary.n_infeasible} of {h.summary.n_frames} |"
        )
    feasible = [d for d, h in summary["invivo_durations"] if h.summary.n_infeasible == 0]
    lines += [
        "",
        (
            f"The shortest tabulated duration feasible on every frame: {min(feasible):g} s"
            f" (the stand-in's is {INVIVO_DURATION_S:g} s)."
            if feasible
            else "No tabulated duration is feasible on every frame with these parameters."
        ),
    ]
    d95 = summary.get("load_distance_for_paper_load_m")
    dist = p["load.distance_m"]
    bw = p["body.weight_N"]
    lines += [
        "",
        "## Notes",
        "",
        f"- The paper's {paper.case_load_R_bw_pct:g} % BW with {paper.load_mass_kg:g} kg at"
        f" {paper.case_elevation_deg:g} deg is reached here with the load at {_fmt(d95, 2)} m from"
        f" the joint; this run puts it at {dist:.2f} m ("
        + _default_note(
            "load.distance_m", dist, "the hand's centre of a 1.75 m adult, anthropometry"
        )
        + "); not tuned.",
        f"- Body weight {bw:g} N ("
        + _default_note(
            "body.weight_N",
            bw,
            "not stated in the paper: the arm's 37.5 N is 5 % BW in Dempster's tables",
        )
        + "); every % BW scales with it.",
        "",
        "## Parameters used",
        "",
        "| key | value |",
        "|---|---|",
    ]
    for key, value in p.items():
        lines.append(f"| `{key}` | {value} |")
    return "\n".join(lines) + "\n"
