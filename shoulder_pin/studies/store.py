"""The study's folder: its manifest, one Parquet file per finished chunk, the assembled tables.

```
DIR/study.json               the spec, the base parameters and the study's fingerprint
DIR/chunks/chunk-000012.parquet   samples 12 * chunk_size ..., written atomically when done
DIR/samples.parquet          one row per sample: sample, inputs, metrics, error
DIR/curves.parquet           one row per (sample, movement, grid elevation)
```

A chunk file exists only once complete (written to a temporary name, then renamed), so after an
interruption the chunks present are exactly the finished ones; a rerun with the same fingerprint
computes only the others. A folder holding another study (another fingerprint) is refused.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from shoulder_pin import __version__
from shoulder_pin.errors import OutputError, OutputExistsError
from shoulder_pin.io.atomic import atomic_write_text, atomic_writer
from shoulder_pin.io.cells import jsonable
from shoulder_pin.studies.worker import ChunkResult, Plan, metric_names

MANIFEST = "study.json"
CHUNKS = "chunks"
_INT_METRICS = ("/n_infeasible", "/n_failed")


def fingerprint(describe: dict[str, Any], params_raw: dict[str, Any], motions_digest: str) -> str:
    """SHA-256 of everything the results depend on (spec, parameters, motions, version)."""
    payload = json.dumps(
        jsonable(
            {
                "spec": describe,
                "params": params_raw,
                "motions": motions_digest,
                "version": __version__,
            }
        ),
        sort_keys=True,
    )
    return hashlib.sha256(payload.encode()).hexdigest()


def chunk_path(out: Path, index: int) -> Path:
    """The file of chunk ``index``."""
    return out / CHUNKS / f"chunk-{index:06d}.parquet"


def open_study_dir(out: Path, key: str, manifest: dict[str, Any]) -> None:
    """Create the study folder, or check that it holds this very study.

    Raises:
        OutputExistsError: ``out`` holds other files, or another study's manifest.
    """
    path = out / MANIFEST
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8")).get("fingerprint")
        except (OSError, ValueError) as exc:
            raise OutputError(f"{path}: unreadable study manifest ({exc})") from None
        if old != key:
            raise OutputExistsError(
                f"{out}: holds another study (its spec, parameters, motions or version differ);"
                " choose another --out, or remove that folder to start again"
            )
        return
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise OutputExistsError(f"{out}: exists and is not an empty folder or a study's folder")
    atomic_write_text(path, json.dumps(jsonable(manifest), indent=2, sort_keys=True) + "\n")


def finished_chunks(out: Path, n_chunks: int) -> set[int]:
    """Indices of the chunks whose file exists."""
    return {i for i in range(n_chunks) if chunk_path(out, i).exists()}


def chunk_table(plan: Plan, result: ChunkResult) -> pa.Table:
    """A chunk's rows as a table: scalars (null where a sample is invalid), curves as lists."""
    bad = np.array([e is not None for e in result.errors])
    scalars, curves = metric_names(plan)
    arrays: dict[str, pa.Array] = {}
    for name, values in result.columns.items():
        if name in scalars:
            if name.endswith(_INT_METRICS):
                values = values.astype(np.int64)
            arrays[name] = pa.array(values, mask=bad)
        else:
            arrays[name] = pa.array(values)
    for name in curves:
        values = result.curves[name]
        flat = pa.array(values.ravel(), mask=np.repeat(bad, values.shape[1]))
        arrays[name] = pa.FixedSizeListArray.from_arrays(flat, values.shape[1])
    arrays["error"] = pa.array(result.errors, type=pa.string())
    return pa.table(arrays)


def write_chunk(out: Path, index: int, table: pa.Table) -> None:
    """Write one chunk atomically (it appears complete or not at all)."""
    with atomic_writer(chunk_path(out, index), force=True, mode="wb") as fh:
        pq.write_table(table, fh)


def read_chunks(out: Path, n_chunks: int) -> pa.Table:
    """All chunks, in sample order, as one table."""
    return pa.concat_tables([pq.read_table(chunk_path(out, i)) for i in range(n_chunks)])


def split_tables(plan: Plan, table: pa.Table) -> tuple[pa.Table, pa.Table]:
    """The samples table (scalar columns) and the long curves table.

    Returns:
        ``samples``: sample, inputs, metrics, error. ``curves``: sample, movement, elevation_deg,
        R_bw_pct, F_<muscle>_N, unsolved (one row per sample, movement and grid elevation).
    """
    _, curves = metric_names(plan)
    samples = table.drop_columns(curves)
    parts = []
    sample = table.column("sample").to_numpy()
    for mov, grid in zip(plan.spec.movements, plan.grids_deg, strict=True):
        p = f"{mov.label}/curve_"
        g = grid.size
        cols: dict[str, Any] = {
            "sample": np.repeat(sample, g),
            "movement": pa.array([mov.label] * (sample.size * g), type=pa.string()),
            "elevation_deg": np.tile(grid, sample.size),
        }
        for name in curves:
            if name.startswith(p):
                cols[name[len(p) :]] = table.column(name).combine_chunks().flatten()
        parts.append(pa.table(cols))
    return samples, pa.concat_tables(parts)


def write_table(path: Path, table: pa.Table) -> None:
    """Write a final table atomically (a rerun of the same study writes the same bytes)."""
    with atomic_writer(path, force=True, mode="wb") as fh:
        pq.write_table(table, fh)
