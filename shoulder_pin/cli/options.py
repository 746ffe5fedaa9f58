"""Argument types and options shared by the subcommands, and their translation into inputs.

Argparse types name the flag in their errors; :func:`parameters`, :func:`with_load` and
:func:`resolve_motion` turn the parsed options into the model's inputs (errors of shoulder_pin,
which the command line prints as one line with exit code 2).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from shoulder_pin.errors import MotionError, ParameterError
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.parameters import ModelParameters, load_parameters, parse_override
from shoulder_pin.paper.movements import BUILTIN_MOTIONS, builtin_motion

MOTION_CHOICES = ", ".join(BUILTIN_MOTIONS) + ","
"""The built-in movements, for the help texts."""


def int_at_least(lo: int):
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


def finite_float(lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False):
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


def add_common(p: argparse.ArgumentParser) -> None:
    """Add ``--params``, ``--set`` and ``--force`` to a subcommand's parser."""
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


def parameters(args: argparse.Namespace) -> ModelParameters:
    """The parameters of ``--params`` (or the packaged file) with the ``--set`` overrides."""
    overrides = dict(parse_override(text) for text in args.set or [])
    return load_parameters(args.params, overrides)


def resolve_motion(text: str, n_frames: int, args: argparse.Namespace | None = None) -> Motion:
    """A built-in movement by name, or a recorded motion file (.mot, .sto, .csv) by path."""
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


def with_load(params: ModelParameters, args: argparse.Namespace) -> ModelParameters:
    """The parameters with ``--load-kg`` and ``--load-distance`` applied (where given)."""
    if params.segments is not None and getattr(args, "load_distance", None) is not None:
        raise ParameterError(
            "--load-distance: the segmented arm holds the load at the hand's centre of mass"
            " (segments.hand.com_fraction moves it; --loads or --hand-force put a force anywhere)"
        )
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


def add_arm_options(p: argparse.ArgumentParser) -> None:
    """Add the elbow and external-load options (``--elbow-deg``, ``--loads``, ``--hand-force``)."""
    g = p.add_argument_group("segmented arm and external loads")
    g.add_argument(
        "--elbow-deg",
        type=finite_float(-360.0, 360.0),
        default=None,
        metavar="DEG",
        help="elbow flexion held during a built-in movement (segmented arm: --params"
        " shoulder_pin/data/segmented_arm.toml) [deg]; files give elbow_flexion themselves",
    )
    g.add_argument(
        "--loads",
        type=Path,
        default=None,
        metavar="FILE",
        help="external loads: an OpenSim ExternalLoads .xml, or a .mot/.sto with"
        " <body>_force_vx.. columns (N, m, N m; ground frame)",
    )
    g.add_argument(
        "--hand-force",
        default=None,
        metavar="FX,FY,FZ",
        help="a constant force at the hand's grip point, fixed frame (x anterior, y up,"
        " z lateral) [N]; its mass and inertia are not added (for those, --load-kg)",
    )


def arm_inputs(
    motion: Motion, params: ModelParameters, args: argparse.Namespace
) -> tuple[Motion, list]:
    """The motion with ``--elbow-deg`` applied, and the loads of ``--loads``/``--hand-force``."""
    from shoulder_pin.model.external_loads import ExternalLoad
    from shoulder_pin.model.motion import with_elbow

    if getattr(args, "elbow_deg", None) is not None:
        if params.segments is None:
            raise ParameterError(
                "--elbow-deg needs a segmented arm (the paper's arm is one rigid body): add"
                " --params shoulder_pin/data/segmented_arm.toml"
            )
        if motion.metadata.get("kind") == "recorded":
            raise MotionError(
                "--elbow-deg applies to the built-in movements; a recorded motion's elbow comes"
                " from its elbow_flexion and pro_sup columns"
            )
        motion = with_elbow(motion, args.elbow_deg)
    loads: list = []
    if getattr(args, "loads", None) is not None:
        from shoulder_pin.io.external_loads import read_external_loads

        loads += read_external_loads(args.loads, motion.time_s)
    if getattr(args, "hand_force", None):
        try:
            force = [float(x) for x in args.hand_force.split(",")]
        except ValueError:
            force = []
        if len(force) != 3 or not all(math.isfinite(x) for x in force):
            raise ParameterError(
                f"--hand-force {args.hand_force!r}: give three finite numbers FX,FY,FZ [N]"
            )
        loads.append(ExternalLoad(force_N=force, name="--hand-force"))
    return motion, loads
