"""``shoulder-pin simulate``: muscle forces and joint reaction along one movement."""

from __future__ import annotations

import argparse
from pathlib import Path

from shoulder_pin.cli.messages import EXIT_STRICT_INFEASIBLE, report_infeasible, warn
from shoulder_pin.cli.options import (
    MOTION_CHOICES,
    add_common,
    finite_float,
    int_at_least,
    parameters,
    resolve_motion,
    with_load,
)
from shoulder_pin.errors import ShoulderPinError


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
    p.add_argument(
        "--frames", type=int_at_least(2), default=400, help="frames of a built-in movement"
    )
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
    p.add_argument("--sto", action="store_true", help="also write an OpenSim .sto of the results")
    p.add_argument(
        "--chunk-frames",
        type=int_at_least(1),
        default=None,
        metavar="N",
        help="stream the CSV to disk N frames at a time (long recordings; memory bounded)",
    )
    p.add_argument("--strict", action="store_true", help="exit 3 if any frame is infeasible")
    g = p.add_argument_group("motion files")
    g.add_argument(
        "--columns",
        default=None,
        metavar="PLANE,ELEVATION,ROTATION",
        help="angle column names (default: elv_angle,shoulder_elv,shoulder_rot; '-' = absent)",
    )
    units = g.add_mutually_exclusive_group()
    units.add_argument("--degrees", action="store_true", help="CSV angles are in degrees")
    units.add_argument("--radians", action="store_true", help="CSV angles are in radians")
    g.add_argument(
        "--smoothing",
        choices=("savgol", "spline", "none"),
        default="savgol",
        help="smoothing and differentiation (default: savgol)",
    )
    g.add_argument(
        "--window-s",
        type=finite_float(0.0, lo_open=True),
        default=0.25,
        help="Savitzky-Golay window [s]",
    )
    g.add_argument(
        "--polyorder", type=int_at_least(2), default=3, help="Savitzky-Golay polynomial order"
    )
    g.add_argument(
        "--plane-offset-deg",
        type=finite_float(),
        default=0.0,
        help="subtracted from elv_angle to give phi [deg] (30: coronal-plane angles)",
    )
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Analyze one movement and write DIR/<motion>.csv (and .sto with --sto)."""
    from shoulder_pin.io.atomic import check_targets
    from shoulder_pin.io.csv_table import write_table_csv
    from shoulder_pin.io.storage import write_sto
    from shoulder_pin.pipeline import analyze

    params = with_load(parameters(args), args)
    motion = resolve_motion(args.motion, args.frames, args)
    stem = Path(motion.name).stem if motion.name else "motion"
    out = Path(args.out)
    check_targets(
        [out / f"{stem}.csv", *([out / f"{stem}.sto"] if args.sto else [])], force=args.force
    )
    print(f"simulating {motion.name}: {motion.n_frames} frames")
    if args.chunk_frames:
        return _simulate_streamed(args, motion, params, out / f"{stem}.csv")
    res = analyze(motion, params, formulation=args.formulation)
    path = write_table_csv(
        out / f"{stem}.csv", res.columns(), metadata=res.metadata(), force=args.force
    )
    print(f"wrote {path}")
    if args.sto:
        cols = res.columns()
        cols = {"time": cols.pop("time_s"), **cols}
        sto = write_sto(
            out / f"{stem}.sto",
            cols,
            name=stem,
            in_degrees=False,
            metadata=res.metadata(),
            force=args.force,
        )
        print(f"wrote {sto}")
    s = res.summary()
    where = ""
    if s["max_R_on_infeasible_frame"]:
        solved = s["max_R_bw_pct_solved"]
        where = " (an infeasible frame; solved frames: " + (
            f"{solved:.1f} % BW)" if solved is not None else "none)"
        )
    print(
        f"max joint reaction {s['max_R_bw_pct']:.1f} % BW at {s['elevation_at_max_deg']:.0f} deg"
        f"{where}; {s['n_solved']} solved, {s['n_infeasible']} infeasible of {s['n_frames']} frames"
    )
    return report_infeasible(s, motion.name, args.strict)


def _simulate_streamed(args: argparse.Namespace, motion, params, path: Path) -> int:
    """Simulate --chunk-frames: stream the table to disk chunk by chunk (memory bounded)."""
    from shoulder_pin.pipeline import analyze_to_csv

    if args.sto:
        raise ShoulderPinError(
            "--sto cannot be combined with --chunk-frames (the .sto needs all frames)"
        )

    def progress(done: int, total: int) -> None:
        print(f"  {done} of {total} frames", flush=True)

    counts = analyze_to_csv(
        motion,
        path,
        params,
        chunk_frames=args.chunk_frames,
        force=args.force,
        progress=progress,
        formulation=args.formulation,
    )
    print(f"wrote {path}")
    n_bad = counts["n_frames"] - counts.get("n_solved", 0)
    print(f"{counts.get('n_solved', 0)} solved, {n_bad} not solved of {counts['n_frames']} frames")
    if n_bad:
        warn(
            f"{motion.name}: {n_bad} of {counts['n_frames']} frames not"
            " solved (status column: infeasible frames carry best-effort forces and residual_Nm)"
        )
        return EXIT_STRICT_INFEASIBLE if args.strict else 0
    return 0
