"""The compiled kernels' first compilation, said on the command line instead of a silent wait.

With the ``fast`` extra, numba compiles the geometry and recruitment kernels the first time they
run after an install and caches them next to the package (in ``__pycache__``, or under
``NUMBA_CACHE_DIR``). That takes seconds: without a word, a user's first ``shoulder-pin simulate``
would seem to hang. So the commands that analyse run the kernels once on a short built-in
movement first: if that is not over within :data:`NOTICE_AFTER_S`, a line on stderr says what
is happening, and when anything was compiled a second line says how long it took. Later runs
load the cache (no line). The worker processes of ``study`` and ``--workers`` then load the
cache the parent wrote instead of each compiling its own.
"""

from __future__ import annotations

import sys
import threading
import time

ANALYSING = ("reproduce", "simulate", "moment-arms", "study", "bench", "view")
"""The subcommands that run the kernels (and so warm them first)."""

NOTICE_AFTER_S = 1.0
"""Seconds of warm-up after which the notice is printed."""


def _dispatchers() -> list:
    """The compiled functions of the kernels (numba dispatchers), created if need be."""
    from shoulder_pin.model import geometry_kernel
    from shoulder_pin.solve import kernel_loops

    return [geometry_kernel._kernel(), kernel_loops.kkt_batch, kernel_loops.sweep]


def _misses(dispatchers: list) -> int:
    return sum(sum(d.stats.cache_misses.values()) for d in dispatchers)


def warm_kernels() -> float | None:
    """Run the compiled kernels once, saying so on stderr if it takes a while.

    Returns:
        The seconds it took when something was compiled (not found in the cache); None when
        numba is not installed or everything came from the cache.
    """
    from shoulder_pin.model.geometry_kernel import numba_available

    if not numba_available():
        return None
    from shoulder_pin.paper.movements import builtin_motion
    from shoulder_pin.pipeline import analyze

    done = threading.Event()

    def notice() -> None:
        if not done.wait(NOTICE_AFTER_S):
            print(
                "shoulder-pin: compiling the numba kernels (the fast extra; once after"
                " installing, cached afterwards)...",
                file=sys.stderr,
                flush=True,
            )

    start = time.perf_counter()
    dispatchers = _dispatchers()
    before = _misses(dispatchers)
    thread = threading.Thread(target=notice, daemon=True)
    thread.start()
    try:
        analyze(builtin_motion("slow-abduction-rotation", n_frames=40), kernel="numba")
    finally:
        done.set()
        thread.join()
    if _misses(dispatchers) == before:
        return None
    elapsed = time.perf_counter() - start
    print(f"shoulder-pin: numba kernels compiled in {elapsed:.0f} s", file=sys.stderr)
    return elapsed
