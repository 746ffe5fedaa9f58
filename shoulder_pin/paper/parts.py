"""Independent parts of a reproduction, computed in this process or on worker processes.

:class:`Parts` is what :func:`~shoulder_pin.paper.reproduction.reproduce` hands its independent
parts to (the sensitivity rows, the stability study, the in vivo durations, the other rhythm, the
figures). With one worker each part is computed when its answer is first asked for, in this
process, exactly as a plain call. With ``workers`` = N > 1, this process is one of the N: every
part is submitted at once to a pool of N - 1 processes (the "spawn" context, as on Windows and
macOS), and where this process needs an answer that no worker has started yet, it takes the part
back and computes it itself. A worker costs a few seconds to start (it imports the package and
loads the compiled kernels), so this process does not sit idle meanwhile. The answers are the
same numbers either way: every part is a pure function of its arguments.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import signal
from collections.abc import Callable
from typing import Any


class _Taken:
    """A part submitted to the pool, taken back by this process if no worker has started it."""

    def __init__(self, future: concurrent.futures.Future, fn: Callable[..., Any], args: tuple):
        self._future = future
        self._here = _Deferred(fn, args)

    def result(self) -> Any:
        """The part's answer: the worker's, or computed here if it was still waiting."""
        if self._future.cancel():
            return self._here.result()
        return self._future.result()


class _Deferred:
    """A part computed in this process the first time its answer is asked for."""

    def __init__(self, fn: Callable[..., Any], args: tuple) -> None:
        self._call: tuple | None = (fn, args)
        self._value: Any = None

    def result(self) -> Any:
        """The part's answer (computed now if it was not yet)."""
        if self._call is not None:
            fn, args = self._call
            self._value = fn(*args)
            self._call = None
        return self._value


def _ignore_ctrl_c() -> None:
    """A worker's initializer: Ctrl-C is the parent's to handle (it cancels and waits)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Parts:
    """Where independent parts run: use as a context manager, then :meth:`submit` them.

    Args:
        workers: processes to run the parts on, this one included; 1 (or less) computes each
            part in this process when its answer is asked for, as a plain call would.

    Leaving the context (also on an error or Ctrl-C) cancels the parts not yet started and waits
    for the running ones, so no worker outlives it or writes after it.
    """

    def __init__(self, workers: int = 1) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int):
            raise TypeError(f"workers = {workers!r}: must be an integer")
        self.workers = workers
        self._pool: concurrent.futures.ProcessPoolExecutor | None = None

    def __enter__(self) -> Parts:
        if self.workers > 1:
            self._pool = concurrent.futures.ProcessPoolExecutor(
                self.workers - 1,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_ignore_ctrl_c,
            )
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        """Run ``fn(*args)`` (a module-level function, picklable arguments) as a part.

        Returns:
            An object whose ``result()`` is ``fn(*args)`` (waiting for it, or computing it now).
        """
        if self._pool is None:
            return _Deferred(fn, args)
        return _Taken(self._pool.submit(fn, *args), fn, args)
