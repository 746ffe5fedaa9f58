"""Tests of shoulder_pin.io.atomic, csv_table and storage: atomic writes, CSV and .sto tables."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shoulder_pin.errors import MotionFileError, OutputExistsError
from shoulder_pin.io.atomic import atomic_write_text, atomic_writer
from shoulder_pin.io.csv_table import read_table_csv, write_table_csv
from shoulder_pin.io.storage import decode_codes, parse_sto_text, read_sto_table, write_sto


def _listing(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


def test_atomic_write_creates_parents_and_writes(tmp_path: Path) -> None:
    """atomic_write_text creates missing parent directories and leaves exactly the target."""
    target = tmp_path / "a" / "b" / "out.txt"
    atomic_write_text(target, "hello\n")
    assert target.read_text() == "hello\n"
    assert _listing(target.parent) == ["out.txt"]


def test_existing_output_without_force_is_refused(tmp_path: Path) -> None:
    """An existing output without force raises OutputExistsError naming the path and --force."""
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(OutputExistsError) as info:
        atomic_write_text(target, "new")
    assert str(target) in str(info.value) and "--force" in str(info.value)
    assert target.read_text() == "old"
    atomic_write_text(target, "new", force=True)
    assert target.read_text() == "new"
    assert _listing(tmp_path) == ["out.txt"]


def test_writer_raising_midway_keeps_old_file_and_leaves_no_temp(tmp_path: Path) -> None:
    """A writer that raises in the middle leaves the old file intact and no temp file behind."""
    target = tmp_path / "out.txt"
    target.write_text("old content")
    with pytest.raises(RuntimeError, match="boom"), atomic_writer(target, force=True) as f:
        f.write("partial new content")
        raise RuntimeError("boom")
    assert target.read_text() == "old content"
    assert _listing(tmp_path) == ["out.txt"]


def test_writer_raising_on_a_new_file_leaves_nothing(tmp_path: Path) -> None:
    """A failed first write leaves neither the target nor a temporary file."""
    with (
        pytest.raises(ValueError, match="bad"),
        atomic_writer(tmp_path / "new.bin", mode="wb") as f,
    ):
        f.write(b"\x00\x01")
        raise ValueError("bad")
    assert _listing(tmp_path) == []


def test_csv_round_trip_is_exact(tmp_path: Path) -> None:
    """CSV numeric columns (awkward floats, ints, NaN) and str columns read back exactly."""
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(size=50) * 10.0 ** rng.integers(-300, 300, 50), [0.1, -0.0]])
    status = np.array(["ok", "infeasible", "has,comma", 'has "quote"'] * 13)
    cols = {
        "time_s": np.linspace(0, 1, 52),
        "x": x,
        "n": np.arange(52),
        "nan_col": np.full(52, np.nan),
        "status": status,
    }
    meta = {"model": "Terrier 2010", "k": 1 / 3, "flags": [1, 2], "numeric_text": "1.5"}
    path = write_table_csv(tmp_path / "t.csv", cols, metadata=meta)
    back, meta_back = read_table_csv(path)
    assert list(back) == list(cols)
    for name in ("time_s", "x", "n"):
        assert back[name].dtype == float
        np.testing.assert_array_equal(back[name], cols[name])
    assert np.all(np.isnan(back["nan_col"]))
    assert back["status"].tolist() == status.tolist()
    assert meta_back == meta


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=True, width=64), min_size=1))
def test_csv_float_round_trip_property(tmp_path_factory: pytest.TempPathFactory, xs) -> None:
    """Any list of doubles survives write_table_csv -> read_table_csv bit for bit."""
    path = tmp_path_factory.mktemp("csv") / "p.csv"
    write_table_csv(path, {"x": np.array(xs, dtype=float)}, force=True)
    back, _ = read_table_csv(path)
    np.testing.assert_array_equal(back["x"], np.array(xs, dtype=float))


def test_sto_round_trip_columns_values_and_header(tmp_path: Path) -> None:
    """write_sto -> read_sto_table keeps labels, values (exactly), and codes the status column."""
    n = 7
    cols = {
        "time_s": np.linspace(0.0, 0.6, n),
        "R_pct_bw": np.linspace(10, 70, n) / 3.0,
        "theta_rad": -np.linspace(0, 2.5, n),
        "status": np.array(["ok", "ok", "infeasible", "ok", "clipped", "ok", "ok"]),
    }
    path = write_sto(
        tmp_path / "r.sto",
        cols,
        name="shoulder_pin results",
        in_degrees=False,
        metadata={"nRows": "clash", "model": "Terrier 2010"},
    )
    text = path.read_text().splitlines()
    assert text[:5] == ["shoulder_pin results", "version=1", f"nRows={n}", "nColumns=4",
                        "inDegrees=no"]  # fmt: skip
    assert text[text.index("endheader") + 1] == "time\tR_pct_bw\ttheta_rad\tstatus_code"
    back, header = read_sto_table(path)
    assert list(back) == ["time", "R_pct_bw", "theta_rad", "status_code"]
    np.testing.assert_array_equal(back["time"], cols["time_s"])
    np.testing.assert_array_equal(back["R_pct_bw"], cols["R_pct_bw"])
    np.testing.assert_array_equal(back["theta_rad"], cols["theta_rad"])
    codes = decode_codes(header["status_codes"])
    assert [codes[int(c)] for c in back["status_code"]] == cols["status"].tolist()
    assert header["inDegrees"] == "no" and header["name"] == "shoulder_pin results"
    assert header["meta_nRows"] == "clash" and header["model"] == "Terrier 2010"


def test_sto_rejects_whitespace_labels_and_missing_time(tmp_path: Path) -> None:
    """OpenSim cannot read labels with spaces, nor a table without time: write_sto refuses."""
    with pytest.raises(ValueError, match="whitespace"):
        write_sto(tmp_path / "a.sto", {"time": [0.0], "a b": [1.0]}, name="x", in_degrees=False)
    with pytest.raises(ValueError, match="time"):
        write_sto(tmp_path / "b.sto", {"t": [0.0]}, name="x", in_degrees=False)
    assert _listing(tmp_path) == []


def test_sto_reader_accepts_simm_header_and_whitespace_columns(tmp_path: Path) -> None:
    """A SIMM-style header (name, datacolumns, datarows, range) with space-separated data parses."""
    path = tmp_path / "simm.mot"
    path.write_text(
        "name trial\ndatacolumns 2\ndatarows 2\nrange 0 0.01\nAngles are in degrees.\n"
        "endheader\n\ntime   shoulder_elv\n0.00   10.0\n0.01   11.5\n"
    )
    table = parse_sto_text(path)
    assert table.header["name"] == "trial" and table.header["range"] == "0 0.01"
    assert "Angles are in degrees" in table.header["comments"]
    np.testing.assert_array_equal(table.numeric_column("shoulder_elv"), [10.0, 11.5])
    np.testing.assert_array_equal(table.line_numbers, [9, 10])


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("", "empty"),
        ("a\nnRows=1\ntime\tx\n0\t1\n", "endheader"),
        ("a\nendheader\n", "no column labels"),
        ("a\nendheader\nt\tx\n0\t1\n", "line 3"),
        ("a\nendheader\ntime\tx\n0\t1\n1\t2\t3\n", "line 5: 3 fields, expected 2"),
        ("a\nnRows=3\nendheader\ntime\tx\n0\t1\n", "nRows=3"),
        ("a\nendheader\ntime\tx\n0\tabc\n", "line 4, column 'x'"),
        ("a\nendheader\ntime\tx\tx\n0\t1\t2\n", "appears twice"),
    ],
)
def test_bad_sto_files_name_file_and_line(tmp_path: Path, text: str, fragment: str) -> None:
    """Every malformed Storage file raises MotionFileError naming the file and what is wrong."""
    path = tmp_path / "bad.sto"
    path.write_text(text)
    with pytest.raises(MotionFileError) as info:
        read_sto_table(path)
    assert str(path) in str(info.value) and fragment in str(info.value)


def test_missing_file_is_a_motion_file_error(tmp_path: Path) -> None:
    """Reading a file that does not exist raises MotionFileError naming it."""
    with pytest.raises(MotionFileError, match="not found"):
        read_table_csv(tmp_path / "nope.csv")


def test_written_numbers_are_shortest_repr(tmp_path: Path) -> None:
    """Floats are written as repr (0.1 stays '0.1', not '0.10000000000000001')."""
    path = write_table_csv(tmp_path / "r.csv", {"x": np.array([0.1, 1 / 3, 1e-300, math.pi])})
    lines = path.read_text().splitlines()
    assert lines[1:] == ["0.1", repr(1 / 3), "1e-300", repr(math.pi)]
