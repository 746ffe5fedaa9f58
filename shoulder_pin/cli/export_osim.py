"""``shoulder-pin export-osim OUT.osim``: the current parameters as an OpenSim 4 model."""

from __future__ import annotations

import argparse
from pathlib import Path

from shoulder_pin.cli.options import add_common, parameters


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``export-osim`` subcommand."""
    p = sub.add_parser(
        "export-osim",
        help="write the model (parameters, --params/--set) as an OpenSim 4 model file (.osim)",
        description="Write the model as an OpenSim 4 model: humerus coordinates phi, theta, psi"
        " [rad] (two CustomJoints: Y then X, then Y), the scapula coupled to k theta, one"
        " PathActuator per muscle (named as the muscle) wrapping over its WrapSphere. OpenSim"
        " itself is not needed to write it.",
    )
    p.add_argument("out", type=Path, metavar="OUT.osim", help="the model file to write")
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the .osim file; print where."""
    from shoulder_pin.errors import OutputError
    from shoulder_pin.io.opensim_model import write_osim

    if args.out.suffix.lower() != ".osim":
        raise OutputError(f"{args.out}: the model file must end in .osim")
    params = parameters(args)
    path = write_osim(args.out, params, force=args.force)
    print(f"wrote {path} ({params.n_muscles} muscles: {', '.join(params.muscle_names)})")
    return 0
