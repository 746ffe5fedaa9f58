"""Cells and metadata of the text tables: number format, column checks, JSON-ready values.

Number format: floats are written with Python's ``repr`` (the shortest text that reads back to the
same double), so a CSV or Storage round trip is exact; integers and booleans are written as
integers, NaN as ``nan`` (the Storage writer turns it into ``NaN``, which OpenSim's ``std::stod``
accepts).

Metadata values are one line of text each: strings as-is where unambiguous, everything else JSON
(:func:`encode_metadata_value`, :func:`decode_metadata_value`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from typing import Any

import numpy as np


def format_column(values: np.ndarray) -> list[str]:
    """The cells of a numeric column (shortest exact text, see the module docstring).

    Args:
        values: a 1-D numeric (or boolean) array, shape (n,).

    Returns:
        n strings: booleans and integers as integers, floats as ``repr`` (``nan``, ``inf``).
    """
    if values.dtype.kind == "b":
        return ["1" if x else "0" for x in values.tolist()]
    if values.dtype.kind in "iu":
        return list(map(str, values.tolist()))
    return list(map(repr, values.astype(float).tolist()))


def column_kind(name: str, values: np.ndarray) -> str:
    """``"number"`` or ``"text"`` for a 1-D column (ValueError otherwise, naming the column)."""
    if values.ndim != 1:
        raise ValueError(f"column {name!r} has shape {values.shape}: columns must be 1-D")
    if values.dtype.kind in "biuf":
        return "number"
    if values.dtype.kind in "UO":
        return "text"
    raise ValueError(f"column {name!r}: dtype {values.dtype} is neither numeric nor text")


def as_columns(columns: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The columns as 1-D arrays of one common length (ValueError naming the fault otherwise)."""
    if not columns:
        raise ValueError("a table needs at least one column")
    out = {str(k): np.asarray(v) for k, v in columns.items()}
    lengths = {k: (v.shape[0] if v.ndim else -1) for k, v in out.items()}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"columns have different lengths: {lengths}")
    for name, values in out.items():
        column_kind(name, values)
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


def check_metadata_key(key: str, forbidden: str) -> str:
    """The key as text; ValueError if empty, padded, or containing ``forbidden`` or a line break."""
    key = str(key)
    if not key or key != key.strip() or any(c in key for c in forbidden + "\n\r"):
        raise ValueError(f"metadata key {key!r} is empty or contains one of {forbidden!r}")
    return key
