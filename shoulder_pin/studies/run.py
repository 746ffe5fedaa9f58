"""Running a study: the design, the chunks on Dask (or in this process), the outputs.

The client computes the design (:mod:`shoulder_pin.studies.design`), cuts it into chunks of
``chunk_size`` samples and submits each unfinished chunk to Dask (a local cluster on this
machine's cores, or any running scheduler); as each chunk completes, the client writes it
atomically (:mod:`shoulder_pin.studies.store`). Dask reschedules the chunks of a lost worker; a
study interrupted altogether resumes from its finished chunks when run again. Then the tables,
``summary.json`` and ``report.md`` are written from the chunks (:mod:`shoulder_pin.studies.report`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import logging
import os
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from shoulder_pin.errors import ShoulderPinError, StudySpecError
from shoulder_pin.studies.design import unit_design
from shoulder_pin.studies.spec import StudySpec, load_spec, spec_from_dict
from shoulder_pin.studies.worker import Plan, rising_phase, run_chunk

logger = logging.getLogger(__name__)

Progress = Callable[[int, int], None]
"""``progress(samples_done, samples_total)``, called at the start and after each chunk."""


@dataclasses.dataclass(frozen=True)
class StudyResults:
    """What a study wrote, loaded.

    Attributes:
        out: the study's folder (None if it ran in a temporary one, now removed).
        samples: one row per model run (``sample`` index, inputs, metrics, ``error``), a
            ``pyarrow.Table`` (``.to_pandas()`` with the pandas extra).
        curves: one row per (sample, movement, elevation on the grid), a ``pyarrow.Table``.
        summary: the content of ``summary.json`` (quantiles; Sobol' indices for ``sobol``).
        computed_chunks: chunks computed by this call (the others were already finished).
    """

    out: Path | None
    samples: Any
    curves: Any
    summary: dict[str, Any]
    computed_chunks: int


def make_plan(spec: StudySpec) -> Plan:
    """Build the motions and elevation grids once, and the study's fingerprint."""
    from shoulder_pin.studies.store import fingerprint

    motions = tuple(m.motion() for m in spec.movements)
    grids = []
    digest = hashlib.sha256()
    for mov, motion in zip(spec.movements, motions, strict=True):
        for a in (motion.time_s, motion.q, motion.qd, motion.qdd):
            digest.update(np.ascontiguousarray(a).tobytes())
        e = rising_phase(motion.elevation_deg())
        step = spec.grid_step_deg
        grid = np.arange(np.ceil(e[0] / step) * step, e[-1] + 1e-9 * step, step)
        grids.append(grid if grid.size else e[-1:].copy())
        outside = [a for a in spec.angles_deg if not e[0] - 1e-9 <= a <= e[-1] + 1e-9]
        if outside:
            raise StudySpecError(
                f"{spec.source}: study.angles_deg: {outside[0]:g} deg is outside the rising"
                f" elevation of movement {mov.label!r} ({e[0]:.1f} to {e[-1]:.1f} deg)"
            )
    key = fingerprint(spec.describe(), dict(spec.params.raw), digest.hexdigest())
    return Plan(key=key, spec=spec, motions=motions, grids_deg=tuple(grids))


def study(
    spec: StudySpec | Mapping[str, Any] | str | os.PathLike[str],
    client: Any = None,
    *,
    out: str | os.PathLike[str] | None = None,
    samples: int | None = None,
    workers: int | None = None,
    progress: Progress | None = None,
    figures: bool = True,
) -> StudyResults:
    """Run a population or sensitivity study (see the README's studies section).

    Args:
        spec: a spec file (TOML), its parsed dict, or a :class:`StudySpec`.
        client: a ``distributed.Client`` (any cluster), or a scheduler's address
            (``tcp://HOST:PORT``) or scheduler file (``.json``) to connect to for the call; None
            starts a local cluster of ``workers`` processes on this machine (loopback only).
        out: the study's folder; rerunning into it resumes from its finished chunks. None: a
            temporary folder, removed after the tables are loaded.
        samples: overrides the spec's sample count.
        workers: worker processes of the local cluster (default: the machine's cores); 0 runs the
            chunks one after the other in this process, without Dask.
        progress: called as ``progress(done, total)`` in samples (model runs).
        figures: draw the report's figures (needs the plots extra; skipped without it).

    Returns:
        The tables and the summary; the files are in ``out``.

    Raises:
        StudySpecError: a bad spec (one line naming the key).
        OutputExistsError: ``out`` holds something else than this study.
        ShoulderPinError: the scheduler cannot be reached.
        MissingExtraError: the studies extra is not installed.
    """
    if isinstance(spec, Mapping):
        spec = spec_from_dict(spec)
    elif not isinstance(spec, StudySpec):
        spec = load_spec(spec)
    if samples is not None:
        spec = spec.with_samples(samples)
    if workers is not None and (isinstance(workers, bool) or workers < 0):
        raise StudySpecError(f"workers = {workers!r}: must be an integer >= 0")
    with contextlib.ExitStack() as stack:
        folder = (
            Path(out)
            if out is not None
            else Path(stack.enter_context(tempfile.TemporaryDirectory()))
        )
        result = _run(spec, folder, client, workers, progress, figures)
        if out is None:
            result = dataclasses.replace(result, out=None)
        return result


def _run(spec, out, client, workers, progress, figures) -> StudyResults:
    from shoulder_pin.studies import report, store

    plan = make_plan(spec)
    u = unit_design(spec)
    n = spec.n_runs
    chunks = [
        (i, s, min(s + spec.chunk_size, n)) for i, s in enumerate(range(0, n, spec.chunk_size))
    ]
    manifest = {
        "fingerprint": plan.key,
        "spec": spec.describe(),
        "parameters": spec.params.summary(),
        "source": spec.source,
    }
    store.open_study_dir(out, plan.key, manifest)
    done = store.finished_chunks(out, len(chunks))
    todo = [c for c in chunks if c[0] not in done]
    count = sum(e - s for i, s, e in chunks if i in done)
    if progress is not None:
        progress(count, n)
    logger.info("%s: %d of %d chunks to compute", spec.name, len(todo), len(chunks))

    def finished(index: int, start: int, result) -> None:
        nonlocal count
        store.write_chunk(out, index, store.chunk_table(plan, result))
        count += result.columns["sample"].size
        if progress is not None:
            progress(count, n)

    if todo and client is None and workers == 0:
        for i, s, e in todo:
            finished(i, s, run_chunk(plan, s, u[s:e]))
    elif todo:
        with _client(client, workers) as cl:
            _run_on_dask(cl, plan, u, todo, finished)
    table = store.read_chunks(out, len(chunks))
    samples_t, curves_t = store.split_tables(plan, table)
    store.write_table(out / "samples.parquet", samples_t)
    store.write_table(out / "curves.parquet", curves_t)
    summary = report.write_outputs(out, plan, u, samples_t, curves_t, figures=figures)
    return StudyResults(out, samples_t, curves_t, summary, len(todo))


@contextlib.contextmanager
def _client(client: Any, workers: int | None) -> Iterator[Any]:
    """The given client, or a local cluster of worker processes on 127.0.0.1 for the call."""
    from distributed import Client, LocalCluster

    if isinstance(client, str | os.PathLike):
        with connect(client) as cl:
            yield cl
        return
    if client is not None:
        yield client
        return

    n = workers or os.cpu_count() or 1
    with (
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        Client(cluster) as cl,
    ):
        yield cl


def connect(scheduler: str | os.PathLike[str], timeout_s: float = 30.0) -> Any:
    """A ``distributed.Client`` of a running scheduler: an address, or its scheduler file (.json).

    Raises:
        ShoulderPinError: it cannot be reached within ``timeout_s`` (names the address).
    """
    from distributed import Client

    where = Path(scheduler)
    try:
        if where.suffix == ".json" and where.is_file():  # dask scheduler --scheduler-file
            return Client(scheduler_file=str(where), timeout=timeout_s)
        return Client(str(scheduler), timeout=timeout_s)
    except (OSError, ValueError) as exc:
        raise ShoulderPinError(f"scheduler {scheduler}: cannot connect ({exc})") from None


def _run_on_dask(client: Any, plan: Plan, u: np.ndarray, todo, finished) -> None:
    from distributed import as_completed

    index = {}
    futures = []
    for i, s, e in todo:
        fut = client.submit(
            run_chunk, plan, s, u[s:e], key=f"shoulder-pin-study-{plan.key[:16]}-{i}", pure=False
        )
        index[fut.key] = (i, s)
        futures.append(fut)
    try:
        for fut in as_completed(futures):
            i, s = index[fut.key]
            finished(i, s, fut.result())
            fut.release()
    finally:
        client.cancel([f for f in futures if not f.done()])
