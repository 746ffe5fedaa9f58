"""``shoulder-pin simulate``: muscle forces and joint reaction along one movement."""

from __future__ import annotations

import argparse
from pathlib import Path

from shoulder_pin.cli.messages import progress_bar, report_infeasible, warn
from shoulder_pin.cli.options import (
    MOTION_CHOICES,
    add_arm_options,
    add_common,
    add_frames_option,
    add_motion_file_options,
    arm_inputs,
    finite_float,
    int_at_least,
    parameters,
    plausibility_warnings,
    resolve_motion,
    with_load,
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand."""
    p = sub.add_parser(
        "simulate",
        help="muscle forces and joint reaction along one movement (built-in name or file)",
    )
    p.add_argument(
        "motion",
        help=f"{MOTION_CHOICES} or a .mot/.sto/.csv file",
    )
    p.add_argument("--out", default=".", help="output directory (default: .)")
    add_frames_option(p, 400)
    p.add_argument("--load-kg", type=finite_float(0.0), default=None, help="mass in the hand [kg]")
    p.add_argument(
        "--load-distance",
        type=finite_float(0.0, lo_open=True),
        default=None,
        help="its distance from the joint [m]",
    )
    p.add_argument(
        "--formulation",
        choices=("body", "euler"),
        default="body",
        help="constraint solved: body-frame B F = M (default) or the paper's W F = Q",
    )
    p.add_argument(
        "--solver",
        choices=("auto", "piqp"),
        default="auto",
        help="recruitment: batched active-set predictions first (auto, default), or PIQP on every"
        " QP frame (piqp, the paper's method); same forces and statuses",
    )
    p.add_argument("--sto", action="store_true", help="also write an OpenSim .sto of the results")
    p.add_argument(
        "--chunk-frames",
        type=int_at_least(1),
        default=10_000,
        metavar="N",
        help="frames analyzed and written at a time (default: 10000; memory grows with N)",
    )
    p.add_argument("--strict", action="store_true", help="exit 3 if any frame is infeasible")
    add_motion_file_options(p)
    add_arm_options(p)
    add_common(p)
    p.set_defaults(func=run)


def output_names(motion_name: str, *, sto: bool) -> list[str]:
    """The files ``simulate`` writes: ``<stem>.results.csv`` (and ``.results.sto``), with JSON.

    Each table has its metadata file ``<table>.json`` beside it. The ``.results`` part keeps
    them from ever being the recording they were computed from.
    """
    stem = Path(motion_name).stem if motion_name else "motion"
    tables = [f"{stem}.results.csv", *([f"{stem}.results.sto"] if sto else [])]
    return [*tables, *(f"{t}.json" for t in tables)]  # each table's metadata file beside it


def run(args: argparse.Namespace) -> int:
    """Analyze one movement; stream DIR/<stem>.results.csv (and .results.sto with --sto)."""
    from shoulder_pin.io.output_set import OutputSet
    from shoulder_pin.pipeline import analyze_to_files, arm_notes
    from shoulder_pin.results import run_metadata
    from shoulder_pin.solve.recruitment import RecruitmentOptions

    params = with_load(parameters(args), args)
    motion, loads = arm_inputs(resolve_motion(args.motion, args), params, args)
    notes = arm_notes(motion, params, loads)
    warnings = plausibility_warnings(motion, params, args)
    for text in warnings:
        warn(text)
    metadata = {**run_metadata(motion, params, args.formulation, notes), "warnings": warnings}
    names = output_names(motion.name, sto=args.sto)
    inputs = [args.params, args.loads, *([args.motion] if Path(args.motion).exists() else [])]
    with OutputSet(args.out, names, force=args.force, inputs=inputs) as outputs:
        print(f"simulating {motion.name}: {motion.n_frames} frames", flush=True)
        with progress_bar(motion.n_frames, "frames") as progress:
            s = analyze_to_files(
                motion,
                outputs.path(names[0]),
                params,
                sto_path=outputs.path(names[1]) if args.sto else None,
                chunk_frames=args.chunk_frames,
                force=True,  # the staging directory is fresh; OutputSet checked the targets
                metadata=metadata,
                progress=progress,
                formulation=args.formulation,
                loads=loads,
                options=RecruitmentOptions(solver=args.solver),
            )
    for path in outputs.written:
        print(f"wrote {path}")
    where = ""
    if s.max_R_on_infeasible_frame:
        solved = s.max_R_bw_pct_solved
        where = " (an infeasible frame; solved frames: " + (
            f"{solved:.1f} % BW)" if solved is not None else "none)"
        )
    print(
        f"max joint reaction {s.max_R_bw_pct:.1f} % BW at {s.elevation_at_max_deg:.0f} deg"
        f"{where}; {s.n_solved} solved, {s.n_infeasible} infeasible of {s.n_frames} frames"
    )
    for note in notes:
        print(f"note: {note}")
    return report_infeasible(s, motion.name, args.strict)
