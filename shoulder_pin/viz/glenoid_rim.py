"""The glenoid in the viewer: its stability border (rim) on the scapula and the reaction's point.

Scene nodes (below the display root ``shoulder``, model fixed frame, metres)::

    scapula/glenoid_rim             the border of ``params.stability`` drawn in the glenoid plane
                                    (a closed line and a thin tube), turning with the scapula
    glenoid_point/inside            where the reaction's line meets the glenoid plane: a green
    glenoid_point/outside           sphere inside the border, a red one outside (one visible)

The glenoid plane lies at ``stability.glenoid_distance_mm`` medial of the joint centre along the
glenoid normal; the border there is the ellipse of semi-axes d tan(alpha_si), d tan(alpha_ap)
(:func:`shoulder_pin.model.glenoid.border_points`). The point is that of
:class:`shoulder_pin.model.glenoid.GlenoidMeasures` (hidden when the reaction does not press the
head into the glenoid, R . n <= 0, where its line does not meet the glenoid).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import meshcat.geometry as mg
import numpy as np

from shoulder_pin.model.glenoid import border_points, glenoid_frame, glenoid_measures
from shoulder_pin.model.joint_reaction import params_glenoid_frame
from shoulder_pin.model.parameters import ModelParameters

RIM_COLOUR = 0x2E2E2E
"""Colour of the drawn border (dark grey on the pale scapula)."""

INSIDE_COLOUR = 0x1FA046
"""The reaction's point inside the border (green)."""

OUTSIDE_COLOUR = 0xD01F1F
"""The reaction's point outside the border (red)."""

POINT_RADIUS_M = 0.0025
"""Radius of the reaction's point [m]."""

POINT_NODES: tuple[str, str] = ("glenoid_point/inside", "glenoid_point/outside")
"""Scene paths of the two point markers (their visibility is toggled per frame)."""


def rim_points_at_rest(params: ModelParameters, n_points: int = 64) -> np.ndarray:
    """The border in the scapula's frame (the fixed frame at the initial pose), (n, 3) [m]."""
    G0 = glenoid_frame(
        np.zeros((1, 3)), 0.0, params.glenoid_inferior_tilt_rad, params.glenoid_posterior_tilt_rad
    )[0]
    return border_points(params.stability, n_points) @ G0.T


def draw_glenoid(root: Any, params: ModelParameters) -> None:
    """Create the rim and the two point markers under ``root`` (the ``shoulder`` node)."""
    from shoulder_pin.viz.scene import tube_mesh

    rim = rim_points_at_rest(params)
    closed = np.vstack([rim, rim[:1]])
    node = root["scapula"]["glenoid_rim"]
    node["line"].set_object(
        mg.Line(
            mg.PointsGeometry(np.ascontiguousarray(closed.T, dtype=np.float32)),
            mg.LineBasicMaterial(color=RIM_COLOUR),
        )
    )
    vertices, faces = tube_mesh(closed, radius=0.0008, sides=6)
    node["tube"].set_object(
        mg.TriangularMeshGeometry(vertices, faces), mg.MeshLambertMaterial(color=RIM_COLOUR)
    )
    for path, colour in zip(POINT_NODES, (INSIDE_COLOUR, OUTSIDE_COLOUR), strict=True):
        root[path].set_object(mg.Sphere(POINT_RADIUS_M), mg.MeshLambertMaterial(color=colour))


def glenoid_point_transforms(
    params: ModelParameters, q: np.ndarray, R: np.ndarray | None
) -> Iterator[tuple[str, np.ndarray, None, bool]]:
    """(path, transform, None, visible) of the two point markers for one frame.

    Args:
        params: the model (glenoid tilt, rhythm and the border).
        q: (phi, theta, psi), shape (3,) [rad].
        R: joint reaction on the humerus, fixed frame, shape (3,) [N]; None hides both.
    """
    T = np.eye(4)
    shown = False
    inside = False
    if R is not None and np.all(np.isfinite(R)) and np.linalg.norm(R) > 0:
        G = params_glenoid_frame(params, np.asarray(q, dtype=float)[None])
        m = glenoid_measures(np.asarray(R, dtype=float)[None], G, params.stability)
        ap, si = m.point_glenoid_m[0]
        if np.isfinite(ap) and np.isfinite(si):
            d = params.stability.glenoid_distance_m
            T[:3, 3] = G[0] @ np.array([ap, si, -d])
            shown, inside = True, bool(m.inside[0])
    yield POINT_NODES[0], T, None, shown and inside
    yield POINT_NODES[1], T, None, shown and not inside
