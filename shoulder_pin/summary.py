"""The headline numbers of a run (:class:`Summary`) and runs of frame indices, from its table.

Computed from the per-frame reaction, elevation, status and residual alone, so a summary can be
made from a :class:`~shoulder_pin.results.Results` or from a table streamed to disk.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from shoulder_pin.solve.recruitment import INFEASIBLE, SOLVED


def frame_ranges(frames: np.ndarray) -> list[list[int]]:
    """Runs of consecutive frame indices, e.g. [3, 4, 5, 9] -> [[3, 5], [9, 9]]."""
    idx = np.asarray(frames, dtype=int).ravel()
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) != 1)
    starts = np.concatenate([idx[:1], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], idx[-1:]])
    return [[int(a), int(b)] for a, b in zip(starts, ends, strict=True)]


def format_frame_ranges(ranges: list[list[int]], limit: int = 4) -> str:
    """Text for :func:`frame_ranges`: ``"frames 3-5, 9"`` (at most ``limit`` runs, then "...")."""
    parts = [f"{a}" if a == b else f"{a}-{b}" for a, b in ranges[:limit]]
    more = f", ... ({len(ranges) - limit} more runs)" if len(ranges) > limit else ""
    return ("frame " if len(ranges) == 1 and ranges[0][0] == ranges[0][1] else "frames ") + (
        ", ".join(parts) + more
    )


@dataclasses.dataclass(frozen=True)
class Summary:
    """Headline numbers of a run: maximum reaction (all frames, solved frames only) and counts.

    The maximum over all frames includes infeasible frames (their best-effort forces); where it
    falls on one, ``max_R_on_infeasible_frame`` says so. Nothing is dropped silently.

    Attributes:
        max_R_bw_pct: maximum joint reaction over all frames [% BW].
        elevation_at_max_deg: elevation at that frame [deg]; time_at_max_s its time [s].
        max_R_on_infeasible_frame: whether that frame is infeasible (best-effort forces).
        n_frames, n_solved, n_infeasible, n_failed: frame counts; n_qp: frames that needed the QP.
        max_residual_Nm: largest moment residual of any frame [N m].
        max_R_bw_pct_solved: maximum over solved frames [% BW], None if none is solved;
            elevation_at_max_solved_deg its elevation [deg].
        infeasible_elevation_range_deg: (lowest, highest) elevation of the infeasible frames
            [deg], None if there are none.
        infeasible_frames, failed_frames: runs of frame indices, [[first, last], ...].
        stability_mode: the glenoid stability mode of the run (None from a bare table);
            n_unstable: frames feasible without the border but not with it; n_outside_border,
            n_towards_glenoid: frames whose R is outside the border / points into the glenoid;
            min_stability_margin_deg: the smallest angular margin to the border [deg].
    """

    max_R_bw_pct: float
    elevation_at_max_deg: float
    time_at_max_s: float
    max_R_on_infeasible_frame: bool
    n_frames: int
    n_solved: int
    n_infeasible: int
    n_failed: int
    n_qp: int
    max_residual_Nm: float
    max_R_bw_pct_solved: float | None
    elevation_at_max_solved_deg: float | None
    infeasible_elevation_range_deg: tuple[float, float] | None
    infeasible_frames: tuple[tuple[int, int], ...]
    failed_frames: tuple[tuple[int, int], ...]
    stability_mode: str | None = None
    n_unstable: int | None = None
    n_outside_border: int | None = None
    n_towards_glenoid: int | None = None
    min_stability_margin_deg: float | None = None

    def as_dict(self) -> dict[str, Any]:
        """The fields as plain JSON-ready Python (tuples as lists)."""
        return {f.name: _listed(getattr(self, f.name)) for f in dataclasses.fields(self)}


def _listed(value: Any) -> Any:
    return [_listed(v) for v in value] if isinstance(value, tuple) else value


def summarize(
    R_bw_pct: np.ndarray,
    elevation_deg: np.ndarray,
    time_s: np.ndarray,
    status: np.ndarray,
    residual_Nm: np.ndarray,
    n_qp: int,
) -> Summary:
    """The :class:`Summary` of a run from its per-frame columns.

    Args:
        R_bw_pct: joint reaction per frame, shape (n,) [% BW].
        elevation_deg: elevation per frame, shape (n,) [deg].
        time_s: time per frame, shape (n,) [s].
        status: per frame, one of the recruitment's statuses, shape (n,).
        residual_Nm: moment residual per frame, shape (n,) [N m].
        n_qp: frames that needed the QP.
    """
    R = np.asarray(R_bw_pct)
    k = int(np.argmax(R))
    elev = np.asarray(elevation_deg)
    status = np.asarray(status)
    solved = status == SOLVED
    infeasible = status == INFEASIBLE
    ks = int(np.flatnonzero(solved)[np.argmax(R[solved])]) if solved.any() else None
    return Summary(
        max_R_bw_pct=float(R[k]),
        elevation_at_max_deg=float(elev[k]),
        time_at_max_s=float(time_s[k]),
        max_R_on_infeasible_frame=bool(status[k] == INFEASIBLE),
        n_frames=int(R.size),
        n_solved=int(solved.sum()),
        n_infeasible=int(infeasible.sum()),
        n_failed=int(np.sum(~solved & ~infeasible)),
        n_qp=int(n_qp),
        max_residual_Nm=float(np.max(residual_Nm)),
        max_R_bw_pct_solved=None if ks is None else float(R[ks]),
        elevation_at_max_solved_deg=None if ks is None else float(elev[ks]),
        infeasible_elevation_range_deg=(
            (float(elev[infeasible].min()), float(elev[infeasible].max()))
            if infeasible.any()
            else None
        ),
        infeasible_frames=tuple(tuple(r) for r in frame_ranges(np.flatnonzero(infeasible))),
        failed_frames=tuple(tuple(r) for r in frame_ranges(np.flatnonzero(~solved & ~infeasible))),
    )
