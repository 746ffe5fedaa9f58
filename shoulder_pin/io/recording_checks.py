"""Warnings about a recording as read, before resampling and smoothing hide its flaws.

:func:`recording_warnings` looks at the file's own time column and angles and returns sentences
naming the file, the time and the row: gaps that resampling fills with interpolated frames, time
steps that suggest milliseconds, and single-frame spikes (a glitch that smoothing turns into a
burst of acceleration). They go to the motion's metadata (``warnings``), which the command line
prints on stderr and writes into the results' metadata. The limits are data, listed in the README.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

GAP_FACTOR = 5.0
"""A time step this many times the median step is a gap (if also >= :data:`GAP_MIN_S`)."""

GAP_MIN_S = 0.1
"""Shortest gap worth a warning [s]."""

MILLISECOND_STEP = 0.5
"""A median time step at least this long [time unit] suggests the time is in milliseconds."""

SPIKE_DEG = 15.0
"""A frame this far from both neighbours, which agree with each other, is a spike [deg]."""

_ROLES = ("plane of elevation", "elevation", "axial rotation")


def recording_warnings(path: Path, time: np.ndarray, q_deg: np.ndarray) -> list[str]:
    """Gaps, millisecond-looking time steps and spikes of a recording, as read from ``path``.

    Args:
        path: the file (named in the messages).
        time: its time column, shape (n,), strictly increasing [s, as declared].
        q_deg: its angles, shape (n, 3) [deg]: plane of elevation, elevation, axial rotation.

    Returns:
        One sentence per finding; empty for a clean recording.
    """
    found = []
    if time.size < 3:
        return found
    dt = np.diff(time)
    med = float(np.median(dt))
    gaps = np.flatnonzero((dt > GAP_FACTOR * med) & (dt >= GAP_MIN_S))
    if gaps.size:
        k = int(gaps[np.argmax(dt[gaps])])
        found.append(
            f"{path}: {gaps.size} gap(s) in the time column, the longest {dt[k]:.3g} s after"
            f" t = {time[k]:.6g} s (data row {k + 1}; median step {med:.3g} s): the angles there"
            " are interpolated, not measured"
        )
    if med >= MILLISECOND_STEP:
        found.append(
            f"{path}: time steps of {med:g} (median) make a {time[-1] - time[0]:g} s trial at"
            f" {1 / med:.3g} Hz: is the time in milliseconds? (the time column must be in seconds)"
        )
    before, after = q_deg[1:-1] - q_deg[:-2], q_deg[1:-1] - q_deg[2:]
    across = np.abs(q_deg[2:] - q_deg[:-2])
    jump = np.minimum(np.abs(before), np.abs(after))
    spike = (np.sign(before) == np.sign(after)) & (jump > SPIKE_DEG) & (across < 0.5 * jump)
    for j, role in enumerate(_ROLES):
        rows = np.flatnonzero(spike[:, j]) + 1
        if rows.size:
            k = int(rows[np.argmax(jump[rows - 1, j])])
            found.append(
                f"{path}: {rows.size} single-frame spike(s) in the {role}, the largest"
                f" {jump[k - 1, j]:.0f} deg at t = {time[k]:.6g} s (data row {k + 1}): a"
                " marker glitch? smoothing turns it into a burst of acceleration"
            )
    return found
