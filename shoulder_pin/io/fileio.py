"""Files in and out: atomic writes, CSV tables and OpenSim Storage (.sto/.mot) text tables.

Every writer goes through :func:`atomic_writer`: the text goes to a temporary file in the target's
directory, which then replaces the target in one ``os.replace``. A failure part-way leaves the old
file (if any) untouched and no temporary file behind. An existing target is refused with
:class:`~shoulder_pin.errors.OutputExistsError` unless ``force`` is given.

Number format: floats are written with Python's ``repr`` (the shortest text that reads back to the
same double), so a CSV or Storage round trip is exact; integers and booleans are written as
integers, NaN as ``nan`` (``NaN`` in Storage files, which OpenSim's ``std::stod`` accepts).

The Storage header follows OpenSim's documentation ("Storage (.sto) Files", "Motion (.mot) Files")
and opensim-core's readers (``Storage::parseHeaders``, ``DelimFileAdapter::extendRead``): a name
line, then ``version=1``, ``nRows=``, ``nColumns=`` (time included), ``inDegrees=yes|no``, further
``key=value`` lines (OpenSim keeps them as table metadata), ``endheader``, one tab-separated line
of column labels starting with ``time``, then tab-separated rows.

Parsing errors raise :class:`~shoulder_pin.errors.MotionFileError` naming the file and the line (and
column) at fault.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json
import logging
import math
import os
import secrets
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from shoulder_pin.errors import MotionFileError, OutputError, OutputExistsError

logger = logging.getLogger(__name__)

STO_RESERVED_KEYS = frozenset(
    {"name", "version", "nRows", "nColumns", "inDegrees", "nr", "nc", "datarows", "datacolumns"}
    | {"range", "otherdata", "units", "endheader", "DataType", "OpenSimVersion", "header"}
)
"""Header keys that the Storage writer sets itself or that OpenSim's readers interpret."""


# --------------------------------------------------------------------------------------------
# Atomic writing
# --------------------------------------------------------------------------------------------


def _exists_error(path: Path) -> OutputExistsError:
    return OutputExistsError(f"{path}: the output file exists already; use --force to overwrite it")


def _os_error(path: Path, exc: OSError) -> OutputError:
    reason = exc.strerror or str(exc)
    where = f" ({exc.filename})" if exc.filename and os.fspath(exc.filename) != str(path) else ""
    return OutputError(f"{path}: cannot write the output file: {reason}{where}")


def _check_location(target: Path) -> None:
    """Refuse a target that is a directory, or below an existing file (mkdir would fail)."""
    if target.is_dir():
        raise OutputError(f"{target}: cannot write the output file: it is a directory")
    parent = target.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        raise OutputError(
            f"{target}: cannot write the output file: {parent} is a file, not a directory"
        )


def check_targets(paths: Iterable[str | os.PathLike[str]], *, force: bool = False) -> list[Path]:
    """Check, before anything is computed or written, that every output can be written.

    A command that writes several files calls this first with all of them, so that an existing
    file (without ``force``) or an unusable path is refused before the first file is written.

    Args:
        paths: every file the command will write.
        force: existing files may be overwritten.

    Returns:
        The paths, as :class:`~pathlib.Path`.

    Raises:
        OutputExistsError: some targets exist and ``force`` is false (all of them are named).
        OutputError: a target is a directory, or a parent is an existing non-directory.
    """
    targets = [Path(p) for p in paths]
    for target in targets:
        _check_location(target)
    existing = [t for t in targets if t.exists()]
    if existing and not force:
        if len(existing) == 1:
            raise OutputExistsError(
                f"{existing[0]}: the output file exists already; use --force to overwrite it"
                " (nothing was written)"
            )
        raise OutputExistsError(
            f"{len(existing)} output files exist already: {', '.join(map(str, existing))};"
            " use --force to overwrite them (nothing was written)"
        )
    return targets


@contextlib.contextmanager
def atomic_writer(
    path: str | os.PathLike[str], *, force: bool = False, mode: str = "w"
) -> Iterator[IO[Any]]:
    r"""Open a temporary file next to ``path``; on success it replaces ``path`` atomically.

    Parent directories are created. On any exception inside the ``with`` block the temporary file
    is removed, the exception propagates and the old file (if any) is intact. Without ``force`` the
    final step is a hard link, which fails if the target appeared meanwhile (no silent clobbering);
    where hard links are not supported it falls back to ``os.replace``.

    Args:
        path: the target file.
        force: overwrite an existing target.
        mode: ``"w"`` (text, UTF-8, ``\n`` line ends) or ``"wb"`` (bytes).

    Yields:
        The open temporary file.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is false.
        OutputError: the file cannot be written (the parent is a file, no permission, disk full):
            any ``OSError`` while creating, writing or renaming, with the path named.
        ValueError: ``mode`` is neither ``"w"`` nor ``"wb"``.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode = {mode!r}: must be 'w' or 'wb'")
    target = Path(path)
    if target.exists() and not force:
        raise _exists_error(target)
    _check_location(target)
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(6)}.tmp")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        # O_EXCL: never reuse a file; 0o666 lets the umask decide the permissions, as open() would.
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    except OSError as exc:
        raise _os_error(target, exc) from exc
    try:
        if mode == "w":
            f: IO[Any] = open(fd, "w", encoding="utf-8", newline="\n")
        else:
            f = open(fd, "wb")
        with f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        if force:
            os.replace(tmp, target)
        else:
            try:
                os.link(tmp, target)
            except FileExistsError:
                raise _exists_error(target) from None
            except OSError:  # no hard links here (some network or FAT file systems)
                if target.exists():
                    raise _exists_error(target) from None
                os.replace(tmp, target)
    except OutputError:
        raise
    except OSError as exc:  # disk full, permissions, ...: the path named, no traceback in the CLI
        raise _os_error(target, exc) from exc
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def atomic_write_text(path: str | os.PathLike[str], text: str, *, force: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_writer`).

    Returns:
        The path written.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is false.
    """
    with atomic_writer(path, force=force) as f:
        f.write(text)
    return Path(path)


# --------------------------------------------------------------------------------------------
# Cells and metadata
# --------------------------------------------------------------------------------------------


def _format_number(x: Any) -> str:
    if isinstance(x, bool | np.bool_):
        return str(int(x))
    if isinstance(x, int | np.integer):
        return str(int(x))
    v = float(x)
    if math.isnan(v):
        return "nan"
    return repr(v)


def _column_kind(name: str, values: np.ndarray) -> str:
    if values.ndim != 1:
        raise ValueError(f"column {name!r} has shape {values.shape}: columns must be 1-D")
    if values.dtype.kind in "biuf":
        return "number"
    if values.dtype.kind in "UO":
        return "text"
    raise ValueError(f"column {name!r}: dtype {values.dtype} is neither numeric nor text")


def _as_columns(columns: Mapping[str, Any]) -> dict[str, np.ndarray]:
    if not columns:
        raise ValueError("a table needs at least one column")
    out = {str(k): np.asarray(v) for k, v in columns.items()}
    lengths = {k: (v.shape[0] if v.ndim else -1) for k, v in out.items()}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"columns have different lengths: {lengths}")
    for name, values in out.items():
        _column_kind(name, values)
    return out


def jsonable(value: Any) -> Any:
    """Convert NumPy values, mappings, sequences and paths to plain JSON-ready Python."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return value


def encode_metadata_value(value: Any) -> str:
    """One-line text for a metadata value, decoded back by :func:`decode_metadata_value`.

    A string is written as-is unless it would read back as something else (it parses as JSON, or
    has a line break); everything else is written as JSON (numpy values become Python ones).
    """
    if isinstance(value, str):
        try:
            json.loads(value)
        except ValueError:
            if "\n" not in value and "\r" not in value and value == value.strip():
                return value
        return json.dumps(value)
    return json.dumps(jsonable(value), default=str, sort_keys=True)


def decode_metadata_value(text: str) -> Any:
    """Inverse of :func:`encode_metadata_value`: JSON where it parses, else the text itself."""
    try:
        return json.loads(text)
    except ValueError:
        return text


def _check_key(key: str, forbidden: str) -> str:
    key = str(key)
    if not key or key != key.strip() or any(c in key for c in forbidden + "\n\r"):
        raise ValueError(f"metadata key {key!r} is empty or contains one of {forbidden!r}")
    return key


# --------------------------------------------------------------------------------------------
# Parsed text tables
# --------------------------------------------------------------------------------------------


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


def _read_lines(path: str | os.PathLike[str]) -> tuple[Path, list[str]]:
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


def _split_fields(line: str) -> list[str]:
    line = line.strip()
    if "\t" in line:
        return [f.strip() for f in line.split("\t")]
    return line.split()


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
    p, lines = _read_lines(path)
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
    labels = _split_fields(lines[k])
    if labels[0].lower() != "time":
        raise MotionFileError(
            f"{p}, line {label_line}: the first column is {labels[0]!r}; OpenSim files start"
            " with a 'time' column"
        )
    labels[0] = "time"
    _check_unique(p, labels, label_line)
    rows, numbers = [], []
    for k2 in range(k + 1, len(lines)):
        if not lines[k2].strip():
            continue
        fields = _split_fields(lines[k2])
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


def _check_unique(p: Path, labels: list[str], line: int) -> None:
    seen: set[str] = set()
    for label in labels:
        if label in seen:
            raise MotionFileError(f"{p}, line {line}: the column {label!r} appears twice")
        seen.add(label)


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


def parse_csv_text(path: str | os.PathLike[str]) -> TextTable:
    """Read a CSV file into a :class:`TextTable`: leading ``# key: value`` lines, labels, rows.

    Blank lines are skipped. Quoted cells (RFC 4180, as written by :func:`write_table_csv`) are
    supported.

    Raises:
        MotionFileError: file not found or empty, no label row, repeated labels, or a row with the
            wrong number of fields; the message names the file and the line.
    """
    p, lines = _read_lines(path)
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
    _check_unique(p, labels, label_line)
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


def _infer_columns(table: TextTable) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for j, label in enumerate(table.labels):
        cells = [row[j] for row in table.rows]
        try:
            out[label] = np.array([float(c) for c in cells])
        except ValueError:
            out[label] = np.array(cells, dtype=str)
    return out


# --------------------------------------------------------------------------------------------
# CSV
# --------------------------------------------------------------------------------------------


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
    cols = _as_columns(columns)
    kinds = {name: _column_kind(name, v) for name, v in cols.items()}
    buf = io.StringIO()
    for key, value in (metadata or {}).items():
        buf.write(f"# {_check_key(key, ':')}: {encode_metadata_value(value)}\n")
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(list(cols))
    n = next(iter(cols.values())).shape[0]
    formatted = [
        [_format_number(x) for x in v] if kinds[name] == "number" else [str(x) for x in v]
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
    return _infer_columns(table), dict(table.header)


# --------------------------------------------------------------------------------------------
# OpenSim Storage
# --------------------------------------------------------------------------------------------


def write_sto(
    path: str | os.PathLike[str],
    columns: Mapping[str, np.ndarray],
    *,
    name: str,
    in_degrees: bool,
    metadata: Mapping[str, Any] | None = None,
    force: bool = False,
) -> Path:
    """Write columns as an OpenSim Storage file (``.sto``; the same layout serves ``.mot``).

    The time column is the one named ``time`` (or ``time_s``, written as ``time``) and comes
    first. OpenSim reads numbers only, so a text column ``X`` (e.g. ``status``) is written as a
    numeric column ``X_code``, with the codes 0, 1, ... given to its distinct values in sorted
    order, and the mapping in the header as ``X_codes=0:value0,1:value1``. Booleans are written
    as 0/1.

    Args:
        path: the file to write (parents are created).
        columns: name -> values, shape (n,); labels must not contain whitespace.
        name: the table name (first header line), e.g. ``"shoulder_pin results"``.
        in_degrees: whether angular columns are in degrees (``inDegrees=yes``) or radians.
        metadata: extra header lines ``key=value`` (encoded with :func:`encode_metadata_value`;
            keys that OpenSim interprets, :data:`STO_RESERVED_KEYS`, get the prefix ``meta_``).
        force: overwrite an existing file.

    Returns:
        The path written.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is false.
        ValueError: no time column, a label with whitespace, or malformed columns.
    """
    cols = _as_columns(columns)
    time_key = "time" if "time" in cols else "time_s" if "time_s" in cols else None
    if time_key is None:
        raise ValueError(f"write_sto needs a 'time' (or 'time_s') column; got {list(cols)}")
    if _column_kind(time_key, cols[time_key]) != "number":
        raise ValueError(f"the time column {time_key!r} must be numeric")
    out: dict[str, np.ndarray] = {"time": cols[time_key]}
    header: dict[str, str] = {}
    for label, values in cols.items():
        if label == time_key:
            continue
        if _column_kind(label, values) == "text":
            values = values.astype(str)
            levels = sorted(set(values.tolist()))
            codes = {v: i for i, v in enumerate(levels)}
            label = f"{label}_code"
            header[f"{label}s"] = ",".join(f"{i}:{v}" for v, i in codes.items())
            values = np.array([codes[v] for v in values], dtype=int)
        if label in out:
            raise ValueError(f"column {label!r} appears twice")
        out[label] = values
    for label in out:
        if not label or any(c.isspace() for c in label):
            raise ValueError(f"column label {label!r}: OpenSim labels must not contain whitespace")
    name = " ".join(str(name).replace("=", " ").split()) or "shoulder_pin"
    n = out["time"].shape[0]
    lines = [
        name,
        "version=1",
        f"nRows={n}",
        f"nColumns={len(out)}",
        f"inDegrees={'yes' if in_degrees else 'no'}",
    ]
    for key, value in header.items():
        lines.append(f"{key}={value}")
    for key, value in (metadata or {}).items():
        key = _check_key(key, "=")
        if key in STO_RESERVED_KEYS or any(c.isspace() for c in key):
            key = "meta_" + "_".join(key.split())
        lines.append(f"{key}={encode_metadata_value(value)}")
    lines.append("endheader")
    lines.append("\t".join(out))
    formatted = [[_format_number(x) for x in v] for v in out.values()]
    for i in range(n):
        lines.append("\t".join(col[i] if col[i] != "nan" else "NaN" for col in formatted))
    return atomic_write_text(path, "\n".join(lines) + "\n", force=force)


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
