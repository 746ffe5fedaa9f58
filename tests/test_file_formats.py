"""Our files as the ecosystem reads them: pandas (default options), OpenSim 4.6, the JSON beside.

The OpenSim part skips outside CI when OpenSim is not installed; under CI (env var CI set) it runs.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from shoulder_pin.io.cells import jsonable
from shoulder_pin.io.motion_files import SmoothingOptions, read_motion_file, state_labels
from shoulder_pin.io.sidecar import read_sidecar, sidecar_path
from shoulder_pin.io.storage import read_sto_table, write_sto
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.pipeline import analyze
from shoulder_pin.results import TEXT_COLUMN_VALUES

pd = pytest.importorskip("pandas")


@pytest.fixture(scope="module")
def results(params):
    """Slow abduction with conjunct rotation: solved and infeasible frames."""
    return analyze(builtin_motion("slow-abduction-rotation", 60), params)


def test_pandas_reads_our_csv_with_default_options(results, tmp_path) -> None:
    """pandas.read_csv with no options reads every column and number; the JSON has the rest."""
    path = results.to_csv(tmp_path / "r.csv")
    df = pd.read_csv(path)
    cols = results.columns()
    assert list(df.columns) == list(cols)
    for name, values in cols.items():
        if values.dtype.kind in "UO":
            assert df[name].astype(str).tolist() == values.astype(str).tolist()
        else:
            np.testing.assert_array_equal(df[name].to_numpy(dtype=float), values)
    doc = json.loads(sidecar_path(path).read_text())
    assert doc["metadata"] == jsonable(results.metadata())
    assert doc["codes"] == {k: list(v) for k, v in TEXT_COLUMN_VALUES.items()}


def test_dataframes_carry_units_and_provenance(results) -> None:
    """The wide and the tidy DataFrame name their units and keep the provenance in attrs."""
    wide = results.to_dataframe()
    assert wide.attrs["metadata"] == results.metadata()
    tidy = results.to_dataframe(long=True)
    n, m = results.n_frames, results.params.n_muscles
    assert len(tidy) == n * m
    assert {"time_s", "muscle", "F_N", "F_pct_max", "L_mm", "W_theta_mm"} <= set(tidy.columns)
    one = tidy[(tidy["frame"] == 7) & (tidy["muscle"] == results.params.muscle_names[2])]
    assert one["F_N"].item() == results.F[7, 2]
    assert one["W_theta_mm"].item() == pytest.approx(1e3 * results.W[7, 1, 2], rel=1e-15)
    assert tidy.attrs["metadata"] == results.metadata()


def test_results_repr_is_short(results) -> None:
    """repr(Results) is one short line naming the motion, the frames and the statuses."""
    text = repr(results)
    assert len(text) < 300 and "\n" not in text
    assert results.motion.name in text and f"frames={results.n_frames}" in text


def test_status_codes_are_the_same_in_every_file(params, tmp_path) -> None:
    """Two runs with different sets of statuses write the same status_codes header line."""
    solved_only = analyze(builtin_motion("slow-abduction", 20), params)
    textbook = params.with_overrides({"rhythm.scapular_ratio": 1.0 / 3.0})  # infeasible frames
    mixed = analyze(builtin_motion("slow-abduction-rotation", 60), textbook)
    assert set(solved_only.status) != set(mixed.status)
    a = read_sto_table(solved_only.to_sto(tmp_path / "a.sto"))[1]
    b = read_sto_table(mixed.to_sto(tmp_path / "b.sto"))[1]
    assert a["status_codes"] == b["status_codes"]
    assert a["status_codes"] == ",".join(
        f"{i}:{v}" for i, v in enumerate(TEXT_COLUMN_VALUES["status"])
    )


def test_sto_header_values_have_no_equals_sign(results, tmp_path) -> None:
    """Every header value is one line without '='; the JSON beside has the full provenance."""
    path = results.to_sto(tmp_path / "r.sto")
    lines = path.read_text().split("endheader")[0].splitlines()[1:]
    assert all(line.count("=") == 1 for line in lines if line.strip())
    _, header = read_sto_table(path)
    assert header["metadata_file"] == "r.sto.json"
    assert read_sidecar(path)["metadata"] == jsonable(results.metadata())


def test_moco_state_columns_are_recognised(tmp_path) -> None:
    """An OpenSim 4 / Moco states file (/jointset/.../value columns) reads without --columns."""
    motion = builtin_motion("slow-abduction", 30)
    t = motion.time_s
    cols = {
        "time": t,
        "/jointset/shoulder0/elv_angle/value": motion.q[:, 0],
        "/jointset/shoulder1/shoulder_elv/value": -motion.q[:, 1],
        "/jointset/shoulder1/shoulder_elv/speed": -motion.qd[:, 1],
        "/jointset/shoulder2/shoulder_rot/value": motion.q[:, 2] + motion.q[:, 0],
    }
    path = write_sto(tmp_path / "states.sto", cols, name="states", in_degrees=False)
    assert state_labels(list(cols), "shoulder_elv") == ["/jointset/shoulder1/shoulder_elv/value"]
    read = read_motion_file(path, smoothing=SmoothingOptions(method="none"))
    np.testing.assert_allclose(read.q[:, 1], motion.q[:, 1], atol=1e-12)


def _opensim():
    if os.environ.get("CI"):
        import opensim

        return opensim
    return pytest.importorskip("opensim", reason="OpenSim is not installed")


def test_opensim_reads_our_sto_and_every_header_value_intact(results, tmp_path) -> None:
    """OpenSim reads our .sto: the same numbers, and every header value exactly as we wrote it."""
    osim = _opensim()
    path = results.to_sto(tmp_path / "r.sto")
    _, header = read_sto_table(path)
    table = osim.TimeSeriesTable(str(path))
    keys = set(table.getTableMetaDataKeys())
    structural = ("name", "version", "nRows", "nColumns")  # OpenSim consumes these itself
    written = {k: v for k, v in header.items() if k not in structural}
    for key, value in written.items():
        assert key in keys, key
        assert table.getTableMetaDataAsString(key) == value, key
    labels = list(table.getColumnLabels())
    ours, _ = read_sto_table(path)
    matrix = table.getMatrix().to_numpy()
    np.testing.assert_array_equal(np.array(table.getIndependentColumn()), ours["time"])
    for j, label in enumerate(labels):
        finite = np.isfinite(ours[label])
        np.testing.assert_array_equal(matrix[finite, j], ours[label][finite])
        assert np.isnan(matrix[~finite, j]).all()  # OpenSim reads inf (and NaN) as NaN
