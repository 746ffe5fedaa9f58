"""The ``shoulder-pin`` command line (the only module that prints).

Subcommands: ``reproduce`` (the paper's section 3), ``simulate`` (one movement, built-in or
recorded), ``moment-arms`` (Fig. 3), ``view`` (Meshcat). Errors of shoulder_pin become a one-line
message on stderr and exit code 2 (``--debug`` shows the traceback); ``--strict`` makes infeasible
frames exit with 3.
"""

from __future__ import annotations

import argparse
import importlib.util
import logging
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shoulder_pin import __version__
from shoulder_pin.errors import InfeasibleRecruitmentError, ParameterError, ShoulderPinError
from shoulder_pin.model.motion import BUILTIN_MOTIONS
from shoulder_pin.model.parameters import ModelParameters, load_parameters, parse_override

EXIT_ERROR = 2
MOTION_CHOICES = ", ".join(BUILTIN_MOTIONS) + ","
EXIT_STRICT_INFEASIBLE = 3


def _int_at_least(lo: int):
    """An argparse type: an integer >= lo (argparse names the flag in its error)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"{value}: must be an integer >= {lo}")
        return value

    return parse


def _finite_float(lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False):
    """An argparse type: a finite number in [lo, hi] (or (lo, hi] with ``lo_open``)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        low_ok = value > lo if lo_open else value >= lo
        if not (math.isfinite(value) and low_ok and value <= hi):
            if math.isinf(lo) and math.isinf(hi):
                want = "a finite number"
            elif math.isinf(hi):
                want = f"a finite number {'>' if lo_open else '>='} {lo:g}"
            else:
                want = f"a number in {'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise argparse.ArgumentTypeError(f"{text}: must be {want}")
        return value

    return parse


def _parameters(args: argparse.Namespace) -> ModelParameters:
    overrides = dict(parse_override(text) for text in args.set or [])
    return load_parameters(args.params, overrides)


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--params", type=Path, default=None, help="parameter file (TOML); default: packaged"
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a parameter by its file key, e.g. rhythm.scapular_ratio=0.5 (repeatable)",
    )
    p.add_argument("--force", action="store_true", help="overwrite existing output files")


def resolve_motion(text: str, n_frames: int, args: argparse.Namespace | None = None):
    """A built-in movement by name, or a recorded motion file (.mot, .sto, .csv) by path."""
    from shoulder_pin.errors import MotionError
    from shoulder_pin.model.motion import BUILTIN_MOTIONS, builtin_motion

    if text in BUILTIN_MOTIONS:
        given = [
            flag
            for flag, attr in (
                ("--columns", "columns"),
                ("--degrees", "degrees"),
                ("--radians", "radians"),
            )
            if args is not None and getattr(args, attr, None)
        ]
        if given:
            raise MotionError(
                f"{', '.join(given)} applies to motion files, not to the built-in movement {text!r}"
            )
        return builtin_motion(text, n_frames)
    path = Path(text)
    if path.suffix.lower() in (".mot", ".sto", ".csv") or path.exists():
        from shoulder_pin.io.motion_files import SmoothingOptions, read_motion_file

        columns = degrees = None
        smoothing = None
        plane_offset = 0.0
        if args is not None:
            if getattr(args, "columns", None):
                columns = tuple(c.strip() for c in args.columns.split(","))
                if len(columns) != 3:
                    raise MotionError(
                        f"--columns {args.columns!r}: give three names PLANE,ELEVATION,ROTATION"
                        " ('-' for a missing one)"
                    )
            degrees = True if getattr(args, "degrees", False) else None
            degrees = False if getattr(args, "radians", False) else degrees
            smoothing = SmoothingOptions(
                method=args.smoothing, window_s=args.window_s, polyorder=args.polyorder
            )
            plane_offset = args.plane_offset_deg
        return read_motion_file(
            path,
            columns=columns,
            degrees=degrees,
            smoothing=smoothing,
            plane_offset_deg=plane_offset,
        )
    raise MotionError(
        f"unknown movement {text!r}: choose one of {', '.join(BUILTIN_MOTIONS)} or give a motion"
        " file (.mot, .sto, .csv)"
    )


def _with_load(params: ModelParameters, args: argparse.Namespace) -> ModelParameters:
    for flag, attr, key in (
        ("--load-kg", "load_kg", "load.mass_kg"),
        ("--load-distance", "load_distance", "load.distance_m"),
    ):
        value = getattr(args, attr, None)
        if value is not None:
            try:
                params = params.with_overrides({key: value})
            except ParameterError as exc:
                raise ParameterError(f"{flag} {value:g}: {exc}") from exc
    return params


def _report_infeasible(summary: dict, label: str, strict: bool) -> int:
    from shoulder_pin.results import format_frame_ranges

    n_inf, n_failed = summary["n_infeasible"], summary["n_failed"]
    if not n_inf + n_failed:
        return 0
    tail = "; exit code 3 (--strict)" if strict else ""
    if n_inf:
        lo, hi = summary["infeasible_elevation_range_deg"]
        print(
            f"shoulder-pin: warning: {label}: {n_inf} of {summary['n_frames']} frames infeasible"
            f" ({format_frame_ranges(summary['infeasible_frames'])}, elevation {lo:.0f}-{hi:.0f}"
            " deg): no muscle forces within [F_min, F_max] produce the required moment; their"
            " best-effort forces are written with status 'infeasible' and the moment residual"
            f" in residual_Nm (max {summary['max_residual_Nm']:.3g} N m){tail}",
            file=sys.stderr,
        )
    if n_failed:
        print(
            f"shoulder-pin: warning: {label}: {n_failed} of {summary['n_frames']} frames failed"
            f" ({format_frame_ranges(summary['failed_frames'])}): the solver's forces could not be"
            f" verified; written with status 'failed'{tail}",
            file=sys.stderr,
        )
    return EXIT_STRICT_INFEASIBLE if strict else 0


def cmd_simulate(args: argparse.Namespace) -> int:
    """Analyze one movement and write DIR/<motion>.csv (and .sto with --sto)."""
    from shoulder_pin.io.fileio import check_targets, write_sto, write_table_csv
    from shoulder_pin.pipeline import analyze

    params = _with_load(_parameters(args), args)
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
    return _report_infeasible(s, motion.name, args.strict)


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
        print(
            f"shoulder-pin: warning: {motion.name}: {n_bad} of {counts['n_frames']} frames not"
            " solved (status column: infeasible frames carry best-effort forces and residual_Nm)",
            file=sys.stderr,
        )
        return EXIT_STRICT_INFEASIBLE if args.strict else 0
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Run section 3 of the paper: tables, summary.json, report.md and figures in DIR."""
    from shoulder_pin.paper.reproduction import reproduce

    params = _parameters(args)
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
    )
    out = Path(args.out)
    print(f"wrote {out / 'summary.json'}, {out / 'report.md'} and the figures")
    print("movement                 max R [% BW]  solved frames only  (paper)  infeasible frames")
    for name in ("slow-abduction", "slow-abduction-rotation", "fast-abduction", "invivo-abduction"):
        s = summary[name]
        solved = s["max_R_bw_pct_solved"]
        solved_text = "-" if solved is None else f"{solved:.1f}"
        print(
            f"{name:25s} {s['max_R_bw_pct']:11.1f}  {solved_text:>18s}"
            f"  ({summary['paper'][name]['max_R_bw_pct']:5.0f})"
            f"  {s['n_infeasible']:4d} of {s['n_frames']}"
        )
    st = summary["static_45deg"]
    print(
        f"45 deg static: {st['no_load_R_bw_pct']:.1f} % BW without load (paper 52),"
        f" {st['load_2kg_R_bw_pct']:.1f} % BW with 2 kg at {st['load_distance_m']:g} m (paper 95)"
    )
    code = 0
    for name in ("slow-abduction", "slow-abduction-rotation", "fast-abduction", "invivo-abduction"):
        code = max(code, _report_infeasible(summary[name], name, args.strict))
    return code


def cmd_moment_arms(args: argparse.Namespace) -> int:
    """Write moment_arms.csv and moment_arms.png for a scapular-plane abduction sweep."""
    from shoulder_pin.io.fileio import check_targets, write_table_csv
    from shoulder_pin.model.moment_arms import ROWS, moment_arms
    from shoulder_pin.model.muscle_paths import muscle_paths

    params = _parameters(args)
    try:
        from shoulder_pin.viz.plots import plot_moment_arms
    except ImportError:
        plot_moment_arms = None
    out = Path(args.out)
    csv_path, png = out / "moment_arms.csv", out / "moment_arms.png"
    check_targets([csv_path, *([png] if plot_moment_arms else [])], force=args.force)
    elevation = np.arange(0.0, 180.0 + 1e-9, args.step)
    q = np.zeros((elevation.size, 3))
    q[:, 1] = -np.radians(elevation)
    W = moment_arms(muscle_paths(params, q)).W
    cols = {"elevation_deg": elevation}
    for r, row in enumerate(ROWS):
        for m, name in enumerate(params.muscle_names):
            cols[f"W_{row}_{name}_mm"] = 1e3 * W[:, r, m]
    write_table_csv(csv_path, cols, force=args.force)
    print(f"wrote {csv_path}")
    if plot_moment_arms is None:
        print("matplotlib is not installed: no figure (pip install 'shoulder-pin[plots]')")
        return 0
    plot_moment_arms(elevation, W, params.muscle_names, png, force=args.force)
    print(f"wrote {png}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Time the batched pipeline against the per-frame reference; print the report."""
    from shoulder_pin.bench.benchmark import run_benchmark

    if args.frames < 2:
        raise ShoulderPinError(f"--frames {args.frames}: must be >= 2")
    for line in run_benchmark(args.frames, naive_frames=args.naive_frames, solver=args.solver):
        print(line)
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    """Show a movement in Meshcat: live on --host (loopback by default), or a static --html page."""
    try:
        from shoulder_pin.viz.viewer import ShoulderViewer
    except ImportError as exc:
        raise ShoulderPinError(
            f"the viewer needs meshcat ({exc.name} is missing): pip install 'shoulder-pin[viewer]'"
        ) from exc
    from shoulder_pin.errors import OutputExistsError
    from shoulder_pin.pipeline import analyze

    if args.frames < 2:
        raise ShoulderPinError(f"--frames {args.frames}: must be at least 2")
    if not args.speed > 0:
        raise ShoulderPinError(f"--speed {args.speed:g}: must be > 0")
    if not args.fps > 0:
        raise ShoulderPinError(f"--fps {args.fps:g}: must be > 0")
    out = Path(args.html) if args.html is not None else None
    if out is not None and out.exists() and not args.force:  # fail before the analysis
        raise OutputExistsError(
            f"{out}: the output file exists already; use --force to overwrite it"
        )
    params = _with_load(_parameters(args), args)
    results = analyze(resolve_motion(args.motion, args.frames), params)
    if out is not None:
        with ShoulderViewer(params, open_server=False) as viewer:
            viewer.animation(results, fps=args.fps)
            viewer.static_html(out, force=args.force)
        print(f"wrote {out} (open it in a browser; Open Controls > Animations plays and scrubs)")
        return 0
    with ShoulderViewer(params, host=args.host, port=args.port) as viewer:
        print(f"Meshcat viewer: {viewer.url}  (Ctrl-C to stop)", flush=True)
        try:
            viewer.play(results, speed=args.speed, loop=True)
        except KeyboardInterrupt:
            print("stopped; viewer closed")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``shoulder-pin``."""
    parser = argparse.ArgumentParser(
        prog="shoulder-pin",
        description="Shoulder model of Terrier et al. (2010): muscle forces and glenohumeral"
        " reaction by pseudo-inverse and null-space optimization (Pinocchio + PIQP).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser(
        "reproduce",
        help="run section 3 of the paper: tables, summary.json, report.md, figures",
    )
    p.add_argument("--out", default="results", help="output directory (default: results)")
    p.add_argument(
        "--frames", type=_int_at_least(2), default=400, help="frames per movement (default: 400)"
    )
    p.add_argument(
        "--sensitivity-frames",
        type=_int_at_least(2),
        default=150,
        help="frames per movement in the sensitivity study (default: 150)",
    )
    p.add_argument("--strict", action="store_true", help="exit 3 if any frame is infeasible")
    _add_common(p)
    p.set_defaults(func=cmd_reproduce)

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
        "--frames", type=_int_at_least(2), default=400, help="frames of a built-in movement"
    )
    p.add_argument("--load-kg", type=_finite_float(0.0), default=None, help="mass in the hand [kg]")
    p.add_argument(
        "--load-distance",
        type=_finite_float(0.0, lo_open=True),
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
        type=_int_at_least(1),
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
        type=_finite_float(0.0, lo_open=True),
        default=0.25,
        help="Savitzky-Golay window [s]",
    )
    g.add_argument(
        "--polyorder", type=_int_at_least(2), default=3, help="Savitzky-Golay polynomial order"
    )
    g.add_argument(
        "--plane-offset-deg",
        type=_finite_float(),
        default=0.0,
        help="subtracted from elv_angle to give phi [deg] (30: coronal-plane angles)",
    )
    _add_common(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser(
        "moment-arms",
        help="moment arms W over a scapular-plane abduction sweep (CSV + Fig. 3 style PNG)",
    )
    p.add_argument("--out", default=".", help="output directory (default: .)")
    p.add_argument(
        "--step",
        type=_finite_float(0.0, 90.0, lo_open=True),
        default=1.0,
        help="elevation step [deg] in (0, 90] (default: 1)",
    )
    _add_common(p)
    p.set_defaults(func=cmd_moment_arms)

    p = sub.add_parser("bench", help="benchmark the batched pipeline against the per-frame loop")
    p.add_argument("--frames", type=int, default=20_000, help="frames (default: 20000)")
    p.add_argument("--naive-frames", type=int, default=None, help="frames for the naive loop")
    p.add_argument("--solver", default="piqp", choices=("piqp", "active-set"))
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser(
        "view",
        help="show a movement in Meshcat: live on 127.0.0.1, or a static HTML page (--html)",
    )
    p.add_argument(
        "motion",
        metavar="MOTION",
        help=f"{MOTION_CHOICES} or a .mot/.sto/.csv file (default reading options)",
    )
    p.add_argument("--html", default=None, metavar="FILE", help="write a static page and exit")
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address the live viewer listens on (default: 127.0.0.1, this machine only)",
    )
    p.add_argument("--port", type=int, default=None, help="web port (default: first free >= 7000)")
    p.add_argument("--speed", type=float, default=1.0, help="replay speed (default: 1, real time)")
    p.add_argument("--frames", type=int, default=100, help="frames of a built-in movement")
    p.add_argument(
        "--fps", type=float, default=30.0, help="animation keyframes per second (--html)"
    )
    p.add_argument("--load-kg", type=float, default=None, help="mass in the hand [kg]")
    _add_common(p)
    p.set_defaults(func=cmd_view)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``shoulder-pin``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args))
    except InfeasibleRecruitmentError as exc:
        if args.debug:
            raise
        print(f"shoulder-pin: error: {exc}", file=sys.stderr)
        return EXIT_STRICT_INFEASIBLE
    except ShoulderPinError as exc:
        if args.debug:
            raise
        print(f"shoulder-pin: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("shoulder-pin: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
