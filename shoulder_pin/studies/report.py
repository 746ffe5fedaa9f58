"""A study's ``summary.json`` and ``report.md``: quantiles, infeasibility, Sobol' indices, figures.

Everything here is computed from the assembled tables and the spec (and, for the nominal curves,
one run at the base parameters), so a resumed study writes the same bytes as an uninterrupted one.
Sobol' indices (``sobol`` design) come from ``SALib.analyze.sobol`` (first and total order, 95 %
bootstrap confidence intervals seeded by the spec's seed).
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin.io.atomic import atomic_write_text
from shoulder_pin.io.cells import jsonable
from shoulder_pin.paper.literature import PAPER
from shoulder_pin.studies.design import salib_problem
from shoulder_pin.studies.worker import Plan, metric_names, nominal

logger = logging.getLogger(__name__)

QUANTILES: tuple[float, ...] = (0.05, 0.25, 0.5, 0.75, 0.95)
"""Quantiles reported for every input and output column."""


def _stats(values: np.ndarray) -> dict[str, Any]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return {"n": 0}
    out: dict[str, Any] = {"n": int(v.size), "mean": float(v.mean()), "sd": float(v.std())}
    out["min"], out["max"] = float(v.min()), float(v.max())
    for q, x in zip(QUANTILES, np.quantile(v, QUANTILES), strict=True):
        out[f"p{round(100 * q)}"] = float(x)
    return out


def _column(table, name: str) -> np.ndarray:
    return table.column(name).to_numpy(zero_copy_only=False).astype(float)


def sobol_indices(plan: Plan, samples) -> dict[str, Any]:
    """First- and total-order indices of every output metric, per variable (SALib).

    Returns:
        output -> variable -> {S1, S1_conf, ST, ST_conf}; or output -> {"note": why not computed}.
    """
    from SALib.analyze import sobol

    spec = plan.spec
    problem = salib_problem(spec)
    scalars, _ = metric_names(plan)
    out: dict[str, Any] = {}
    for name in scalars:
        if name.endswith(("peak_elevation_deg", "n_failed", "max_residual_Nm")):
            continue
        y = _column(samples, name)
        if not np.all(np.isfinite(y)):
            out[name] = {"note": f"{int(np.sum(~np.isfinite(y)))} invalid sample(s): not computed"}
            continue
        if np.ptp(y) == 0.0:
            out[name] = {"note": "the output is the same for every sample: no variance to share"}
            continue
        res = sobol.analyze(
            problem, y, calc_second_order=False, num_resamples=100, conf_level=0.95, seed=spec.seed
        )
        out[name] = {
            var.name: {k: float(res[k][j]) for k in ("S1", "S1_conf", "ST", "ST_conf")}
            for j, var in enumerate(spec.variables)
        }
    return out


def summarize(plan: Plan, u: np.ndarray, samples, curves) -> dict[str, Any]:
    """The content of summary.json."""
    spec = plan.spec
    errors = samples.column("error").to_pylist()
    bad = [i for i, e in enumerate(errors) if e is not None]
    scalars, _ = metric_names(plan)
    inputs = [c for v in spec.variables for c in v.columns]
    nom_cols, nom_curves = nominal(plan)
    summary: dict[str, Any] = {
        "study": spec.describe(),
        "fingerprint": plan.key,
        "n_runs": spec.n_runs,
        "n_invalid": len(bad),
        "invalid_samples": [{"sample": i, "error": errors[i]} for i in bad[:20]],
        "inputs": {c: _stats(_column(samples, c)) for c in inputs},
        "outputs": {c: _stats(_column(samples, c)) for c in scalars},
        "nominal": {c: float(nom_cols[c][0]) for c in scalars},
        "movements": {},
    }
    labels = curves.column("movement").to_numpy(zero_copy_only=False)
    for mov, grid in zip(spec.movements, plan.grids_deg, strict=True):
        n_inf = _column(samples, f"{mov.label}/n_infeasible")
        valid = np.isfinite(n_inf)
        sel = labels == mov.label
        R = _column(curves, "R_bw_pct")[sel].reshape(-1, grid.size)
        uns = curves.column("unsolved").to_numpy(zero_copy_only=False)[sel].reshape(-1, grid.size)
        ok = np.all(np.isfinite(R), axis=1)
        summary["movements"][mov.label] = {
            "samples_with_infeasible_frames": int(np.sum(n_inf[valid] > 0)),
            "fraction_with_infeasible_frames": float(np.mean(n_inf[valid] > 0))
            if valid.any()
            else None,
            "paper_max_R_bw_pct": PAPER.max_R_bw_pct.get(mov.name or ""),
            "grid_deg": grid,
            "R_bw_pct_quantiles": {
                str(q): np.quantile(R[ok], q, axis=0) if ok.any() else None for q in QUANTILES
            },
            "R_bw_pct_nominal": nom_curves[f"{mov.label}/curve_R_bw_pct"][0],
            "unsolved_fraction": uns[ok].astype(float).mean(axis=0) if ok.any() else None,
        }
    if spec.design == "sobol":
        summary["sobol"] = sobol_indices(plan, samples)
    return _finite(jsonable(summary))


def _finite(value: Any) -> Any:
    """NaN and infinities become null (JSON has neither)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def write_outputs(out: Path, plan: Plan, u: np.ndarray, samples, curves, *, figures: bool) -> dict:
    """Write summary.json, report.md and (with matplotlib) the figures; return the summary."""
    summary = summarize(plan, u, samples, curves)
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1) + "\n", force=True)
    drawn = _figures(out, plan, summary) if figures else []
    atomic_write_text(out / "report.md", report_text(plan, summary, drawn), force=True)
    return summary


def _figures(out: Path, plan: Plan, summary: dict[str, Any]) -> list[str]:
    try:
        from shoulder_pin.viz.study_plots import plot_reaction_bands, plot_sobol
    except ImportError:
        logger.warning("matplotlib is not installed: report without figures (plots extra)")
        return []
    panels = []
    for label, m in summary["movements"].items():
        if m["R_bw_pct_quantiles"]["0.5"] is None:
            continue
        panels.append(
            {
                "label": label,
                "grid_deg": m["grid_deg"],
                "quantiles": {float(q): v for q, v in m["R_bw_pct_quantiles"].items()},
                "nominal": m["R_bw_pct_nominal"],
                "paper_max": m["paper_max_R_bw_pct"],
                "unsolved_fraction": m["unsolved_fraction"],
            }
        )
    drawn = []
    if panels:
        plot_reaction_bands(panels, out / "reaction_bands.png", force=True)
        drawn.append("reaction_bands.png")
    sob = {k: v for k, v in summary.get("sobol", {}).items() if "note" not in v}
    sob = {k: v for k, v in sob.items() if k.endswith("peak_R_bw_pct")}
    if sob:
        names = [v.name for v in plan.spec.variables]
        indices = {
            k: {s: [v[n][s] for n in names] for s in ("S1", "S1_conf", "ST", "ST_conf")}
            for k, v in sob.items()
        }
        plot_sobol(names, indices, out / "sobol.png", force=True)
        drawn.append("sobol.png")
    return drawn


def report_text(plan: Plan, summary: dict[str, Any], figures: list[str]) -> str:
    """report.md: the study, the spread of the headline numbers, infeasibility, Sobol' indices."""
    spec = plan.spec
    lines = [
        f"# Study: {spec.name}",
        "",
        f"Design `{spec.design}`, {spec.samples} samples ({spec.n_runs} model runs), seed"
        f" {spec.seed}; {summary['n_invalid']} run(s) with invalid parameters (listed in"
        " summary.json, their rows carry the error).",
        "",
        "| input | distribution | targets |",
        "|---|---|---|",
    ]
    for v in spec.variables:
        rel = " (relative: multiplies the base value)" if v.relative else ""
        lines.append(f"| `{v.name}` | {v.distribution.describe()}{rel} | {len(v.targets)} key(s) |")
    lines += [
        "",
        "## Spread of the results",
        "",
        "Quantiles over the valid runs; *nominal* is the model at the base parameters;"
        " the paper's maximum is section 3 of Terrier et al. (2010).",
        "",
        "| output | p5 | p50 | p95 | nominal | paper |",
        "|---|---|---|---|---|---|",
    ]
    for mov in spec.movements:
        names = [f"{mov.label}/peak_R_bw_pct"]
        names += [f"{mov.label}/R_bw_pct_at_{a:g}deg" for a in spec.angles_deg]
        for name in names:
            st = summary["outputs"][name]
            paper = (
                summary["movements"][mov.label]["paper_max_R_bw_pct"] if "peak" in name else None
            )
            cells = [_fmt(st.get(k)) for k in ("p5", "p50", "p95")]
            cells += [_fmt(summary["nominal"][name]), _fmt(paper)]
            lines.append(f"| {name} [% BW] | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Infeasible frames",
        "",
        "| movement | samples with >= 1 infeasible frame |",
        "|---|---|",
    ]
    for label, m in summary["movements"].items():
        frac = m["fraction_with_infeasible_frames"]
        lines.append(
            f"| {label} | {m['samples_with_infeasible_frames']}"
            f" ({_fmt(None if frac is None else 100 * frac)} %) |"
        )
    if "sobol" in summary:
        lines += _sobol_lines(spec, summary["sobol"])
    for fig in figures:
        lines += ["", f"![{fig}]({fig})"]
    return "\n".join(lines) + "\n"


def _sobol_lines(spec, sobol: dict[str, Any]) -> list[str]:
    lines = ["", "## Sobol' indices (first order S1, total order ST, 95 % CI)", ""]
    for name, ind in sobol.items():
        if not name.endswith("peak_R_bw_pct"):
            continue
        lines += [f"### {name}", ""]
        if "note" in ind:
            lines += [ind["note"], ""]
            continue
        lines += ["| input | S1 | ST |", "|---|---|---|"]
        for v in spec.variables:
            s = ind[v.name]
            lines.append(
                f"| `{v.name}` | {s['S1']:.3f} +- {s['S1_conf']:.3f}"
                f" | {s['ST']:.3f} +- {s['ST_conf']:.3f} |"
            )
        lines.append("")
    lines.append("All outputs' indices are in summary.json.")
    return lines


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.1f}"
