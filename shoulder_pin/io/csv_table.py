"""CSV tables: optional leading ``# key: value`` metadata lines, a header row, then rows.

Numbers round-trip exactly (see :mod:`shoulder_pin.io.cells`); text cells are quoted only where CSV
needs it (RFC 4180); writing is atomic (:mod:`shoulder_pin.io.atomic`).
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin.errors import MotionFileError
from shoulder_pin.io.atomic import atomic_write_text
from shoulder_pin.io.cells import (
    as_columns,
    check_metadata_key,
    column_kind,
    decode_metadata_value,
    encode_metadata_value,
    format_number,
)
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


def write_table_csv(
    path: str | os.PathLike[str],
    columns: Mapping[str, np.ndarray],
    *,
    metadata: Mapping[str, Any] | None = None,
    force: bool = False,
) -> Path:
    """Write columns as a CSV file, with optional leading ``# key: value`` metadata lines.

    Numeric columns are written with ``repr`` (shortest exact text, see the module docstring), so
    :func:`read_table_csv` gives back the same floats; text columns (e.g. a ``status`` column of
    str) are written as-is, quoted only where CSV needs it.

    Args:
        path: the file to write (parents are created).
        columns: name -> values, each shape (n,), numeric or str; written in mapping order.
        metadata: written as ``# key: value`` lines before the header row; values are encoded with
            :func:`encode_metadata_value` and decoded back by :func:`read_table_csv`.
        force: overwrite an existing file.

    Returns:
        The path written.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is false.
        ValueError: columns of different lengths, not 1-D, or of an unsupported dtype.
    """
    cols = as_columns(columns)
    kinds = {name: column_kind(name, v) for name, v in cols.items()}
    buf = io.StringIO()
    for key, value in (metadata or {}).items():
        buf.write(f"# {check_metadata_key(key, ':')}: {encode_metadata_value(value)}\n")
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(list(cols))
    n = next(iter(cols.values())).shape[0]
    formatted = [
        [format_number(x) for x in v] if kinds[name] == "number" else [str(x) for x in v]
        for name, v in cols.items()
    ]
    for i in range(n):
        writer.writerow([col[i] for col in formatted])
    return atomic_write_text(path, buf.getvalue(), force=force)


def read_table_csv(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a CSV written by :func:`write_table_csv` (or any CSV with a header row).

    Returns:
        columns: name -> values, shape (n,): float arrays where every cell parses as a number,
            str arrays otherwise.
        metadata: the decoded ``# key: value`` lines.

    Raises:
        MotionFileError: see :func:`parse_csv_text`.
    """
    table = parse_csv_text(path)
    return infer_columns(table), dict(table.header)
