"""A run's set of output files, replaced all at once: staged, locked, committed in one step.

A command that writes several files (``reproduce``: tables, figures, report, summary; ``simulate``:
the results table and its ``.sto``) opens an :class:`OutputSet` on its output directory before it
computes anything. Entering it:

1. refuses any target that is one of the run's input files, ``force`` or not;
2. refuses targets that exist (without ``force``) or cannot be files (see
   :func:`~shoulder_pin.io.atomic.check_targets`);
3. creates the directory if needed and takes an exclusive lock on it (``flock`` on the directory
   itself, so no lock file is left behind): a second run into the same directory is refused at
   once, naming it, instead of mixing its files with the first one's;
4. creates a hidden staging directory inside it (same file system, so renames are atomic): a
   read-only directory is reported here, before the computation, naming the output directory.

The run writes every file into the staging directory (:meth:`OutputSet.path`). On a normal exit the
files are moved over the targets, and the files the command may write but did not write this time
(``possible``: e.g. figures of an earlier run made with matplotlib) are removed, so nothing stale is
left; SIGINT and SIGTERM are held back during these few renames. On an exception (Ctrl-C included)
the staging directory is removed and the target directory is as it was. A staging directory left by
a killed process (SIGKILL) is removed by the next run that takes the lock.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType

from shoulder_pin.errors import OutputError
from shoulder_pin.io.atomic import check_targets

try:  # POSIX; elsewhere runs are not locked (logged)
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

logger = logging.getLogger(__name__)

STAGING_PREFIX = ".shoulder-pin-staging-"
"""Name prefix of the staging directories (hidden) inside an output directory."""


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and a.samefile(b))
    except OSError:
        return False


class OutputSet:
    """The files of one run, written into a staging directory and committed together.

    Args:
        directory: the output directory (created if missing).
        names: the file names (no directories) this run writes into it.
        force: existing targets may be replaced.
        inputs: the files the run reads; no target may be one of them, even with ``force``.
        possible: every name a run of this command may write (default: ``names``); those that
            exist in the directory but are not written this time are removed at the commit.

    Raises (on entering):
        OutputError: a target is an input file; the directory cannot be created or written
            (named, e.g. read-only); another run holds the lock on it; a target is a directory.
        OutputExistsError: targets exist and ``force`` is false (all named, nothing written).
    """

    def __init__(
        self,
        directory: str | os.PathLike[str],
        names: Iterable[str],
        *,
        force: bool = False,
        inputs: Iterable[str | os.PathLike[str] | None] = (),
        possible: Iterable[str] | None = None,
    ) -> None:
        self.directory = Path(directory)
        self.names = list(dict.fromkeys(names))
        self.possible = list(dict.fromkeys([*self.names, *(possible or ())]))
        for name in self.possible:
            if Path(name).name != name or name in ("", ".", ".."):
                raise ValueError(f"output name {name!r}: must be a plain file name")
        self.force = force
        self.inputs = [Path(p) for p in inputs if p is not None]
        self._staging: Path | None = None
        self._lock_fd: int | None = None
        self._created: Path | None = None
        self.written: list[Path] = []

    def target(self, name: str) -> Path:
        """The final path of ``name`` in the output directory."""
        return self.directory / name

    def path(self, name: str) -> Path:
        """Where the run writes ``name`` now: a path in the staging directory.

        Raises:
            ValueError: ``name`` is not one of the declared names, or the set is not open.
        """
        if name not in self.names:
            raise ValueError(f"{name!r} is not one of this run's outputs: {self.names}")
        if self._staging is None:
            raise ValueError("the output set is not open (use it in a with statement)")
        return self._staging / name

    # -- entering ---------------------------------------------------------------------------

    def __enter__(self) -> OutputSet:
        targets = [self.target(n) for n in self.possible]
        for t in targets:
            for source in self.inputs:
                if _same_file(t, source):
                    raise OutputError(
                        f"{t}: is an input of this run ({source}); no command writes over its"
                        " inputs, --force or not: choose another --out (nothing was written)"
                    )
        check_targets(targets, force=self.force)  # locations (and existence, re-checked below)
        self._make_directory()
        try:
            self._lock()
            check_targets(targets, force=self.force)
            self._remove_abandoned_staging()
            try:
                self._staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=self.directory))
            except OSError as exc:
                raise self._unwritable(exc) from exc
        except BaseException:
            self._release()
            raise
        return self

    def _unwritable(self, exc: OSError) -> OutputError:
        return OutputError(
            f"{self.directory}: cannot write into the output directory:"
            f" {exc.strerror or exc} (nothing was computed or written)"
        )

    def _make_directory(self) -> None:
        missing = self.directory
        while not missing.parent.exists() and missing.parent != missing:
            missing = missing.parent
        try:
            if not self.directory.exists():
                self.directory.mkdir(parents=True)
                self._created = missing
        except OSError as exc:
            raise self._unwritable(exc) from exc
        if not os.access(self.directory, os.W_OK | os.X_OK):
            raise self._unwritable(PermissionError(13, "Permission denied"))

    def _lock(self) -> None:
        if fcntl is None:  # pragma: no cover
            logger.info("no file locking on this platform: %s is not locked", self.directory)
            return
        fd = os.open(self.directory, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputError(
                f"{self.directory}: another shoulder-pin run is writing into this directory;"
                " wait for it to finish or choose another --out (nothing was written)"
            ) from None
        self._lock_fd = fd

    def _remove_abandoned_staging(self) -> None:
        for old in self.directory.glob(STAGING_PREFIX + "*"):
            logger.info("removing %s, left by an interrupted run", old)
            shutil.rmtree(old, ignore_errors=True)

    # -- leaving ----------------------------------------------------------------------------

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        try:
            if exc_type is None:
                self._commit()
        finally:
            if self._staging is not None:
                shutil.rmtree(self._staging, ignore_errors=True)
                self._staging = None
            self._release()
            if exc_type is not None:
                self._remove_created()

    def _commit(self) -> None:
        assert self._staging is not None
        staged = [n for n in self.names if (self._staging / n).is_file()]
        stale = [n for n in self.possible if n not in staged and self.target(n).is_file()]
        with _signals_held():
            try:
                for name in staged:
                    os.replace(self._staging / name, self.target(name))
                for name in stale:
                    logger.info("removing %s (not written by this run)", self.target(name))
                    self.target(name).unlink()
            except OSError as exc:
                raise OutputError(
                    f"{self.directory}: cannot move the outputs into place: {exc.strerror or exc}"
                ) from exc
        self.written = [self.target(n) for n in staged]

    def _release(self) -> None:
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # closing the descriptor releases the flock
            self._lock_fd = None

    def _remove_created(self) -> None:
        """Remove the directories this run created, if the failed run left them empty."""
        if self._created is None:
            return
        d = self.directory
        while True:
            with contextlib.suppress(OSError):
                d.rmdir()
            if d == self._created or d.parent == d:
                break
            d = d.parent


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back for the duration (main thread only), then deliver them."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        old[sig] = signal.signal(sig, lambda signum, frame: received.append(signum))
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        for signum in received[:1]:
            signal.raise_signal(signum)
