"""Keeping freed memory for reuse (glibc's malloc), as the command line does when it starts.

An analysis of n frames allocates arrays of n rows at every step, and frees them at the next.
With glibc's default settings, malloc gives freed memory back to the system once more than a
few megabytes are free at the top of the heap, and it maps fresh pages for arrays over its
threshold. Every fresh page costs a page fault when it is first written. On a virtual machine
such a fault is expensive. Analysing 20 000 frames again and again, each call took about 3 250
faults with the default settings here, and none with the settings below (``shoulder-pin bench``
prints the allocator it ran with).

:func:`keep_freed_memory` tells glibc to keep what is freed, so that the next arrays reuse pages
already mapped. It sets the mmap threshold to glibc's largest (32 MiB) and the trim threshold to
1 GiB. The process's peak memory is the same; it is held until the process ends instead of
being returned between steps. This changes the whole process, so the library never calls it by
itself: ``shoulder-pin`` calls it at start (set ``SHOULDER_PIN_MALLOC=system`` to leave the
allocator as it is), and a notebook or script may call it.
Elsewhere (macOS, Windows, musl) it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os
import platform

logger = logging.getLogger(__name__)

ENV = "SHOULDER_PIN_MALLOC"
"""Environment variable: ``system`` leaves the allocator as it is (the command line's opt-out)."""

MMAP_THRESHOLD = 32 << 20
"""Blocks up to this size [bytes] come from the heap, not fresh mappings (glibc's maximum)."""

TRIM_THRESHOLD = 1 << 30
"""Free memory at the top of the heap kept for reuse before any is returned [bytes]."""

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # mallopt parameters, from glibc's malloc.h

_state = {"kept": False}


def keep_freed_memory() -> bool:
    """Tell glibc's malloc to keep freed memory for reuse; True if it now does.

    False (nothing changed) where the C library is not glibc, or with ``SHOULDER_PIN_MALLOC``
    set to ``system``.
    """
    if os.environ.get(ENV, "").strip().lower() == "system":
        logger.info("%s=system: the allocator's settings are left as they are", ENV)
        return False
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    except OSError:
        return False
    mallopt = libc.mallopt
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    kept = mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1
    kept = mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1 and kept
    _state["kept"] = _state["kept"] or kept
    return kept


def allocator_description() -> str:
    """One line on the allocator's settings in this process (for reports)."""
    if _state["kept"]:
        return (
            f"glibc malloc keeps freed memory (mmap threshold {MMAP_THRESHOLD >> 20} MiB, trim"
            f" threshold {TRIM_THRESHOLD >> 30} GiB; {ENV}=system leaves the defaults)"
        )
    return "the C library's default settings"
