"""The JSON file beside every table: the table's full provenance, read back exactly.

``T.csv`` and ``T.sto`` each get ``T.csv.json`` / ``T.sto.json``: the metadata of the run (motion,
parameters, formulation, ...) in plain JSON, and the fixed codes of the text columns, so that the
table itself stays what its readers expect: a plain CSV that pandas, R and spreadsheets read with
no options, an OpenSim Storage whose header values OpenSim reads back unchanged.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from shoulder_pin.io.atomic import atomic_write_text
from shoulder_pin.io.cells import jsonable

SIDECAR_SUFFIX = ".json"


def sidecar_path(table: str | os.PathLike[str]) -> Path:
    """The metadata file of a table: its name plus ``.json`` (``a.csv`` -> ``a.csv.json``)."""
    p = Path(table)
    return p.with_name(p.name + SIDECAR_SUFFIX)


def sidecar_text(
    table: str | os.PathLike[str],
    metadata: Mapping[str, Any],
    codes: Mapping[str, Sequence[str]] | None = None,
) -> str:
    """The JSON text written beside ``table``.

    Args:
        table: the table's path (its file name is recorded).
        metadata: the provenance (JSON-ready after :func:`~shoulder_pin.io.cells.jsonable`).
        codes: for each text column X, its values in code order (``X_code`` = index).
    """
    doc = {
        "table": Path(table).name,
        "metadata": jsonable(dict(metadata)),
        "codes": {k: list(v) for k, v in (codes or {}).items()},
    }
    return json.dumps(doc, indent=2, sort_keys=False, default=str) + "\n"


def write_sidecar(
    table: str | os.PathLike[str],
    metadata: Mapping[str, Any],
    codes: Mapping[str, Sequence[str]] | None = None,
    *,
    force: bool = False,
) -> Path:
    """Write ``table``'s JSON metadata file atomically (see :func:`sidecar_text`)."""
    return atomic_write_text(sidecar_path(table), sidecar_text(table, metadata, codes), force=force)


def read_sidecar(table: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The JSON document beside ``table``, or None if there is none."""
    p = sidecar_path(table)
    if not p.is_file():
        return None
    return json.loads(p.read_text(encoding="utf-8"))


def with_sidecars(
    tables: Sequence[str | os.PathLike[str] | None], metadata: Mapping[str, Any] | None
) -> list[Path]:
    """The tables (None entries skipped) and, with metadata, their JSON files (all written)."""
    paths = [Path(t) for t in tables if t is not None]
    return paths + ([sidecar_path(t) for t in paths] if metadata is not None else [])


def write_sidecars(
    tables: Sequence[str | os.PathLike[str] | None],
    metadata: Mapping[str, Any] | None,
    codes: Mapping[str, Sequence[str]] | None = None,
    *,
    force: bool = False,
) -> list[Path]:
    """Write the JSON file beside each table (None entries skipped; nothing without metadata)."""
    if metadata is None:
        return []
    return [write_sidecar(t, metadata, codes, force=force) for t in tables if t is not None]
