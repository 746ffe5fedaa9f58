"""Population and sensitivity studies on Dask (the ``studies`` extra: Dask, pyarrow, SALib).

:func:`study` runs a spec (see :mod:`shoulder_pin.studies.spec`) on a local cluster or any Dask
scheduler, in resumable chunks, and writes Parquet tables, ``summary.json`` and ``report.md``.
This package is the only importer of Dask, distributed, pyarrow and SALib; importing it needs
none of them (they are imported when a study runs).
"""

from __future__ import annotations

import importlib.util
from typing import Any

from shoulder_pin.errors import MissingExtraError
from shoulder_pin.studies.spec import (
    DESIGNS,
    MovementSpec,
    StudySpec,
    example_spec_text,
    load_spec,
    spec_from_dict,
)
from shoulder_pin.studies.variables import Variable

EXTRA_MODULES: tuple[str, ...] = ("dask", "distributed", "pyarrow", "SALib")
"""What the ``studies`` extra installs (the import names)."""


def check_extra() -> None:
    """Raise :class:`MissingExtraError` naming the ``studies`` extra if a part of it is missing."""
    missing = [m for m in EXTRA_MODULES if importlib.util.find_spec(m) is None]
    if missing:
        raise MissingExtraError(
            f"studies need the studies extra (missing: {', '.join(missing)}):"
            " pip install 'shoulder-pin[studies]'"
        )


def study(spec: Any, client: Any = None, **kwargs: Any) -> Any:
    """Run a study: see :func:`shoulder_pin.studies.run.study` for the arguments.

    Returns:
        :class:`shoulder_pin.studies.run.StudyResults`.
    """
    check_extra()
    from shoulder_pin.studies.run import study as _study

    return _study(spec, client, **kwargs)


__all__ = [
    "DESIGNS",
    "EXTRA_MODULES",
    "MovementSpec",
    "StudySpec",
    "Variable",
    "check_extra",
    "example_spec_text",
    "load_spec",
    "spec_from_dict",
    "study",
]
