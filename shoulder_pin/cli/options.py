"""Argument types and options shared by the subcommands, and their translation into inputs.

Argparse types name the flag in their errors; :func:`parameters`, :func:`with_load` and
:func:`resolve_motion` turn the parsed options into the model's inputs (errors of shoulder_pin,
which the command line prints as one line with exit code 2).
"""

from __future__ import annotations

import argparse
import contextlib
import ipaddress
import math
import socket
import threading
from pathlib import Path

from shoulder_pin.errors import MotionError, ParameterError
from shoulder_pin.io.motion_files import MAX_POLYORDER
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.parameters import ModelParameters, load_parameters, parse_override
from shoulder_pin.model.presets import PRESETS, preset
from shoulder_pin.paper.movements import BUILTIN_MOTIONS, builtin_motion

MOTION_CHOICES = ", ".join(BUILTIN_MOTIONS) + ","
"""The built-in movements, for the help texts."""


def int_at_least(lo: int, hi: int | None = None):
    """An argparse type: an integer >= lo (and <= hi); argparse names the flag in its error."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if hi is not None and not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{value}: must be an integer in [{lo}, {hi}]")
        if value < lo:
            raise argparse.ArgumentTypeError(f"{value}: must be an integer >= {lo}")
        return value

    return parse


HOST_LOOKUP_TIMEOUT_S = 3.0
"""How long ``--host`` may take to resolve before it is refused [s]."""


def host_address(text: str) -> str:
    """An argparse type: an IP address, or a host name that resolves (within a few seconds)."""
    try:
        return str(ipaddress.ip_address(text))
    except ValueError:
        pass
    found: list[str] = []

    def lookup() -> None:
        with contextlib.suppress(OSError, UnicodeError):
            found.extend(str(a[4][0]) for a in socket.getaddrinfo(text, None, socket.AF_INET))

    worker = threading.Thread(target=lookup, daemon=True)
    worker.start()
    worker.join(HOST_LOOKUP_TIMEOUT_S)
    if not found:
        raise argparse.ArgumentTypeError(
            f"{text!r} is neither an IP address nor a host name that resolves"
            " (default 127.0.0.1: this machine only; 0.0.0.0: every interface)"
        )
    return text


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
    p.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        default=None,
        help="apply a named alternative before --set: "
        + "; ".join(f"{p.name}: {p.description}" for p in PRESETS.values()),
    )
    p.add_argument("--force", action="store_true", help="overwrite existing output files")


def add_frames_option(p: argparse.ArgumentParser, default: int) -> None:
    """Add ``--frames`` (built-in movements only; a recording has its own frames)."""
    p.add_argument(
        "--frames",
        type=int_at_least(2),
        default=None,
        help=f"frames of a built-in movement (default: {default}; not for recordings)",
    )
    p.set_defaults(builtin_frames=default)


def add_motion_file_options(p: argparse.ArgumentParser) -> None:
    """Add the options that read a recorded motion file (refused with a built-in movement)."""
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
        default=None,
        help="smoothing and differentiation (default: savgol)",
    )
    g.add_argument(
        "--window-s",
        type=finite_float(0.0, lo_open=True),
        default=None,
        help="Savitzky-Golay window [s] (default: 0.25)",
    )
    g.add_argument(
        "--polyorder",
        type=int_at_least(2, MAX_POLYORDER),
        default=None,
        help=f"Savitzky-Golay polynomial order, 2 to {MAX_POLYORDER} (default: 3)",
    )
    g.add_argument(
        "--plane-offset-deg",
        type=finite_float(),
        default=None,
        help="subtracted from elv_angle to give phi [deg] (default: 0; 30: coronal-plane angles)",
    )
    g.add_argument(
        "--allow-implausible",
        action="store_true",
        help="go on with a recording that fails the plausibility checks (see the README)",
    )


_FILE_OPTIONS = (
    ("--columns", "columns"),
    ("--degrees", "degrees"),
    ("--radians", "radians"),
    ("--smoothing", "smoothing"),
    ("--window-s", "window_s"),
    ("--polyorder", "polyorder"),
    ("--plane-offset-deg", "plane_offset_deg"),
)


def _given(args: argparse.Namespace | None, options) -> list[str]:
    return [
        flag
        for flag, attr in options
        if args is not None and getattr(args, attr, None) not in (None, False)
    ]


def parameters(args: argparse.Namespace) -> ModelParameters:
    """The parameters of ``--params`` (or the packaged file), ``--preset``, then ``--set``."""
    overrides = dict(preset(args.preset).overrides) if getattr(args, "preset", None) else {}
    overrides.update(parse_override(text) for text in args.set or [])
    return load_parameters(args.params, overrides)


def resolve_motion(text: str, args: argparse.Namespace | None = None) -> Motion:
    """A built-in movement by name, or a recorded motion file (.mot, .sto, .csv) by path.

    Options that do not apply are refused, never ignored: the motion-file options with a
    built-in movement, ``--frames`` with a recording.
    """
    if text in BUILTIN_MOTIONS:
        given = _given(args, _FILE_OPTIONS)
        if given:
            raise MotionError(
                f"{', '.join(given)} applies to motion files, not to the built-in movement {text!r}"
            )
        frames = getattr(args, "frames", None) or getattr(args, "builtin_frames", 200)
        return builtin_motion(text, frames)
    path = Path(text)
    if path.suffix.lower() in (".mot", ".sto", ".csv") or path.exists():
        from shoulder_pin.io.motion_files import SmoothingOptions, read_motion_file

        if getattr(args, "frames", None) is not None:
            raise MotionError(
                f"--frames applies to the built-in movements; the recording {text} has its own"
                " frames (resampling: see --smoothing)"
            )
        columns = None
        if getattr(args, "columns", None):
            columns = tuple(c.strip() for c in args.columns.split(","))
            if len(columns) != 3:
                raise MotionError(
                    f"--columns {args.columns!r}: give three names PLANE,ELEVATION,ROTATION"
                    " ('-' for a missing one)"
                )
        degrees = True if getattr(args, "degrees", False) else None
        degrees = False if getattr(args, "radians", False) else degrees
        chosen = {
            key: getattr(args, key)
            for key in ("window_s", "polyorder")
            if getattr(args, key, None) is not None
        }
        if getattr(args, "smoothing", None) is not None:
            chosen["method"] = args.smoothing
        return read_motion_file(
            path,
            columns=columns,
            degrees=degrees,
            smoothing=SmoothingOptions(**chosen),
            plane_offset_deg=getattr(args, "plane_offset_deg", None) or 0.0,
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


def plausibility_warnings(
    motion: Motion | None, params: ModelParameters, args: argparse.Namespace
) -> list[str]:
    """Refuse an implausible motion (unless ``--allow-implausible``); the warnings to report.

    Returns:
        The recording's warnings (gaps, milliseconds, spikes), the parameters' (anthropometric
        ranges) and, with ``--allow-implausible``, the refusals overridden: for stderr and the
        results' metadata.

    Raises:
        MotionError: the motion fails a refusal check (the message names each and the override).
    """
    from shoulder_pin.model.plausibility import motion_refusals, parameter_warnings

    refusals = motion_refusals(motion) if motion is not None else []
    if refusals and not getattr(args, "allow_implausible", False):
        raise MotionError(
            "implausible motion: " + "; ".join(refusals) + " (--allow-implausible to go on)"
        )
    recorded = list(motion.metadata.get("warnings", [])) if motion is not None else []
    return [*refusals, *recorded, *parameter_warnings(params)]
