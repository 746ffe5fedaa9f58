"""CSV tables: a header row, then rows; the metadata in the JSON file beside them.

Numbers round-trip exactly (see :mod:`shoulder_pin.io.cells`); text cells are quoted only where CSV
needs it (RFC 4180); writing is atomic (:mod:`shoulder_pin.io.atomic`).
"""

from __future__ import annotations

import csv
import io
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from shoulder_pin.errors import MotionFileError
from shoulder_pin.io.atomic import atomic_writer, check_targets
from shoulder_pin.io.cells import (
    as_columns,
    column_kind,
    decode_metadata_value,
    format_column,
)
from shoulder_pin.io.sidecar import read_sidecar, sidecar_path, write_sidecar
from shoulder_pin.io.text_table import (
    TextTable,
    check_unique_labels,
    infer_columns,
    read_lines,
)


def parse_csv_text(path: str | os.PathLike[str]) -> TextTable:
    """Read a CSV file into a :class:`TextTable`: leading ``# key: value`` lines, labels, rows.

    Blank lines are skipped. Quoted cells (RFC 4180, as written by :func:`write_table_csv`) are
    supported.

    Raises:
        MotionFileError: file not found or empty, no label row, repeated labels, or a row with the
            wrong number of fields; the message names the file and the line.
    """
    p, lines = read_lines(path)
    meta: dict[str, Any] = {}
    k = 0
    while k < len(lines) and (lines[k].startswith("#") or not lines[k].strip()):
        body = lines[k][1:].strip()
        if body:
            key, sep, value = body.partition(":")
            if sep:
                meta[key.strip()] = decode_metadata_value(value.strip())
        k += 1
    if k >= len(lines):
        raise MotionFileError(f"{p}: no header row of column names")
    label_line = k + 1
    labels = [c.strip() for c in next(csv.reader([lines[k]]))]
    check_unique_labels(p, labels, label_line)
    rows, numbers = [], []
    # Feed the rest through one reader so that quoted cells are handled; track the line numbers.
    reader = csv.reader(io.StringIO("\n".join(lines[k + 1 :]) + "\n"))
    for fields in reader:
        line_no = label_line + reader.line_num
        if not fields or all(not f.strip() for f in fields):
            continue
        if len(fields) != len(labels):
            raise MotionFileError(
                f"{p}, line {line_no}: {len(fields)} fields, expected {len(labels)} (the columns"
                f" of line {label_line}: {', '.join(labels)})"
            )
        rows.append(fields)
        numbers.append(line_no)
    if not rows:
        raise MotionFileError(f"{p}: no data rows after the header row (line {label_line})")
    return TextTable(p, labels, rows, np.array(numbers), meta, label_line)


_NEEDS_QUOTES = re.compile(r'[,"\r\n]|^\s|\s$|^$')
"""A text cell that csv.writer would quote (separator, quote, line break, padding, empty)."""


class CsvTableStream:
    """A plain CSV table written chunk by chunk into an open text file (memory bounded by chunk).

    The first :meth:`write` writes the header row; every chunk must have the same columns, in the
    same order. :func:`write_table_csv` is one chunk. Metadata go to the JSON file beside the
    table (:func:`~shoulder_pin.io.sidecar.write_sidecar`), never into it.

    Args:
        fh: the open text file (e.g. from :func:`~shoulder_pin.io.atomic.atomic_writer`).
    """

    def __init__(self, fh: IO[str]) -> None:
        self._fh = fh
        self._writer = csv.writer(fh, lineterminator="\n")
        self.labels: list[str] | None = None
        self.n_rows = 0

    def write(self, columns: Mapping[str, np.ndarray]) -> None:
        """Append the rows of ``columns`` (name -> values, shape (n,), numeric or str).

        Raises:
            ValueError: columns of different lengths, not 1-D, of an unsupported dtype, or not
                the columns of the first chunk.
        """
        cols = as_columns(columns)
        kinds = {name: column_kind(name, v) for name, v in cols.items()}
        if self.labels is None:
            self.labels = list(cols)
            self._writer.writerow(self.labels)
        elif list(cols) != self.labels:
            raise ValueError(f"chunk columns {list(cols)} differ from the first chunk's")
        formatted = [
            format_column(v) if kinds[name] == "number" else [str(x) for x in v.tolist()]
            for name, v in cols.items()
        ]
        text = [c for name, c in zip(cols, formatted, strict=True) if kinds[name] == "text"]
        if any(_NEEDS_QUOTES.search(cell) for column in text for cell in column):
            self._writer.writerows(zip(*formatted, strict=True))
        else:  # the same text as csv.writer, without its per-cell work (numbers need no quotes)
            self._fh.writelines(f"{','.join(row)}\n" for row in zip(*formatted, strict=True))
        self.n_rows += next(iter(cols.values())).shape[0]


def write_table_csv(
    path: str | os.PathLike[str],
    columns: Mapping[str, np.ndarray],
    *,
    metadata: Mapping[str, Any] | None = None,
    codes: Mapping[str, Any] | None = None,
    force: bool = False,
) -> Path:
    """Write columns as a plain CSV file, and its metadata in the JSON file beside it.

    The CSV is one header row and the rows, nothing else: ``pandas.read_csv``, R's ``read.csv``
    and spreadsheets read it with no options. The metadata (and the codes of text columns) go to
    ``<path>.json`` (:mod:`shoulder_pin.io.sidecar`).

    Numeric columns are written with ``repr`` (shortest exact text, see the module docstring), so
    :func:`read_table_csv` gives back the same floats; text columns (e.g. a ``status`` column of
    str) are written as-is, quoted only where CSV needs it.

    Args:
        path: the file to write (parents are created).
        columns: name -> values, each shape (n,), numeric or str; written in mapping order.
        metadata: written to ``<path>.json`` (none written if None); :func:`read_table_csv`
            reads it back.
        codes: for each text column, its possible values (recorded in the JSON file).
        force: overwrite existing files.

    Returns:
        The path written.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is false.
        ValueError: columns of different lengths, not 1-D, or of an unsupported dtype.
    """
    cols = as_columns(columns)
    if metadata is not None:
        check_targets([path, sidecar_path(path)], force=force)
    with atomic_writer(path, force=force) as fh:
        CsvTableStream(fh).write(cols)
    if metadata is not None:
        write_sidecar(path, metadata, codes, force=force)
    return Path(path)


def read_table_csv(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a CSV written by :func:`write_table_csv` (or any CSV with a header row).

    Returns:
        columns: name -> values, shape (n,): float arrays where every cell parses as a number,
            str arrays otherwise.
        metadata: the metadata of the JSON file beside it (:mod:`shoulder_pin.io.sidecar`), or
            of leading ``# key: value`` lines (older files).

    Raises:
        MotionFileError: see :func:`parse_csv_text`.
    """
    table = parse_csv_text(path)
    meta = dict(table.header)
    doc = read_sidecar(path)
    if doc is not None:
        meta.update(doc.get("metadata", {}))
    return infer_columns(table), meta
