"""``shoulder-pin reproduce``: section 3 of the paper (tables, summary.json, report.md, figures)."""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

from shoulder_pin.cli.messages import report_infeasible, warn
from shoulder_pin.cli.options import add_common, int_at_least, parameters, plausibility_warnings
from shoulder_pin.errors import ParameterError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` subcommand."""
    p = sub.add_parser(
        "reproduce",
        help="run section 3 of the paper: tables, summary.json, report.md, figures",
    )
    p.add_argument("--out", default="results", help="output directory (default: results)")
    p.add_argument(
        "--frames", type=int_at_least(2), default=400, help="frames per movement (default: 400)"
    )
    p.add_argument(
        "--sensitivity-frames",
        type=int_at_least(2),
        default=150,
        help="frames per movement in the sensitivity study (default: 150)",
    )
    p.add_argument(
        "--workers",
        type=int_at_least(1),
        default=1,
        help="processes, this one included, for the independent parts (sensitivity rows,"
        " stability, in vivo durations, the other rhythm, figures); the same files"
        " (default: 1, all in this process)",
    )
    p.add_argument("--strict", action="store_true", help="exit 3 if any frame is infeasible")
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run section 3 of the paper: tables, summary.json, report.md and figures in DIR."""
    from shoulder_pin.paper.reproduction import reproduce

    for text in args.set or []:
        if text.partition("=")[0].strip() == "load.mass_kg":
            raise ParameterError(
                f"--set {text}: reproduce sets the load itself (none for the movements, 0 and 2 kg"
                " in the 45 deg cases, as the paper); for another load use simulate --load-kg"
            )
    params = parameters(args)
    for text in plausibility_warnings(None, params, args):
        warn(text)
    figures = importlib.util.find_spec("matplotlib") is not None
    if not figures:
        print("matplotlib is not installed: no figures (pip install 'shoulder-pin[plots]')")
    step = [0]

    def progress(msg: str) -> None:
        step[0] += 1
        print(f"[{step[0]:2d}] {msg}", flush=True)

    summary = reproduce(
        args.out,
        params,
        n_frames=args.frames,
        sensitivity_frames=args.sensitivity_frames,
        figures=figures,
        force=args.force,
        progress=progress,
        workers=args.workers,
    )
    out = Path(args.out)
    figures_text = ", ".join(summary["figures"]) if summary["figures"] else "no figures"
    print(f"wrote {out / 'summary.json'}, {out / 'report.md'}, the tables and {figures_text}")
    k = summary["parameters"]["rhythm.scapular_ratio"]
    print(f"rhythm: k = {k:.4g} (the scapula turns by k * theta)")
    for c in summary["moment_arm_crossings"]:
        at = "never" if c.elevation_deg is None else f"{c.elevation_deg:.1f} deg"
        print(f"{c.muscle} elevating from {at} (paper {c.paper_deg:g} deg)")
    paper = summary["paper"]
    print("movement                 max R [% BW]  (paper)  infeasible frames")
    for name, h in summary["headlines"].items():
        ours = "-" if h.max_R_bw_pct is None else f"{h.max_R_bw_pct:.1f}"
        edge = " (limit at a band's edge)" if h.at_band_edge else ""
        print(
            f"{name:25s} {ours:>11s}  ({paper.max_R_bw_pct[name]:5.0f})"
            f"  {h.summary.n_infeasible:4d} of {h.summary.n_frames}{edge}"
        )
    no_load, load = summary["cases_45"]
    print(
        f"{paper.case_elevation_deg:g} deg (slow abduction's frame): {no_load.moving_R_bw_pct:.1f}"
        f" % BW without load (paper {paper.case_no_load_R_bw_pct:g}),"
        f" {load.moving_R_bw_pct:.1f} % BW with {load.load_mass_kg:g} kg at"
        f" {load.load_distance_m:g} m (paper {paper.case_load_R_bw_pct:g})"
    )
    code = 0
    for name, h in summary["headlines"].items():
        code = max(code, report_infeasible(h.summary, name, args.strict))
    return code
