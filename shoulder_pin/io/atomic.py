"""Atomic writes: a file appears whole or not at all, and an existing one only with ``force``.

Every writer goes through :func:`atomic_writer`: the text goes to a temporary file in the target's
directory, which then replaces the target in one ``os.replace``. A failure part-way leaves the old
file (if any) untouched and no temporary file behind. An existing target is refused with
:class:`~shoulder_pin.errors.OutputExistsError` unless ``force`` is given.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

from shoulder_pin.errors import OutputError, OutputExistsError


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
