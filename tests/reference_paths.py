"""An independent reference for the shortest path over a sphere (no shoulder_pin wrapping inside).

The shortest path from O to I outside a ball centred at 0 lies in the plane through O, I and the
centre (any other curve can be rotated into that plane about the line O-I without lengthening it).
In that plane, with complex coordinates, the path is the straight segment when the segment clears
the disc; otherwise it is the shorter of the two tangent-arc-tangent paths, one going round the
circle anticlockwise, the other clockwise. Both candidates are built from the tangent points and
compared: nothing is chosen by a formula for gamma or by memory of other poses.
"""

from __future__ import annotations

import cmath
import math

import numpy as np


def shortest_length(O: np.ndarray, I: np.ndarray, r: float) -> float:
    """Length [m] of the shortest path from O to I (shape (3,) [m]) outside the ball of radius r."""
    a = float(np.linalg.norm(O))
    e1 = np.asarray(O, dtype=float) / a
    along = float(np.dot(I, e1))
    # In-plane coordinates: O on the first axis, I at its distance from that axis (>= 0).
    o, i = complex(a, 0.0), complex(along, float(np.linalg.norm(I - along * e1)))
    d = i - o
    t = min(1.0, max(0.0, -(o.conjugate() * d).real / abs(d) ** 2)) if abs(d) > 0 else 0.0
    if abs(o + t * d) >= r:
        return abs(d)
    best = math.inf
    for s in (1.0, -1.0):  # s = +1: round the circle anticlockwise from the origin side
        to = r * cmath.exp(1j * (cmath.phase(o) + s * math.acos(r / abs(o))))
        ti = r * cmath.exp(1j * (cmath.phase(i) - s * math.acos(r / abs(i))))
        arc = (s * (cmath.phase(ti) - cmath.phase(to))) % (2.0 * math.pi)
        best = min(best, abs(o - to) + r * arc + abs(i - ti))
    return best
