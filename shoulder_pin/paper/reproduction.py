"""Section 3 of the paper, reproduced: the four movements, the 45 deg static cases, a report.

:func:`reproduce` writes, into one directory: a results table per movement (CSV), ``summary.json``
(headline numbers, the paper's values, every parameter used, the sensitivity study and the
qualitative checks), ``report.md`` (the paper's numbers beside ours, with reasons) and the figures.
"""

from __future__ import annotations

import datetime
import json
import logging
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin import __version__
from shoulder_pin.io.atomic import atomic_write_text, check_targets
from shoulder_pin.io.cells import jsonable
from shoulder_pin.io.csv_table import write_table_csv
from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.motion import BUILTIN_MOTIONS, builtin_motion, static_pose
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters, load_parameters
from shoulder_pin.paper.literature import PAPER_RESULTS, moment_arm_bands
from shoulder_pin.pipeline import analyze
from shoulder_pin.results import Results

logger = logging.getLogger(__name__)

MOVEMENTS: tuple[str, ...] = tuple(BUILTIN_MOTIONS)
"""The four movements of section 2.5, by their CLI names."""

Progress = Callable[[str], None]

SENSITIVITY: tuple[tuple[str, str, tuple[Any, ...]], ...] = (
    ("rhythm k", "rhythm.scapular_ratio", (1.0 / 3.0, 0.5)),
    ("cost weighting E", "recruitment.cost_weighting", ("stress", "force_per_pcsa", "force")),
    ("force side in Eq. 18", "reaction.force_side", ("origin", "insertion")),
    ("body weight [N]", "body.weight_N", (700.0, 750.0, 800.0)),
    ("load distance [m]", "load.distance_m", (0.35, 0.5, 0.65)),
    ("inertia I_l, I_t [kg m^2]", "arm.inertia_swap", ((0.024, 0.003), (0.003, 0.024))),
)
"""The ambiguous choices of the paper and the values the sensitivity study tries."""


def run_movements(
    params: ModelParameters, n_frames: int, movements: tuple[str, ...] = MOVEMENTS
) -> dict[str, Results]:
    """Analyze the paper's movements (no load in the hand) with ``n_frames`` frames each."""
    arm = ArmModel(params.with_overrides({"load.mass_kg": 0.0}))
    return {
        name: analyze(builtin_motion(name, n_frames), arm.params, arm=arm) for name in movements
    }


def static_45(params: ModelParameters) -> dict[str, Any]:
    """The 45 deg static comparison of section 3.2: no load, and 2 kg in the hand."""
    out: dict[str, Any] = {}
    for key, mass in (("no_load", 0.0), ("load_2kg", 2.0)):
        res = analyze(static_pose(45.0), params.with_overrides({"load.mass_kg": mass}))
        out[f"{key}_R_bw_pct"] = float(res.R_bw_pct[0])
        out[f"{key}_status"] = str(res.status[0])
    out["load_distance_m"] = params.load_distance_m
    return out


def load_distance_for(params: ModelParameters, target_bw_pct: float) -> float | None:
    """The load distance at which 2 kg at 45 deg gives ``target_bw_pct`` (bisection), or None."""

    def f(d: float) -> float:
        p = params.with_overrides({"load.mass_kg": 2.0, "load.distance_m": d})
        res = analyze(static_pose(45.0), p)
        return float(res.R_bw_pct[0]) - target_bw_pct

    lo, hi = 0.05, 1.0
    f_lo, f_hi = f(lo), f(hi)
    if f_lo > 0 or f_hi < 0:
        return None
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def moment_arm_crossings(params: ModelParameters) -> dict[str, float | None]:
    """Elevation [deg] where AD and PD start elevating (W_theta < 0) in scapular-plane abduction."""
    elev = np.arange(0.0, 180.0 + 1e-9, 0.5)
    q = np.zeros((elev.size, 3))
    q[:, 1] = -np.radians(elev)
    W = moment_arms(muscle_paths(params, q)).W[:, 1, :]
    out: dict[str, float | None] = {}
    for name in ("AD", "PD"):
        col = W[:, params.muscle_names.index(name)]
        neg = np.flatnonzero(col < 0)
        out[f"{name}_elevating_from_deg"] = float(elev[neg[0]]) if neg.size else None
    return out


def _headline(params: ModelParameters, n_frames: int) -> dict[str, Any]:
    runs = run_movements(params, n_frames)
    row: dict[str, Any] = {}
    for name, res in runs.items():
        s = res.summary()
        row[f"{name}.max_R_bw_pct"] = s["max_R_bw_pct"]
        row[f"{name}.n_infeasible"] = s["n_infeasible"]
    st = static_45(params)
    row["static_45deg.no_load_R_bw_pct"] = st["no_load_R_bw_pct"]
    row["static_45deg.load_2kg_R_bw_pct"] = st["load_2kg_R_bw_pct"]
    row.update(moment_arm_crossings(params))
    return row


def sensitivity(
    params: ModelParameters, n_frames: int = 150, progress: Progress | None = None
) -> list[dict[str, Any]]:
    """Headline numbers for each value of each ambiguous choice (one choice changed at a time)."""
    rows = []
    base = params.summary()
    base_row: dict[str, Any] | None = None  # the defaults recur in every group: compute once
    for label, key, values in SENSITIVITY:
        for value in values:
            if key == "arm.inertia_swap":
                over = {
                    "arm.inertia_longitudinal_kgm2": value[0],
                    "arm.inertia_transverse_kgm2": value[1],
                }
                shown = f"I_l = {value[0]:g}, I_t = {value[1]:g}"
                is_default = math.isclose(value[0], params.inertia_longitudinal_kgm2)
            else:
                over = {key: value}
                shown = f"{value:.4g}" if isinstance(value, float) else str(value)
                current = params.summary()[key]
                is_default = (
                    math.isclose(value, current) if isinstance(value, float) else value == current
                )
            if progress:
                progress(f"sensitivity: {label} = {shown}")
            row = {"choice": label, "key": key, "value": shown, "default": bool(is_default)}
            variant = params.with_overrides(over)
            if variant.summary() == base:
                if base_row is None:
                    base_row = _headline(variant, n_frames)
                row.update(base_row)
            else:
                row.update(_headline(variant, n_frames))
            rows.append(row)
    return rows


def _at_elevations(res: Results, values: np.ndarray, elev: np.ndarray) -> np.ndarray:
    e = res.motion.elevation_deg()
    return np.interp(elev, e, values)


def _check(section: str, statement: str, passed: bool, evidence: str) -> dict[str, Any]:
    return {
        "section": section,
        "statement": statement,
        "passed": bool(passed),
        "evidence": evidence,
    }


def qualitative_checks(runs: Mapping[str, Results]) -> list[dict[str, Any]]:
    """The qualitative statements of sections 3.2-3.5, each checked with its evidence."""
    slow, rot = runs["slow-abduction"], runs["slow-abduction-rotation"]
    fast, vivo = runs["fast-abduction"], runs["invivo-abduction"]
    names = slow.params.muscle_names
    ix = {n: i for i, n in enumerate(names)}
    checks = []

    e = slow.motion.elevation_deg()
    moving = e > 5.0
    top = np.argmax(slow.F[moving], axis=1)
    share = float(np.mean(top == ix["MD"]))
    checks.append(
        _check(
            "3.2",
            "In slow abduction the MD is the dominant muscle",
            share >= 0.8,
            f"MD has the largest force on {100 * share:.0f} % of frames above 5 deg",
        )
    )
    below = e < 90.0
    adpd = float(np.max(slow.F_pct_max[below][:, [ix["AD"], ix["PD"]]]))
    checks.append(
        _check(
            "3.2",
            "AD and PD are almost inactive below 90 deg",
            adpd < 15.0,
            f"max AD/PD force below 90 deg: {adpd:.1f} % of F_max (threshold 15 %)",
        )
    )
    arm_moment = np.sin(np.radians(e))
    corr = {n: float(np.corrcoef(slow.F[:, ix[n]], arm_moment)[0, 1]) for n in ("SS", "SC", "IS")}
    checks.append(
        _check(
            "3.2",
            "SS, SC and IS follow the sinusoidal shape of the arm-weight moment",
            min(corr.values()) > 0.9,
            "correlation with sin(elevation): "
            + ", ".join(f"{n} {c:.2f}" for n, c in corr.items()),
        )
    )
    c_r = float(np.corrcoef(slow.R_bw_pct, arm_moment)[0, 1])
    checks.append(
        _check(
            "3.2",
            "The reaction follows the sinusoidal shape of the arm-weight moment",
            c_r > 0.9,
            f"correlation of |R| with sin(elevation): {c_r:.2f}",
        )
    )

    def peak(res: Results, n: str) -> float:
        return float(res.F[res.status == "solved", ix[n]].max())

    checks.append(
        _check(
            "3.3",
            "With conjunct rotation the IS is much more active",
            peak(rot, "IS") > 1.5 * peak(slow, "IS"),
            f"peak IS {peak(rot, 'IS'):.0f} N vs {peak(slow, 'IS'):.0f} N without rotation"
            " (solved frames)",
        )
    )
    checks.append(
        _check(
            "3.3",
            "The IS activation goes with AD activation",
            peak(rot, "AD") > peak(slow, "AD"),
            f"peak AD {peak(rot, 'AD'):.0f} N vs {peak(slow, 'AD'):.0f} N without rotation",
        )
    )
    e_rot = rot.motion.elevation_deg()
    sc_after = float(np.max(rot.F_pct_max[(e_rot > 90.0) & (rot.status == "solved"), ix["SC"]]))
    checks.append(
        _check(
            "3.3",
            "The SC is less active, even inactive after 90 deg",
            peak(rot, "SC") < peak(slow, "SC") and sc_after < 2.0,
            f"peak SC {peak(rot, 'SC'):.0f} N vs {peak(slow, 'SC'):.0f} N; max SC above 90 deg"
            f" {sc_after:.1f} % of F_max (threshold 2 %)",
        )
    )
    pd_max = float(np.max(rot.F_pct_max[rot.status == "solved", ix["PD"]]))
    checks.append(
        _check(
            "3.3",
            "The PD is completely inactive",
            pd_max < 1.0,
            f"max PD force {pd_max:.1f} % of F_max on solved frames (threshold 1 %)",
        )
    )
    s_slow, s_fast = slow.summary(), fast.summary()
    diff = s_fast["max_R_bw_pct"] - s_slow["max_R_bw_pct"]
    checks.append(
        _check(
            "3.4",
            "Fast abduction does not change the maximal reaction",
            abs(diff) < 5.0,
            f"max R {s_fast['max_R_bw_pct']:.1f} vs {s_slow['max_R_bw_pct']:.1f} % BW"
            f" ({diff:+.1f}; threshold 5 % BW)",
        )
    )
    low = np.linspace(0.0, 30.0, 31)
    r_fast = _at_elevations(fast, fast.R_bw_pct, low)
    r_slow = _at_elevations(slow, slow.R_bw_pct, low)
    checks.append(
        _check(
            "3.4",
            "Fast abduction raises the joint force at low abduction angles",
            bool(np.mean(r_fast - r_slow) > 5.0),
            f"mean R over 0-30 deg: {r_fast.mean():.1f} (fast) vs {r_slow.mean():.1f} % BW (slow)",
        )
    )
    s_vivo = vivo.summary()
    checks.append(
        _check(
            "3.5",
            "The in vivo-like movement lowers the maximal reaction",
            s_vivo["max_R_bw_pct"] < s_fast["max_R_bw_pct"],
            f"max R {s_vivo['max_R_bw_pct']:.1f} vs {s_fast['max_R_bw_pct']:.1f} % BW (fast);"
            " our substitute curve, not the recorded one",
        )
    )
    r0_vivo, r0_fast = float(vivo.R_bw_pct[0]), float(fast.R_bw_pct[0])
    checks.append(
        _check(
            "3.5",
            "... and the reaction is much lower at the beginning of the movement",
            r0_vivo < 0.5 * r0_fast,
            f"R at the start (0 deg, t = 0): {r0_vivo:.1f} vs {r0_fast:.1f} % BW (fast)",
        )
    )
    return checks


def literature_comparison(params: ModelParameters) -> list[dict[str, Any]]:
    """Our elevation moment arms (abductor positive, mm) at the literature's glenohumeral angles."""
    bands = moment_arm_bands()
    k = params.scapular_ratio
    rows = []
    for name, ang, lo, hi in zip(
        bands["muscle"], bands["angle_deg"], bands["low_mm"], bands["high_mm"], strict=True
    ):
        elev = ang / (1.0 - k)
        q = np.array([[0.0, -math.radians(elev), 0.0]])
        w = -1e3 * moment_arms(muscle_paths(params, q)).W[0, 1, params.muscle_names.index(name)]
        rows.append(
            {
                "muscle": str(name),
                "glenohumeral_deg": float(ang),
                "elevation_deg": float(elev),
                "ours_mm": float(w),
                "low_mm": float(lo),
                "high_mm": float(hi),
                "within_2mm": bool(lo - 2.0 <= w <= hi + 2.0),
            }
        )
    return rows


def _fmt(x: Any, nd: int = 1) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{nd}f}"
    return str(x)


def _report(summary: dict[str, Any]) -> str:
    p = summary["parameters"]
    paper = summary["paper"]
    st = summary["static_45deg"]
    crossings = summary["moment_arm_crossings"]
    lines = [
        "# Reproduction of section 3 of Terrier et al. (2010)",
        "",
        f"Made by `shoulder-pin reproduce` (shoulder_pin {summary['version']}) on"
        f" {summary['created']}, {p['n_frames']} frames per movement,"
        f" formulation `{p['formulation']}`. Figures: `moment_arms.png` (Fig. 3),"
        " `forces.png` (Fig. 4), `kinematics.png` (Fig. 2). Tables: `<movement>.csv`.",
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
        f"AD becomes elevating from {_fmt(crossings['AD_elevating_from_deg'])}"
        f" deg and PD from {_fmt(crossings['PD_elevating_from_deg'])} deg"
        f" with k = {p['rhythm.scapular_ratio']:.3g} (paper: about 30 and 110 deg). The sensitivity"
        " table shows the crossings for k = 1/2.",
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
            f"| {c['section']} | {c['statement']} | {'yes' if c['passed'] else '**no**'} |"
            f" {c['evidence']} | {'yes' if c2['passed'] else '**no**'} | {c2['evidence']} |"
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


def _reasons(summary: dict[str, Any]) -> dict[str, str]:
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


FIGURES: tuple[str, ...] = ("moment_arms.png", "forces.png", "kinematics.png")
"""The figures :func:`reproduce` draws (Fig. 3, Fig. 4, Fig. 2)."""


def output_paths(out_dir: str | Path, *, figures: bool = True) -> list[Path]:
    """Every file :func:`reproduce` writes into ``out_dir``, in the order it writes them."""
    out = Path(out_dir)
    paths = [out / f"{name}.csv" for name in MOVEMENTS]
    if figures:
        paths += [out / name for name in FIGURES]
    return [*paths, out / "report.md", out / "summary.json"]


def reproduce(
    out_dir: str | Path,
    params: ModelParameters | None = None,
    *,
    n_frames: int = 400,
    sensitivity_frames: int = 150,
    figures: bool = True,
    force: bool = False,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run section 3 of the paper and write the tables, summary.json, report.md and figures.

    Args:
        out_dir: output directory (created).
        params: the model; None loads the defaults.
        n_frames: frames per movement.
        sensitivity_frames: frames per movement in the sensitivity study.
        figures: draw the PNG figures (needs matplotlib, the ``plots`` extra).
        force: overwrite existing outputs.
        progress: called with a short message at each step (the CLI prints them).

    Returns:
        The summary (as written to summary.json).

    Raises:
        OutputExistsError: some outputs exist and ``force`` is false; checked before anything is
            computed or written (see :func:`output_paths`), so no output is half replaced.
        OutputError: an output cannot be written (e.g. ``out_dir`` is a file).
    """
    check_targets(output_paths(out_dir, figures=figures), force=force)
    params = params if params is not None else load_parameters()
    out = Path(out_dir)
    say = progress or (lambda msg: logger.info("%s", msg))
    say("movements: " + ", ".join(MOVEMENTS))
    runs = run_movements(params, n_frames)
    summary: dict[str, Any] = {
        "version": __version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    for name, res in runs.items():
        summary[name] = res.summary()
    say("static 45 deg cases")
    summary["static_45deg"] = static_45(params)
    summary["paper"] = PAPER_RESULTS
    summary["parameters"] = {
        **params.summary(),
        "n_frames": n_frames,
        "formulation": "body",
        "continuous_paths": True,
    }
    summary["moment_arm_crossings"] = moment_arm_crossings(params)
    summary["literature_moment_arms"] = literature_comparison(params)
    summary["qualitative"] = qualitative_checks(runs)
    say("qualitative checks again with rhythm k = 1/2")
    summary["qualitative_rhythm_one_half"] = qualitative_checks(
        run_movements(params.with_overrides({"rhythm.scapular_ratio": 0.5}), n_frames)
    )
    say("load distance that gives the paper's 95 % BW")
    summary["load_distance_for_paper_2kg_m"] = load_distance_for(
        params, PAPER_RESULTS["static_45deg"]["load_2kg_R_bw_pct"]
    )
    summary["sensitivity_frames"] = sensitivity_frames
    summary["sensitivity"] = sensitivity(params, sensitivity_frames, say)
    summary["reasons"] = _reasons(summary)

    for name, res in runs.items():
        write_table_csv(out / f"{name}.csv", res.columns(), metadata=res.metadata(), force=force)
    if figures:
        say("figures")
        from shoulder_pin.viz.plots import plot_forces, plot_kinematics, plot_moment_arms

        elev = np.arange(0.0, 180.0 + 1e-9, 1.0)
        q = np.zeros((elev.size, 3))
        q[:, 1] = -np.radians(elev)
        W = moment_arms(muscle_paths(params, q)).W
        plot_moment_arms(
            elev,
            W,
            params.muscle_names,
            out / FIGURES[0],
            literature=moment_arm_bands(),
            scapular_ratio=params.scapular_ratio,
            force=force,
        )
        plot_forces(runs, out / FIGURES[1], force=force)
        plot_kinematics(runs, out / FIGURES[2], force=force)
    atomic_write_text(out / "report.md", _report(summary), force=force)
    atomic_write_text(
        out / "summary.json",
        json.dumps(jsonable(summary), indent=2) + "\n",
        force=force,
    )
    return summary
