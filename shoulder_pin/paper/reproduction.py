"""Section 3 of the paper, reproduced: the four movements, the 45 deg static cases, a report.

:func:`reproduce` writes, into one directory: a results table per movement (CSV), ``summary.json``
(headline numbers, the paper's values, every parameter used, the sensitivity study and the
qualitative checks), ``report.md`` (the paper's numbers beside ours, with reasons) and the figures.
The computations live in :mod:`~shoulder_pin.paper.cases`, :mod:`~shoulder_pin.paper.checks`,
:mod:`~shoulder_pin.paper.sensitivity` and :mod:`~shoulder_pin.paper.report`.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import logging
from collections.abc import Mapping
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
from shoulder_pin.model.presets import PRESETS
from shoulder_pin.paper.cases import (
    MOVEMENT_NAMES,
    cases_45,
    headlines,
    invivo_duration_study,
    literature_comparison,
    load_distance_for,
    moment_arm_crossings,
    run_movements,
)
from shoulder_pin.paper.checks import qualitative_checks
from shoulder_pin.paper.literature import PAPER, moment_arm_bands
from shoulder_pin.paper.parts import Parts
from shoulder_pin.paper.report import render_report
from shoulder_pin.paper.sensitivity import Progress, collect_rows, sensitivity_rows
from shoulder_pin.paper.stability import stability_study
from shoulder_pin.results import TEXT_COLUMN_VALUES, Results

logger = logging.getLogger(__name__)

FIGURES: tuple[str, ...] = ("moment_arms.png", "forces.png", "kinematics.png")
"""The figures :func:`reproduce` draws (Fig. 3, Fig. 4, Fig. 2)."""


def output_paths(out_dir: str | Path, *, figures: bool = True) -> list[Path]:
    """Every file :func:`reproduce` writes into ``out_dir``, in the order it writes them."""
    out = Path(out_dir)
    paths = [out / f"{name}{ext}" for name in MOVEMENT_NAMES for ext in (".csv", ".csv.json")]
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
    workers: int = 1,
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
        workers: processes, this one included, for the independent parts (the sensitivity
            rows, the stability study, the in vivo durations, the other rhythm, each figure; see
            :class:`~shoulder_pin.paper.parts.Parts`); 1 computes everything in this process.
            The files are the same either way (summary.json's ``created`` time aside). The
            steps are reported in the same order, each when its answer is waited for.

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
    with outputs, Parts(workers) as parts:
        summary = _compute(params, n_frames, sensitivity_frames, figures, outputs, progress, parts)
    return summary


def _compute(
    params: ModelParameters,
    n_frames: int,
    sensitivity_frames: int,
    figures: bool,
    outputs: OutputSet,
    progress: Progress | None,
    parts: Parts,
) -> dict[str, Any]:
    """The body of :func:`reproduce`, inside its open output set; ``parts`` runs the parts."""
    say = progress or (lambda msg: logger.info("%s", msg))
    other_k = other_rhythm(params.scapular_ratio)
    # Workers take the parts in this order: the figures first, which this process needs last.
    # It takes back, in the order it needs them (the other rhythm, the load distance, the in
    # vivo durations, ...), those no worker has started. In one process each part is computed
    # where its answer is asked for below.
    drawn = {
        n: parts.submit(draw_figure, n, params, None, outputs.path(n))
        for n in (FIGURES[:1] if figures else ())
    }
    say(f"movements: {', '.join(MOVEMENT_NAMES)} (rhythm k = {params.scapular_ratio:.4g})")
    runs = run_movements(params, n_frames)
    for name in FIGURES[1:] if figures else ():
        drawn[name] = parts.submit(draw_figure, name, params, runs, outputs.path(name))
    stability = parts.submit(stability_study, params, sensitivity_frames)
    rows = sensitivity_rows(params, sensitivity_frames, parts.submit)
    invivo = parts.submit(invivo_duration_study, params, n_frames)
    distance = parts.submit(load_distance_for, params, PAPER.case_load_R_bw_pct)
    other = parts.submit(_rhythm_checks, params, other_k, n_frames)
    summary: dict[str, Any] = {
        "version": __version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    say("band edges of infeasible frames (bisection in time)")
    summary["headlines"] = headlines(runs)
    say("45 deg cases: the slow movement's frame and the static pose")
    summary["cases_45"] = cases_45(params)
    summary["paper"] = PAPER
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
    say(f"qualitative checks again with the other reading of the rhythm, k = {other_k:.4g}")
    summary["other_rhythm_k"] = other_k
    summary["qualitative_other_rhythm"] = other.result()
    say("load distance that gives the paper's loaded 45 deg case")
    summary["load_distance_for_paper_load_m"] = distance.result()
    say("in vivo stand-in: headline against its duration")
    summary["invivo_durations"] = invivo.result()
    summary["sensitivity_frames"] = sensitivity_frames
    summary["sensitivity"] = collect_rows(rows, say)
    say("stability: off, circle, ellipse, penalty")
    summary["stability"] = stability.result()
    summary["warnings"] = parameter_warnings(params)
    summary["figures"] = list(FIGURES) if figures else []

    write_outputs(outputs, runs, summary, list(drawn.values()), progress=say)
    return summary


def _rhythm_checks(params: ModelParameters, k: float, n_frames: int) -> list[dict[str, Any]]:
    """The qualitative checks on the movements with the rhythm ``k``."""
    return qualitative_checks(
        run_movements(params.with_overrides({"rhythm.scapular_ratio": k}), n_frames)
    )


PAPER_RHYTHM_K = 0.5
"""The rhythm the paper's Fig. 3 fixes (humerothoracic : scapulothoracic = 2 : 1)."""


def other_rhythm(k: float) -> float:
    """The other reading of the 2:1 rhythm: the textbook k = 1/3 against the paper's 1/2."""
    textbook = PRESETS["textbook-rhythm"].overrides["rhythm.scapular_ratio"]
    return textbook if abs(k - PAPER_RHYTHM_K) < 1e-9 else PAPER_RHYTHM_K


def plain(value: Any) -> Any:
    """Dataclasses and mappings as dicts, tuples as lists, recursively (for JSON)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value


def draw_figure(
    name: str, params: ModelParameters, runs: Mapping[str, Results] | None, path: Path
) -> Path:
    """Draw one of :data:`FIGURES` to ``path`` (matplotlib imported here, lazily).

    Args:
        name: which figure: ``moment_arms.png`` (from ``params`` alone), ``forces.png`` or
            ``kinematics.png`` (from the movements' ``runs``).
        params: the model.
        runs: the movements' results (None for the moment arms).
        path: where to write the PNG.
    """
    from shoulder_pin.viz.plots import plot_forces, plot_kinematics, plot_moment_arms

    if name == FIGURES[0]:
        elev = np.arange(0.0, 180.0 + 1e-9, 1.0)
        q = np.zeros((elev.size, 3))
        q[:, 1] = -np.radians(elev)
        W = moment_arms(muscle_paths(params, q)).W
        return plot_moment_arms(
            elev,
            W,
            params.muscle_names,
            path,
            literature=moment_arm_bands(),
            scapular_ratio=params.scapular_ratio,
        )
    if runs is None:
        raise ValueError(f"figure {name!r} needs the movements' results")
    return (plot_forces if name == FIGURES[1] else plot_kinematics)(runs, path)


def write_outputs(
    outputs: OutputSet,
    runs: dict[str, Results],
    summary: dict[str, Any],
    drawn: list[Any],
    *,
    progress: Progress,
) -> None:
    """Write every output of :func:`reproduce` into its open output set (see :func:`output_paths`).

    The one place that writes: the tables, the figures (the parts of ``drawn``, each drawing one
    of :data:`FIGURES` into the set; none: no figures), report.md and summary.json, into the set's
    staging directory; the set moves them into place together when :func:`reproduce` leaves it.
    """
    out = outputs.path
    for name, res in runs.items():
        out(f"{name}.csv.json")  # declared: the metadata file beside the table
        write_table_csv(
            out(f"{name}.csv"), res.columns(), metadata=res.metadata(), codes=TEXT_COLUMN_VALUES
        )
    if drawn:
        progress("figures")
        for part in drawn:
            part.result()
    atomic_write_text(out("report.md"), render_report(summary))
    atomic_write_text(out("summary.json"), json.dumps(jsonable(plain(summary)), indent=2) + "\n")
