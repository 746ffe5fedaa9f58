"""Section 3 of the paper, reproduced: the four movements, the 45 deg static cases, a report.

:func:`reproduce` writes, into one directory: a results table per movement (CSV), ``summary.json``
(headline numbers, the paper's values, every parameter used, the sensitivity study and the
qualitative checks), ``report.md`` (the paper's numbers beside ours, with reasons) and the figures.
The computations live in :mod:`~shoulder_pin.paper.cases`, :mod:`~shoulder_pin.paper.checks`,
:mod:`~shoulder_pin.paper.sensitivity` and :mod:`~shoulder_pin.paper.report`.
"""

from __future__ import annotations

import datetime
import json
import logging
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin import __version__
from shoulder_pin.io.atomic import atomic_write_text
from shoulder_pin.io.cells import jsonable
from shoulder_pin.io.csv_table import write_table_csv
from shoulder_pin.io.output_set import OutputSet
from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters, load_parameters
from shoulder_pin.model.plausibility import parameter_warnings
from shoulder_pin.paper.cases import (
    MOVEMENTS,
    literature_comparison,
    load_distance_for,
    moment_arm_crossings,
    run_movements,
    static_45,
)
from shoulder_pin.paper.checks import qualitative_checks
from shoulder_pin.paper.literature import PAPER_RESULTS, moment_arm_bands
from shoulder_pin.paper.report import reasons_for, render_report
from shoulder_pin.paper.sensitivity import Progress, sensitivity
from shoulder_pin.paper.stability import stability_study
from shoulder_pin.results import Results

logger = logging.getLogger(__name__)

FIGURES: tuple[str, ...] = ("moment_arms.png", "forces.png", "kinematics.png")
"""The figures :func:`reproduce` draws (Fig. 3, Fig. 4, Fig. 2)."""


def output_paths(out_dir: str | Path, *, figures: bool = True) -> list[Path]:
    """Every file :func:`reproduce` writes into ``out_dir``, in the order it writes them."""
    out = Path(out_dir)
    paths = [out / f"{name}.csv" for name in MOVEMENTS]
    if figures:
        paths += [out / name for name in FIGURES]
    return [*paths, out / "report.md", out / "summary.json"]


def reproduce(
    out_dir: str | Path,
    params: ModelParameters | None = None,
    *,
    n_frames: int = 400,
    sensitivity_frames: int = 150,
    figures: bool = True,
    force: bool = False,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run section 3 of the paper and write the tables, summary.json, report.md and figures.

    Args:
        out_dir: output directory (created).
        params: the model; None loads the defaults.
        n_frames: frames per movement.
        sensitivity_frames: frames per movement in the sensitivity and stability studies.
        figures: draw the PNG figures (needs matplotlib, the ``plots`` extra).
        force: overwrite existing outputs.
        progress: called with a short message at each step (the CLI prints them).

    Returns:
        The summary (as written to summary.json).

    Raises:
        OutputExistsError: some outputs exist and ``force`` is false; checked before anything is
            computed or written (see :func:`output_paths`).
        OutputError: ``out_dir`` cannot be written (named, before the computation), another run
            is writing into it, or it is a file.

    The files appear together at the end or not at all (Ctrl-C included); figures of an earlier
    run that this one does not draw are removed (:class:`~shoulder_pin.io.output_set.OutputSet`).
    """
    params = params if params is not None else load_parameters()
    outputs = OutputSet(
        out_dir,
        [p.name for p in output_paths(out_dir, figures=figures)],
        force=force,
        inputs=[source]
        if Path(source := params.source.removesuffix(" + overrides")).is_file()
        else [],
        possible=[p.name for p in output_paths(out_dir, figures=True)],
    )
    with outputs:
        summary = _compute(params, n_frames, sensitivity_frames, figures, outputs, progress)
    return summary


def _compute(
    params: ModelParameters,
    n_frames: int,
    sensitivity_frames: int,
    figures: bool,
    outputs: OutputSet,
    progress: Progress | None,
) -> dict[str, Any]:
    """The body of :func:`reproduce`, inside its open output set."""
    say = progress or (lambda msg: logger.info("%s", msg))
    say("movements: " + ", ".join(MOVEMENTS))
    runs = run_movements(params, n_frames)
    summary: dict[str, Any] = {
        "version": __version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    for name, res in runs.items():
        summary[name] = res.summary()
    say("static 45 deg cases")
    summary["static_45deg"] = static_45(params)
    summary["paper"] = PAPER_RESULTS
    summary["parameters"] = {
        **params.summary(),
        "n_frames": n_frames,
        "formulation": "body",
        "continuous_paths": True,
    }
    summary["muscles"] = list(params.muscle_names)
    summary["moment_arm_crossings"] = moment_arm_crossings(params)
    summary["literature_moment_arms"] = literature_comparison(params)
    summary["qualitative"] = qualitative_checks(runs)
    say("qualitative checks again with rhythm k = 1/2")
    summary["qualitative_rhythm_one_half"] = qualitative_checks(
        run_movements(params.with_overrides({"rhythm.scapular_ratio": 0.5}), n_frames)
    )
    say("load distance that gives the paper's 95 % BW")
    summary["load_distance_for_paper_2kg_m"] = load_distance_for(
        params, PAPER_RESULTS["static_45deg"]["load_2kg_R_bw_pct"]
    )
    summary["sensitivity_frames"] = sensitivity_frames
    summary["sensitivity"] = sensitivity(params, sensitivity_frames, say)
    say("stability: off, circle, ellipse, penalty")
    summary["stability"] = stability_study(params, sensitivity_frames)
    summary["reasons"] = reasons_for(summary)
    summary["warnings"] = parameter_warnings(params)
    summary["figures"] = list(FIGURES) if figures else []

    write_outputs(outputs, runs, summary, params, figures=figures, progress=say)
    return summary


def write_outputs(
    outputs: OutputSet,
    runs: dict[str, Results],
    summary: dict[str, Any],
    params: ModelParameters,
    *,
    figures: bool,
    progress: Progress,
) -> None:
    """Write every output of :func:`reproduce` into its open output set (see :func:`output_paths`).

    The one place that writes: the tables, the figures (matplotlib imported here, lazily),
    report.md and summary.json, into the set's staging directory; the set moves them into place
    together when :func:`reproduce` leaves it.
    """
    out = outputs.path
    for name, res in runs.items():
        write_table_csv(out(f"{name}.csv"), res.columns(), metadata=res.metadata())
    if figures:
        progress("figures")
        from shoulder_pin.viz.plots import plot_forces, plot_kinematics, plot_moment_arms

        elev = np.arange(0.0, 180.0 + 1e-9, 1.0)
        q = np.zeros((elev.size, 3))
        q[:, 1] = -np.radians(elev)
        W = moment_arms(muscle_paths(params, q)).W
        plot_moment_arms(
            elev,
            W,
            params.muscle_names,
            out(FIGURES[0]),
            literature=moment_arm_bands(),
            scapular_ratio=params.scapular_ratio,
        )
        plot_forces(runs, out(FIGURES[1]))
        plot_kinematics(runs, out(FIGURES[2]))
    atomic_write_text(out("report.md"), render_report(summary))
    atomic_write_text(out("summary.json"), json.dumps(jsonable(summary), indent=2) + "\n")
