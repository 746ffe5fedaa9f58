"""What the command line prints besides results: exit codes and the infeasible-frames warning."""

from __future__ import annotations

import _thread
import contextlib
import sys
import threading
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from shoulder_pin.results import Summary

EXIT_ERROR = 2
"""Exit code of a run stopped by an error of shoulder_pin (bad input, unwritable output)."""

EXIT_STRICT_INFEASIBLE = 3
"""Exit code of ``--strict`` runs with infeasible or failed frames."""


def warn(text: str) -> None:
    """Print ``shoulder-pin: warning: TEXT`` on stderr."""
    print(f"shoulder-pin: warning: {text}", file=sys.stderr)


def report_infeasible(summary: Summary, label: str, strict: bool) -> int:
    """Warn about infeasible and failed frames of a summary; the exit code they call for."""
    from shoulder_pin.results import format_frame_ranges

    n_inf, n_failed = summary.n_infeasible, summary.n_failed
    if not n_inf + n_failed:
        return 0
    tail = "; exit code 3 (--strict)" if strict else ""
    if n_inf:
        lo, hi = summary.infeasible_elevation_range_deg
        elevation = f"{lo:.0f} deg" if f"{lo:.0f}" == f"{hi:.0f}" else f"{lo:.0f}-{hi:.0f} deg"
        warn(
            f"{label}: {n_inf} of {summary.n_frames} frames infeasible"
            f" ({format_frame_ranges(summary.infeasible_frames)}, elevation {elevation}):"
            " no muscle forces within [F_min, F_max] produce the required moment; their"
            " best-effort forces are written with status 'infeasible' and the moment residual"
            f" in residual_Nm (max {summary.max_residual_Nm:.3g} N m){tail}"
        )
    if n_failed:
        warn(
            f"{label}: {n_failed} of {summary.n_frames} frames failed"
            f" ({format_frame_ranges(summary.failed_frames)}): the solver's forces could not be"
            f" verified; written with status 'failed'{tail}"
        )
    return EXIT_STRICT_INFEASIBLE if strict else 0


PROGRESS_DELAY_S = 2.0
"""A progress bar appears once a run has lasted this long [s] (on a terminal only)."""


@contextlib.contextmanager
def progress_bar(total: int, unit: str) -> Iterator[Callable[[int, int], None]]:
    """A tqdm bar on stderr for ``total`` units; yields ``progress(done, total)`` to feed it.

    The bar shows only on a terminal and only after :data:`PROGRESS_DELAY_S`, so short runs and
    redirected output stay quiet.
    """
    from tqdm import tqdm

    bar = tqdm(total=total, unit=unit, delay=PROGRESS_DELAY_S, file=sys.stderr, disable=None)
    with bar:

        def progress(done: int, _total: int) -> None:
            bar.update(done - bar.n)

        yield progress


@contextlib.contextmanager
def redelivered_interrupts() -> Iterator[None]:
    """Within the block, a Ctrl-C that Python could not raise is sent again.

    A KeyboardInterrupt that lands in a callback (a finalizer, an import lock's weakref) cannot
    propagate: Python prints "Exception ignored ... Traceback" and the run goes on as if no key
    were pressed. Here the interrupt is raised again (``_thread.interrupt_main``, from another
    thread 5 ms later, so that it does not land in this hook), so that it reaches the main flow
    at its next step and the run stops as for any other Ctrl-C (its outputs whole or not at
    all). Other unraisable exceptions go to the hook that was there.
    """
    previous = sys.unraisablehook

    def hook(unraisable) -> None:
        if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
            # from another thread, a moment later: raised here it would be lost in this hook
            timer = threading.Timer(0.005, _thread.interrupt_main)
            timer.daemon = True
            timer.start()
            return
        previous(unraisable)

    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = previous
