"""Text tables as read from a file, before conversion: :class:`TextTable` and line helpers.

Parsing errors raise :class:`~shoulder_pin.errors.MotionFileError` naming the file and the line (and
column) at fault.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin.errors import MotionFileError


@dataclasses.dataclass(frozen=True)
class TextTable:
    """A table as read from a text file, before conversion: cells are still strings.

    Attributes:
        path: the file read.
        labels: the column labels, in file order.
        rows: the cells, one list per data row, each of ``len(labels)`` strings.
        line_numbers: the 1-based line of each row in the file, shape (n_rows,).
        header: for Storage files the header's ``key=value`` pairs (and ``name``, SIMM-style
            ``datacolumns``/``datarows``/``range``, free text under ``comments``); for CSV the
            decoded ``# key: value`` metadata.
        label_line: the 1-based line of the column labels.
    """

    path: Path
    labels: list[str]
    rows: list[list[str]]
    line_numbers: np.ndarray
    header: dict[str, Any]
    label_line: int

    @property
    def n_rows(self) -> int:
        """Number of data rows."""
        return len(self.rows)

    def index(self, label: str) -> int:
        """Position of the column ``label``.

        Raises:
            MotionFileError: no such column (the message lists the available ones).
        """
        try:
            return self.labels.index(label)
        except ValueError:
            raise MotionFileError(
                f"{self.path}: no column {label!r} (line {self.label_line} has the columns: "
                f"{', '.join(self.labels)})"
            ) from None

    def numeric_column(self, label: str, *, finite: bool = False) -> np.ndarray:
        """The column ``label`` as floats, shape (n_rows,).

        Args:
            label: the column label.
            finite: also reject NaN and infinite values.

        Raises:
            MotionFileError: a missing column, a cell that is not a number, or (``finite``) a NaN
                or infinite value; the message names the file, line and column.
        """
        j = self.index(label)
        out = np.empty(self.n_rows)
        for i, row in enumerate(self.rows):
            cell = row[j]
            try:
                out[i] = float(cell)
            except ValueError:
                raise MotionFileError(
                    f"{self.path}, line {self.line_numbers[i]}, column {label!r} (field {j + 1}):"
                    f" {cell!r} is not a number"
                ) from None
            if finite and not math.isfinite(out[i]):
                raise MotionFileError(
                    f"{self.path}, line {self.line_numbers[i]}, column {label!r} (field {j + 1}):"
                    f" {cell!r} is not a finite value"
                )
        return out


def read_lines(path: str | os.PathLike[str]) -> tuple[Path, list[str]]:
    """The file's lines (UTF-8, BOM dropped); MotionFileError if missing, unreadable or empty."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise MotionFileError(f"{p}: file not found") from None
    except IsADirectoryError:
        raise MotionFileError(f"{p}: is a directory, not a file") from None
    except UnicodeDecodeError as exc:
        raise MotionFileError(f"{p}: not a UTF-8 text file ({exc})") from None
    except OSError as exc:
        raise MotionFileError(f"{p}: cannot read the file: {exc.strerror or exc}") from None
    if not text.strip():
        raise MotionFileError(f"{p}: the file is empty")
    return p, text.splitlines()


def split_fields(line: str) -> list[str]:
    """A line's fields: tab-separated if it has a tab, else whitespace-separated."""
    line = line.strip()
    if "\t" in line:
        return [f.strip() for f in line.split("\t")]
    return line.split()


def check_unique_labels(p: Path, labels: list[str], line: int) -> None:
    """MotionFileError naming the file and line if a column label appears twice."""
    seen: set[str] = set()
    for label in labels:
        if label in seen:
            raise MotionFileError(f"{p}, line {line}: the column {label!r} appears twice")
        seen.add(label)


def infer_columns(table: TextTable) -> dict[str, np.ndarray]:
    """The table's columns: floats where every cell parses as a number, str arrays otherwise."""
    out: dict[str, np.ndarray] = {}
    for j, label in enumerate(table.labels):
        cells = [row[j] for row in table.rows]
        try:
            out[label] = np.array([float(c) for c in cells])
        except ValueError:
            out[label] = np.array(cells, dtype=str)
    return out
