"""OpenSim Storage (``.sto``/``.mot``) text tables: read and write.

The Storage header follows OpenSim's documentation ("Storage (.sto) Files", "Motion (.mot) Files")
and opensim-core's readers (``Storage::parseHeaders``, ``DelimFileAdapter::extendRead``): a name
line, then ``version=1``, ``nRows=``, ``nColumns=`` (time included), ``inDegrees=yes|no``, further
``key=value`` lines (OpenSim keeps them as table metadata), ``endheader``, one tab-separated line
of column labels starting with ``time``, then tab-separated rows. NaN is written as ``NaN``.

Parsing errors raise :class:`~shoulder_pin.errors.MotionFileError` naming the file and the line (and
column) at fault.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

from shoulder_pin.errors import MotionFileError
from shoulder_pin.io.atomic import atomic_writer, check_targets
from shoulder_pin.io.cells import (
    as_columns,
    check_metadata_key,
    column_kind,
    encode_metadata_value,
    format_column,
)
from shoulder_pin.io.sidecar import sidecar_path, write_sidecar
from shoulder_pin.io.text_table import TextTable, check_unique_labels, read_lines, split_fields

STO_RESERVED_KEYS = frozenset(
    {"name", "version", "nRows", "nColumns", "inDegrees", "nr", "nc", "datarows", "datacolumns"}
    | {"range", "otherdata", "units", "endheader", "DataType", "OpenSimVersion", "header"}
)
"""Header keys that the Storage writer sets itself or that OpenSim's readers interpret."""


_SIMM_SPACE_KEYS = ("name", "datacolumns", "datarows", "range", "otherdata")


def parse_sto_text(path: str | os.PathLike[str]) -> TextTable:
    """Read an OpenSim ``.sto``/``.mot`` file into a :class:`TextTable` (cells still strings).

    The header runs to the line ``endheader``. Header lines ``key=value`` are collected; SIMM-style
    ``name X``, ``datacolumns N``, ``datarows N``, ``range a b`` too; a first line without ``=`` is
    the name; other lines (blank lines excluded) are kept under ``comments``. After ``endheader``
    (and blank lines) comes the line of labels, the first being ``time``; then one row per line,
    tab- or whitespace-separated. ``nRows``/``nColumns`` (or ``datarows``/``datacolumns``), when
    given, must match the data.

    Raises:
        MotionFileError: file not found or empty, no ``endheader``, no labels, first label not
            ``time``, repeated labels, a row with the wrong number of fields, or counts that
            disagree with the header; the message names the file and the line.
    """
    p, lines = read_lines(path)
    header: dict[str, Any] = {}
    comments: list[str] = []
    end = None
    for k, raw in enumerate(lines):
        line = raw.strip()
        if line.lower() == "endheader":
            end = k
            break
        if not line:
            continue
        if "=" in line:
            key, _, value = line.partition("=")
            header[key.strip()] = value.strip()
        elif line.split(maxsplit=1)[0] in _SIMM_SPACE_KEYS and " " in line:
            key, _, value = line.partition(" ")
            header[key] = value.strip()
        elif k == 0:
            header["name"] = line
        else:
            comments.append(line)
    if end is None:
        raise MotionFileError(
            f"{p}: no 'endheader' line: the header never ends (read {len(lines)} lines);"
            " an OpenSim .mot/.sto header must end with a line 'endheader'"
        )
    if comments:
        header["comments"] = "\n".join(comments)
    k = end + 1
    while k < len(lines) and not lines[k].strip():
        k += 1
    if k >= len(lines):
        raise MotionFileError(f"{p}, line {end + 1}: no column labels after 'endheader'")
    label_line = k + 1
    labels = split_fields(lines[k])
    if labels[0].lower() != "time":
        raise MotionFileError(
            f"{p}, line {label_line}: the first column is {labels[0]!r}; OpenSim files start"
            " with a 'time' column"
        )
    labels[0] = "time"
    check_unique_labels(p, labels, label_line)
    rows, numbers = [], []
    for k2 in range(k + 1, len(lines)):
        if not lines[k2].strip():
            continue
        fields = split_fields(lines[k2])
        if len(fields) != len(labels):
            raise MotionFileError(
                f"{p}, line {k2 + 1}: {len(fields)} fields, expected {len(labels)} (the columns"
                f" of line {label_line}: {', '.join(labels)})"
            )
        rows.append(fields)
        numbers.append(k2 + 1)
    if not rows:
        raise MotionFileError(f"{p}: no data rows after the column labels (line {label_line})")
    for key in ("nRows", "datarows"):
        _check_count(p, header, key, len(rows), "data rows")
    for key in ("nColumns", "datacolumns"):
        _check_count(p, header, key, len(labels), "columns (time included)")
    return TextTable(p, labels, rows, np.array(numbers), header, label_line)


def _check_count(p: Path, header: Mapping[str, Any], key: str, actual: int, what: str) -> None:
    if key not in header:
        return
    try:
        declared = int(str(header[key]).split()[0])
    except (ValueError, IndexError):
        raise MotionFileError(f"{p}: header {key}={header[key]!r} is not an integer") from None
    if declared != actual:
        raise MotionFileError(
            f"{p}: the header says {key}={declared} but the file has {actual} {what}"
            " (truncated file, or a header to correct)"
        )


HEADER_VALUE_MAX_CHARS = 1000
"""Longest metadata value written into a Storage header (longer ones stay in the JSON file)."""


def header_safe(text: str) -> bool:
    """Whether OpenSim reads ``key=text`` back with ``text`` unchanged (no ``=``, one line)."""
    return (
        "=" not in text
        and "\n" not in text
        and "\r" not in text
        and text == text.strip()
        and len(text) <= HEADER_VALUE_MAX_CHARS
        and text.lower() != "endheader"
    )


def write_sto(
    path: str | os.PathLike[str],
    columns: Mapping[str, np.ndarray],
    *,
    name: str,
    in_degrees: bool,
    metadata: Mapping[str, Any] | None = None,
    levels: Mapping[str, Sequence[str]] | None = None,
    force: bool = False,
) -> Path:
    """Write columns as an OpenSim Storage file (``.sto``; the same layout serves ``.mot``).

    The time column is the one named ``time`` (or ``time_s``, written as ``time``) and comes
    first. OpenSim reads numbers only, so a text column ``X`` (e.g. ``status``) is written as a
    numeric column ``X_code``, with the codes 0, 1, ... given to the values of ``levels[X]`` (fixed
    codes, the same in every file; default: the column's distinct values in sorted order), and the
    mapping in the header as ``X_codes=0:value0,1:value1``. Booleans are written as 0/1.

    With ``metadata``, the full metadata go to the JSON file beside the table (``<path>.json``,
    :mod:`shoulder_pin.io.sidecar`), and the header gets those values whose text OpenSim reads
    back unchanged (one line, no ``=``), and ``metadata_file=<name>.json``.

    Args:
        path: the file to write (parents are created).
        columns: name -> values, shape (n,); labels must not contain whitespace.
        name: the table name (first header line), e.g. ``"shoulder_pin results"``.
        in_degrees: whether angular columns are in degrees (``inDegrees=yes``) or radians.
        metadata: the provenance: all of it in ``<path>.json``; in the header as ``key=value``
            lines those that OpenSim keeps intact (encoded with :func:`encode_metadata_value`;
            keys that OpenSim interprets, :data:`STO_RESERVED_KEYS`, get the prefix ``meta_``).
        levels: fixed codes of text columns (column -> its values in code order).
        force: overwrite existing files.

    Returns:
        The path written.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is false.
        ValueError: no time column, a label with whitespace, or malformed columns.
    """
    cols = as_columns(columns)
    n = next(iter(cols.values())).shape[0]
    found = {
        k: sorted(set(v.astype(str).tolist())) for k, v in cols.items() if v.dtype.kind in "UO"
    }
    levels = {k: list((levels or {}).get(k, v)) for k, v in found.items()}
    _sto_columns(cols, levels)  # malformed columns are refused before the file is opened
    if metadata is not None:
        check_targets([path, sidecar_path(path)], force=force)
    with atomic_writer(path, force=force) as fh:
        stream = StoTableStream(
            fh,
            name=name,
            in_degrees=in_degrees,
            n_rows=n,
            metadata=metadata,
            levels=levels,
            sidecar_name=sidecar_path(path).name,
        )
        stream.write(cols)
    if metadata is not None:
        write_sidecar(path, metadata, levels, force=force)
    return Path(path)


def _sto_columns(
    cols: Mapping[str, np.ndarray], levels: Mapping[str, Sequence[str]]
) -> dict[str, np.ndarray]:
    """The columns as written: ``time`` first, text columns ``X`` as codes ``X_code``."""
    time_key = "time" if "time" in cols else "time_s" if "time_s" in cols else None
    if time_key is None:
        raise ValueError(f"write_sto needs a 'time' (or 'time_s') column; got {list(cols)}")
    if column_kind(time_key, cols[time_key]) != "number":
        raise ValueError(f"the time column {time_key!r} must be numeric")
    out: dict[str, np.ndarray] = {"time": cols[time_key]}
    for label, values in cols.items():
        if label == time_key:
            continue
        if column_kind(label, values) == "text":
            codes = {v: i for i, v in enumerate(levels.get(label, ()))}
            values = values.astype(str)
            unknown = sorted(set(values.tolist()) - set(codes))
            if unknown:
                raise ValueError(f"column {label!r}: values {unknown} have no code")
            label = f"{label}_code"
            values = np.array([codes[v] for v in values], dtype=int)
        if label in out:
            raise ValueError(f"column {label!r} appears twice")
        out[label] = values
    for label in out:
        if not label or any(c.isspace() for c in label):
            raise ValueError(f"column label {label!r}: OpenSim labels must not contain whitespace")
    return out


class StoTableStream:
    """An OpenSim Storage table written chunk by chunk into an open text file.

    The header needs the row count and the codes of the text columns before the first row, so
    they are given up front (see :func:`write_sto` for the layout); the first :meth:`write` writes
    the header and the labels.

    Args:
        fh: the open text file (e.g. from :func:`~shoulder_pin.io.atomic.atomic_writer`).
        name: the table name (first header line).
        in_degrees: whether angular columns are in degrees.
        n_rows: the number of rows that will be written (``nRows``).
        metadata: extra header lines (see :func:`write_sto`).
        levels: for each text column, its possible values: code i is ``levels[X][i]``.
        sidecar_name: the name of the JSON file beside the table, named in the header as
            ``metadata_file`` (when there are metadata).
    """

    def __init__(
        self,
        fh: IO[str],
        *,
        name: str,
        in_degrees: bool,
        n_rows: int,
        metadata: Mapping[str, Any] | None = None,
        levels: Mapping[str, Sequence[str]] | None = None,
        sidecar_name: str | None = None,
    ) -> None:
        self._sidecar_name = sidecar_name
        self._fh = fh
        self._name = " ".join(str(name).replace("=", " ").split()) or "shoulder_pin"
        self._in_degrees = in_degrees
        self._n_rows = n_rows
        self._metadata = dict(metadata or {})
        self._levels = {k: list(v) for k, v in (levels or {}).items()}
        self.labels: list[str] | None = None
        self.n_rows = 0

    def _header(self, out: Mapping[str, np.ndarray]) -> list[str]:
        lines = [
            self._name,
            "version=1",
            f"nRows={self._n_rows}",
            f"nColumns={len(out)}",
            f"inDegrees={'yes' if self._in_degrees else 'no'}",
        ]
        for label, values in self._levels.items():
            if f"{label}_code" in out:
                lines.append(f"{label}_codes=" + ",".join(f"{i}:{v}" for i, v in enumerate(values)))
        for key, value in self._metadata.items():
            key = check_metadata_key(key, "=")
            if key in STO_RESERVED_KEYS or any(c.isspace() for c in key):
                key = "meta_" + "_".join(key.split())
            text = encode_metadata_value(value)
            if header_safe(text):  # else only in the JSON file (OpenSim would split it)
                lines.append(f"{key}={text}")
        if self._metadata and self._sidecar_name:
            lines.append(f"metadata_file={self._sidecar_name}")
        return [*lines, "endheader", "\t".join(out)]

    def write(self, columns: Mapping[str, np.ndarray]) -> None:
        """Append the rows of ``columns`` (the same columns at every chunk).

        Raises:
            ValueError: malformed columns, a text value without a code, more rows than
                ``n_rows``, or columns that differ from the first chunk's.
        """
        out = _sto_columns(as_columns(columns), self._levels)
        n = next(iter(out.values())).shape[0]
        if self.n_rows + n > self._n_rows:
            raise ValueError(f"{self.n_rows + n} rows written; the header says {self._n_rows}")
        lines = []
        if self.labels is None:
            self.labels = list(out)
            lines = self._header(out)
        elif list(out) != self.labels:
            raise ValueError(f"chunk columns {list(out)} differ from the first chunk's")
        formatted = [format_column(v) for v in out.values()]
        rows = zip(*formatted, strict=True)
        lines += ["\t".join(c if c != "nan" else "NaN" for c in row) for row in rows]
        self._fh.write("\n".join(lines) + "\n")
        self.n_rows += n


def read_sto_table(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read an OpenSim ``.sto``/``.mot`` file (e.g. one written by :func:`write_sto`).

    Returns:
        columns: label -> float values, shape (n,), ``time`` first.
        header: the header's ``key=value`` pairs as strings (``name``, ``version``, ``nRows``,
            ``nColumns``, ``inDegrees``, the ``X_codes`` mappings, metadata; free lines under
            ``comments``).

    Raises:
        MotionFileError: see :func:`parse_sto_text`, and any cell that is not a number (file,
            line, column).
    """
    table = parse_sto_text(path)
    return {label: table.numeric_column(label) for label in table.labels}, dict(table.header)


def decode_codes(mapping: str) -> dict[int, str]:
    """Parse an ``X_codes`` header value written by :func:`write_sto`: ``"0:a,1:b"`` -> {0: "a"}."""
    out: dict[int, str] = {}
    for item in mapping.split(","):
        code, _, value = item.partition(":")
        out[int(code)] = value
    return out
