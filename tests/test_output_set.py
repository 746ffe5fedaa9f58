"""Tests of shoulder_pin.io.output_set: a run's files are staged, locked and committed together."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from shoulder_pin.errors import OutputError, OutputExistsError
from shoulder_pin.io.output_set import STAGING_PREFIX, OutputSet


def _listing(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


def test_files_appear_only_at_the_end(tmp_path: Path) -> None:
    """Inside the with block the target directory has no new file; after it, all of them."""
    out = tmp_path / "out"
    with OutputSet(out, ["a.csv", "b.json"]) as outputs:
        outputs.path("a.csv").write_text("a")
        outputs.path("b.json").write_text("b")
        assert [n for n in _listing(out) if not n.startswith(STAGING_PREFIX)] == []
    assert _listing(out) == ["a.csv", "b.json"]
    assert outputs.written == [out / "a.csv", out / "b.json"]


def test_an_exception_leaves_the_directory_as_it_was(tmp_path: Path) -> None:
    """A run failing half-way (Ctrl-C included) leaves the old files and no staging directory."""
    (tmp_path / "a.csv").write_text("old")
    with pytest.raises(KeyboardInterrupt), OutputSet(tmp_path, ["a.csv"], force=True) as outputs:
        outputs.path("a.csv").write_text("new")
        raise KeyboardInterrupt
    assert _listing(tmp_path) == ["a.csv"]
    assert (tmp_path / "a.csv").read_text() == "old"


def test_a_failed_run_removes_the_directories_it_created(tmp_path: Path) -> None:
    """An output directory created by a run that then fails is removed again (it is empty)."""
    with pytest.raises(RuntimeError), OutputSet(tmp_path / "x" / "y", ["a.csv"]):
        raise RuntimeError("computation failed")
    assert _listing(tmp_path) == []


def test_stale_files_of_an_earlier_run_are_removed(tmp_path: Path) -> None:
    """A file the command may write but did not write this time does not survive the commit."""
    (tmp_path / "a.csv").write_text("old")
    (tmp_path / "figure.png").write_text("old figure")
    (tmp_path / "mine.txt").write_text("the user's own file")
    with OutputSet(tmp_path, ["a.csv"], force=True, possible=["figure.png"]) as outputs:
        outputs.path("a.csv").write_text("new")
    assert _listing(tmp_path) == ["a.csv", "mine.txt"]
    assert (tmp_path / "a.csv").read_text() == "new"


def test_existing_files_without_force_are_refused_before_anything(tmp_path: Path) -> None:
    """Without force, any existing target (including a stale one) refuses the run at entry."""
    (tmp_path / "figure.png").write_text("old")
    with pytest.raises(OutputExistsError, match=r"figure\.png"):
        OutputSet(tmp_path, ["a.csv"], possible=["figure.png"]).__enter__()
    assert _listing(tmp_path) == ["figure.png"]


def test_an_input_is_never_a_target_even_with_force(tmp_path: Path) -> None:
    """A target that is one of the run's inputs is refused, --force or not, naming both."""
    source = tmp_path / "trial.csv"
    source.write_text("the recording")
    with pytest.raises(OutputError, match=r"trial\.csv: is an input of this run"):
        OutputSet(tmp_path, ["trial.csv"], force=True, inputs=[source]).__enter__()
    assert source.read_text() == "the recording"


def test_a_second_run_into_the_same_directory_is_refused(tmp_path: Path) -> None:
    """While one run holds the directory, another is refused at once with a clear message."""
    with OutputSet(tmp_path, ["a.csv"]) as first:
        with pytest.raises(OutputError, match="another shoulder-pin run is writing into"):
            OutputSet(tmp_path, ["b.csv"]).__enter__()
        first.path("a.csv").write_text("a")
    with OutputSet(tmp_path, ["b.csv"]) as second:  # the lock is released at the end
        second.path("b.csv").write_text("b")
    assert _listing(tmp_path) == ["a.csv", "b.csv"]


def test_an_unwritable_directory_is_named_before_the_computation(tmp_path, monkeypatch) -> None:
    """No permission to write into the output directory: OutputError naming it, at entry."""

    def denied(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "mkdtemp", denied)
    with pytest.raises(OutputError, match=rf"{tmp_path}: cannot write into the output directory"):
        OutputSet(tmp_path, ["a.csv"]).__enter__()


def test_a_staging_directory_left_by_a_killed_run_is_cleaned(tmp_path: Path) -> None:
    """The next run removes the staging directory a killed (SIGKILL) run left behind."""
    (tmp_path / f"{STAGING_PREFIX}dead").mkdir()
    (tmp_path / f"{STAGING_PREFIX}dead" / "a.csv").write_text("half")
    with OutputSet(tmp_path, ["a.csv"]) as outputs:
        outputs.path("a.csv").write_text("whole")
    assert _listing(tmp_path) == ["a.csv"]


def test_undeclared_names_are_refused(tmp_path: Path) -> None:
    """A run may only write the files it declared (those were checked up front)."""
    with OutputSet(tmp_path, ["a.csv"]) as outputs, pytest.raises(ValueError, match=r"b\.csv"):
        outputs.path("b.csv")
    with pytest.raises(ValueError, match="plain file name"):
        OutputSet(tmp_path, ["sub/a.csv"])
