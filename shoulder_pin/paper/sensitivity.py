"""The sensitivity study: the headline numbers for each reading of the paper's ambiguous choices."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.model.presets import PRESETS
from shoulder_pin.paper.cases import cases_45, headlines, moment_arm_crossings, run_movements
from shoulder_pin.paper.parts import Parts

Progress = Callable[[str], None]

SENSITIVITY: tuple[tuple[str, str, tuple[Any, ...]], ...] = (
    (
        "rhythm k",
        "rhythm.scapular_ratio",
        (0.5, PRESETS["textbook-rhythm"].overrides["rhythm.scapular_ratio"]),
    ),
    ("cost weighting E", "recruitment.cost_weighting", ("stress", "force_per_pcsa", "force")),
    ("force side in Eq. 18", "reaction.force_side", ("origin", "insertion")),
    ("body weight [N]", "body.weight_N", (700.0, 750.0, 800.0)),
    ("load distance [m]", "load.distance_m", (0.35, 0.5, 0.65)),
    ("inertia I_l, I_t [kg m^2]", "arm.inertia_swap", ((0.024, 0.003), (0.003, 0.024))),
)
"""The ambiguous choices of the paper and the values the sensitivity study tries."""


def _headline(params: ModelParameters, n_frames: int) -> dict[str, Any]:
    """One row of the table: headline numbers from solved frames and band edges only.

    Each movement's maximum over its feasible part, its infeasible frames, the 45 deg cases (the
    slow movement's frame) and the AD/PD crossings.
    """
    row: dict[str, Any] = {}
    for name, h in headlines(run_movements(params, n_frames)).items():
        row[f"{name}.max_R_bw_pct"] = h.max_R_bw_pct
        row[f"{name}.n_infeasible"] = h.summary.n_infeasible
    no_load, load = cases_45(params)
    row["case_45.no_load_R_bw_pct"] = no_load.moving_R_bw_pct
    row["case_45.load_R_bw_pct"] = load.moving_R_bw_pct
    for c in moment_arm_crossings(params):
        row[f"{c.muscle}_elevating_from_deg"] = c.elevation_deg
    return row


def sensitivity(
    params: ModelParameters, n_frames: int = 150, progress: Progress | None = None
) -> list[dict[str, Any]]:
    """Headline numbers for each value of each ambiguous choice (one choice changed at a time)."""
    return collect_rows(sensitivity_rows(params, n_frames), progress)


def sensitivity_rows(
    params: ModelParameters,
    n_frames: int = 150,
    submit: Callable[..., Any] | None = None,
) -> list[tuple[str, dict[str, Any], Any]]:
    """The rows of :func:`sensitivity`, their numbers handed to ``submit`` as parts.

    Args:
        params: the parameters in force (each row changes one choice).
        n_frames: frames per movement.
        submit: runs ``_headline(variant, n_frames)`` as a part (see
            :class:`~shoulder_pin.paper.parts.Parts`; None: each computed when asked for).

    Returns:
        Per row: its progress message, its first columns (choice, key, value, default) and the
        part whose ``result()`` is the rest; the rows equal to the defaults share one part.
    """
    submit = submit if submit is not None else Parts().submit
    rows = []
    base = params.summary()
    base_part: Any = None  # the defaults recur in every group: compute once
    for label, key, values in SENSITIVITY:
        for value in values:
            if key == "arm.inertia_swap":
                over = {
                    "arm.inertia_longitudinal_kgm2": value[0],
                    "arm.inertia_transverse_kgm2": value[1],
                }
                shown = f"I_l = {value[0]:g}, I_t = {value[1]:g}"
                is_default = math.isclose(value[0], params.inertia_longitudinal_kgm2)
            else:
                over = {key: value}
                shown = f"{value:.4g}" if isinstance(value, float) else str(value)
                current = params.summary()[key]
                is_default = (
                    math.isclose(value, current) if isinstance(value, float) else value == current
                )
            head = {"choice": label, "key": key, "value": shown, "default": bool(is_default)}
            variant = params.with_overrides(over)
            if variant.summary() == base:
                if base_part is None:
                    base_part = submit(_headline, variant, n_frames)
                part = base_part
            else:
                part = submit(_headline, variant, n_frames)
            rows.append((f"sensitivity: {label} = {shown}", head, part))
    return rows


def collect_rows(
    rows: list[tuple[str, dict[str, Any], Any]], progress: Progress | None = None
) -> list[dict[str, Any]]:
    """The table of :func:`sensitivity` from its :func:`sensitivity_rows`, in order.

    ``progress`` is called with each row's message before its numbers are waited for.
    """
    out = []
    for message, head, part in rows:
        if progress:
            progress(message)
        out.append({**head, **part.result()})
    return out
