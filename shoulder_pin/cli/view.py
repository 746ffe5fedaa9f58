"""``shoulder-pin view``: show a movement in Meshcat, live (loopback) or as a static page."""

from __future__ import annotations

import argparse
from pathlib import Path

from shoulder_pin.cli.messages import warn
from shoulder_pin.cli.options import (
    MOTION_CHOICES,
    add_common,
    add_frames_option,
    add_motion_file_options,
    finite_float,
    host_address,
    int_at_least,
    parameters,
    plausibility_warnings,
    resolve_motion,
    with_load,
)
from shoulder_pin.errors import OutputExistsError, ShoulderPinError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` subcommand."""
    p = sub.add_parser(
        "view",
        help="show a movement in Meshcat: live on 127.0.0.1, or a static HTML page (--html)",
    )
    p.add_argument(
        "motion",
        metavar="MOTION",
        help=f"{MOTION_CHOICES} or a .mot/.sto/.csv file",
    )
    p.add_argument("--html", default=None, metavar="FILE", help="write a static page and exit")
    p.add_argument(
        "--host",
        type=host_address,
        default="127.0.0.1",
        help="address the live viewer listens on (default: 127.0.0.1, this machine only)",
    )
    p.add_argument(
        "--port",
        type=int_at_least(1, 65535),
        default=None,
        help="web port (default: first free >= 7000)",
    )
    p.add_argument(
        "--speed",
        type=finite_float(0.0, lo_open=True),
        default=1.0,
        help="replay speed (default: 1, real time)",
    )
    add_frames_option(p, 100)
    p.add_argument(
        "--fps",
        type=finite_float(0.0, 1000.0, lo_open=True),
        default=30.0,
        help="animation keyframes per second (--html)",
    )
    p.add_argument("--load-kg", type=finite_float(0.0), default=None, help="mass in the hand [kg]")
    add_motion_file_options(p)
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Show a movement in Meshcat: live on --host (loopback by default), or a static --html page."""
    try:
        from shoulder_pin.viz.viewer import ShoulderViewer
    except ImportError as exc:
        raise ShoulderPinError(
            f"the viewer needs meshcat ({exc.name} is missing): pip install 'shoulder-pin[viewer]'"
        ) from exc
    from shoulder_pin.pipeline import analyze

    out = Path(args.html) if args.html is not None else None
    if out is not None and out.exists() and not args.force:  # fail before the analysis
        raise OutputExistsError(
            f"{out}: the output file exists already; use --force to overwrite it"
        )
    params = with_load(parameters(args), args)
    motion = resolve_motion(args.motion, args)
    for text in plausibility_warnings(motion, params, args):
        warn(text)
    results = analyze(motion, params)
    if out is not None:
        with ShoulderViewer(params, open_server=False) as viewer:
            viewer.animation(results, fps=args.fps)
            viewer.static_html(out, force=args.force)
        from shoulder_pin.viz.animation import MAX_CLIP_KEYFRAMES, clip_fps

        fps = clip_fps(results.motion.time_s, args.fps)
        if fps < args.fps:
            print(
                f"decimated to {fps:.3g} keyframes per second (asked {args.fps:g}): a static page"
                f" holds at most {MAX_CLIP_KEYFRAMES} keyframes (about 20 MB)"
            )
        size = out.stat().st_size / 1e6
        print(
            f"wrote {out} ({size:.1f} MB; open it in a browser; Open Controls > Animations plays"
            " and scrubs)"
        )
        return 0
    with ShoulderViewer(params, host=args.host, port=args.port) as viewer:
        print(f"Meshcat viewer: {viewer.url}  (Ctrl-C to stop)", flush=True)
        try:
            viewer.play(results, speed=args.speed, loop=True)
        except KeyboardInterrupt:
            print("stopped; viewer closed")
    return 0
