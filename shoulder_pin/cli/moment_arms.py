"""``shoulder-pin moment-arms``: moment arms W over a scapular-plane abduction sweep (Fig. 3)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from shoulder_pin.cli.options import add_common, finite_float, parameters


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``moment-arms`` subcommand."""
    p = sub.add_parser(
        "moment-arms",
        help="moment arms W over a scapular-plane abduction sweep (CSV + Fig. 3 style PNG)",
    )
    p.add_argument("--out", default=".", help="output directory (default: .)")
    p.add_argument(
        "--step",
        type=finite_float(0.0, 90.0, lo_open=True),
        default=1.0,
        help="elevation step [deg] in (0, 90] (default: 1)",
    )
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write moment_arms.csv and moment_arms.png for a scapular-plane abduction sweep."""
    from shoulder_pin.io.atomic import check_targets
    from shoulder_pin.io.csv_table import write_table_csv
    from shoulder_pin.model.moment_arms import ROWS, moment_arms
    from shoulder_pin.model.muscle_paths import muscle_paths

    params = parameters(args)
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
    metadata = {
        "sweep": "scapular-plane abduction, phi = psi = 0, elevation = -theta",
        "rhythm.scapular_ratio": params.scapular_ratio,
        "parameters_source": params.source,
        "parameters": params.summary(),
    }
    write_table_csv(csv_path, cols, metadata=metadata, force=args.force)
    print(f"wrote {csv_path} (rhythm k = {params.scapular_ratio:.4g})")
    if plot_moment_arms is None:
        print("matplotlib is not installed: no figure (pip install 'shoulder-pin[plots]')")
        return 0
    from shoulder_pin.paper.literature import moment_arm_bands

    plot_moment_arms(
        elevation,
        W,
        params.muscle_names,
        png,
        literature=moment_arm_bands(),
        scapular_ratio=params.scapular_ratio,
        force=args.force,
    )
    print(f"wrote {png}")
    return 0
