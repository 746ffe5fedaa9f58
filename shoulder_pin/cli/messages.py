"""What the command line prints besides results: exit codes and the infeasible-frames warning."""

from __future__ import annotations

import sys

EXIT_ERROR = 2
"""Exit code of a run stopped by an error of shoulder_pin (bad input, unwritable output)."""

EXIT_STRICT_INFEASIBLE = 3
"""Exit code of ``--strict`` runs with infeasible or failed frames."""


def warn(text: str) -> None:
    """Print ``shoulder-pin: warning: TEXT`` on stderr."""
    print(f"shoulder-pin: warning: {text}", file=sys.stderr)


def report_infeasible(summary: dict, label: str, strict: bool) -> int:
    """Warn about infeasible and failed frames of a summary; the exit code they call for."""
    from shoulder_pin.results import format_frame_ranges

    n_inf, n_failed = summary["n_infeasible"], summary["n_failed"]
    if not n_inf + n_failed:
        return 0
    tail = "; exit code 3 (--strict)" if strict else ""
    if n_inf:
        lo, hi = summary["infeasible_elevation_range_deg"]
        warn(
            f"{label}: {n_inf} of {summary['n_frames']} frames infeasible"
            f" ({format_frame_ranges(summary['infeasible_frames'])}, elevation {lo:.0f}-{hi:.0f}"
            " deg): no muscle forces within [F_min, F_max] produce the required moment; their"
            " best-effort forces are written with status 'infeasible' and the moment residual"
            f" in residual_Nm (max {summary['max_residual_Nm']:.3g} N m){tail}"
        )
    if n_failed:
        warn(
            f"{label}: {n_failed} of {summary['n_frames']} frames failed"
            f" ({format_frame_ranges(summary['failed_frames'])}): the solver's forces could not be"
            f" verified; written with status 'failed'{tail}"
        )
    return EXIT_STRICT_INFEASIBLE if strict else 0
