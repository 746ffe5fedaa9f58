"""OpenSim's static optimization on our exported model, for the benchmark and the tests.

Needs the ``opensim`` extra (OpenSim 4.6 from PyPI). The model is written by
:func:`shoulder_pin.io.opensim_model.write_osim`; the coordinates file holds the humerus's YXY
angles and a still scapula (give the parameters ``rhythm.scapular_ratio = 0``), and OpenSim's
``AnalyzeTool`` runs ``StaticOptimization`` (sum of squared activations, our cost with our bounds;
see :mod:`shoulder_pin.io.opensim_model`) on them.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from shoulder_pin.io.opensim_model import HUMERUS_COORDINATES, SCAPULA_COORDINATE, write_osim
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.parameters import ModelParameters


def static_optimization(model_file: Path, motion: Motion, workdir: Path) -> tuple[np.ndarray, ...]:
    """OpenSim's StaticOptimization on the coordinates of a motion.

    Args:
        model_file: an exported ``.osim`` model.
        motion: the humerus's motion (the scapula coordinate is held at 0).
        workdir: a folder for OpenSim's files (coordinates, setup, results).

    Returns:
        The times (k,) [s] and forces (k, n_muscles) [N] OpenSim reports.
    """
    import opensim as osim

    table = osim.TimeSeriesTable()
    labels = osim.StdVectorString()
    for name in (*HUMERUS_COORDINATES, SCAPULA_COORDINATE):
        labels.append(name)
    table.setColumnLabels(labels)
    for t, q in zip(motion.time_s, motion.q, strict=True):
        table.appendRow(float(t), osim.RowVector([float(q[0]), float(q[1]), float(q[2]), 0.0]))
    table.addTableMetaDataString("inDegrees", "no")
    coordinates = workdir / "coordinates.sto"
    osim.STOFileAdapter.write(table, str(coordinates))
    tool = osim.AnalyzeTool()
    tool.setName("so")
    tool.setModelFilename(str(model_file))
    tool.setCoordinatesFileName(str(coordinates))
    tool.setLowpassCutoffFrequency(-1)
    tool.setInitialTime(float(motion.time_s[0]))
    tool.setFinalTime(float(motion.time_s[-1]))
    tool.setResultsDir(str(workdir / "so"))
    so = osim.StaticOptimization()
    so.setStartTime(float(motion.time_s[0]))
    so.setEndTime(float(motion.time_s[-1]))
    so.setConvergenceCriterion(1e-12)
    so.setMaxIterations(1000)
    tool.getAnalysisSet().cloneAndAppend(so)
    setup = workdir / "so_setup.xml"
    tool.printToXML(str(setup))
    try:
        osim.AnalyzeTool(str(setup)).run()  # a tool read from its file loads the coordinates
    finally:
        osim.Logger.removeFileSink()  # the tool logs into its folder: let the folder go
    forces = osim.TimeSeriesTable(str(workdir / "so" / "so_StaticOptimization_force.sto"))
    return np.array(forces.getIndependentColumn()), forces.getMatrix().to_numpy()


def time_static_optimization(
    params: ModelParameters, motion: Motion, workdir: Path
) -> tuple[float, float, int]:
    """Seconds (wall, CPU of this process) of OpenSim's static optimization, and its frames.

    The model is exported with the scapula still (``rhythm.scapular_ratio = 0``); the time
    includes loading the model and writing OpenSim's result files, as a user of OpenSim sees it.
    """
    still = params.with_overrides({"rhythm.scapular_ratio": 0.0})
    model_file = write_osim(workdir / "still.osim", still)
    t0, c0 = time.perf_counter(), time.process_time()
    with _console_to(workdir / "opensim_console.txt"):  # OpenSim prints every frame's iterations
        times, _ = static_optimization(model_file, motion, workdir)
    return time.perf_counter() - t0, time.process_time() - c0, len(times)


@contextlib.contextmanager
def _console_to(path: Path) -> Iterator[None]:
    """Send what native code writes to this process's stdout and stderr into ``path``."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with open(path, "wb") as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
