"""The compiled kernels' first compilation, said on the command line instead of a silent wait.

With the ``fast`` extra, numba compiles the geometry and recruitment kernels the first time they
run after an install and caches them next to the package (in ``__pycache__``, or under
``NUMBA_CACHE_DIR``). That takes seconds (14 s here): without a word, a user's first
``shoulder-pin simulate`` at a terminal would seem to hang. So when stderr is a terminal and a
kernel has no cache yet, the commands that analyse say so, compile the kernels on a short
built-in movement, and say how long it took. Nothing is printed otherwise: not when the cache is
there, and not into pipes and logs (whose readers parse stderr), where the kernels compile on
first use as before.
"""

from __future__ import annotations

import os
import sys
import time

ANALYSING = ("reproduce", "simulate", "moment-arms", "study", "bench", "view")
"""The subcommands that run the kernels (and so may compile them first)."""


def _dispatchers() -> list:
    """The compiled functions of the kernels (numba dispatchers), created if need be."""
    from shoulder_pin.model import geometry_kernel
    from shoulder_pin.solve import kernel_loops

    return [geometry_kernel._kernel(), kernel_loops.kkt_batch, kernel_loops.sweep]


def _misses(dispatchers: list) -> int:
    return sum(sum(d.stats.cache_misses.values()) for d in dispatchers)


def _uncached(dispatcher) -> bool:
    """No compiled code in this process and no cache index on disk (numba's own layout)."""
    if dispatcher.overloads:
        return False
    try:
        return not os.path.exists(dispatcher._cache._cache_file._index_path)
    except AttributeError:  # another numba's internals: say nothing
        return False


def warm_kernels(stream=None) -> float | None:
    """Compile the kernels now, saying so on ``stream``, if they have no cache and it is a TTY.

    Args:
        stream: where to say it (default: stderr).

    Returns:
        The seconds it took when something was compiled; None when nothing was done (numba not
        installed, the kernels cached or compiled already, or the stream not a terminal).
    """
    stream = sys.stderr if stream is None else stream
    from shoulder_pin.model.geometry_kernel import numba_available

    if not numba_available() or not stream.isatty():
        return None
    dispatchers = _dispatchers()
    if not any(_uncached(d) for d in dispatchers):
        return None
    from shoulder_pin.paper.movements import builtin_motion
    from shoulder_pin.pipeline import analyze

    print(
        "shoulder-pin: compiling the numba kernels (the fast extra; once after installing,"
        " cached afterwards)...",
        file=stream,
        flush=True,
    )
    start = time.perf_counter()
    before = _misses(dispatchers)
    analyze(builtin_motion("slow-abduction-rotation", n_frames=40), kernel="numba")
    elapsed = time.perf_counter() - start
    if _misses(dispatchers) == before:
        return None
    print(f"shoulder-pin: numba kernels compiled in {elapsed:.0f} s", file=stream, flush=True)
    return elapsed
