"""The viewer's scene: bones, wrapping spheres, muscle paths coloured by force, the joint reaction.

What is drawn and where, as functions of a meshcat Visualizer; no server, no time.

Scene (a path tree under the meshcat root ``/meshcat``)::

    shoulder/                       display root: Meshcat is z up, the model y up (see below)
      thorax_triad                  the fixed (thorax) frame: x red, y green, z blue, 50 mm
      scapula/plate, scapula/triad  the scapula, turned by Rx(k theta) (scapulohumeral rhythm)
      humerus/head, humerus/shaft   the URDF's visual geometry, turned by R = Ry Rx Ry (q)
      humerus/spheres/r30mm, ...    the wrapping spheres (one per distinct sphere), translucent
      muscles/<name>/path           the polyline of :meth:`MusclePaths.points` (a meshcat Line)
      muscles/<name>/tube           a 3 mm tube along the same polyline (a Line is 1 px wide)
      reaction/shaft, reaction/head the joint reaction R as an arrow from the joint centre
      scapula/glenoid_rim           the glenoid's stability border ([stability] of the parameters)
      glenoid_point/inside|outside  where R's line meets the glenoid plane, green inside the
                                    border, red outside (see :mod:`shoulder_pin.viz.glenoid_rim`)

Frames: every object below ``shoulder`` is given in the model's fixed frame (x anterior,
y superior, z lateral, metres, origin at the joint centre). The root ``shoulder`` carries the one
display transform :data:`DISPLAY_ROTATION` (model y -> Meshcat z, model x -> Meshcat x, model
z -> Meshcat -y: a proper rotation, Rx(+90 deg)) and shifts the shoulder so that the
camera's orbit point is Meshcat's world origin; Meshcat's grid and axes are hidden.

Colour map of the muscles (fixed, piecewise linear in RGB over the force in % of F_max, clipped
to [0, 100] %): grey (0.50, 0.50, 0.50) at 0 %, yellow (1.00, 0.85, 0.00) at 50 %, red
(0.85, 0.00, 0.00) at 100 % and above. See :data:`COLOUR_STOPS` and :func:`force_colour`.

Reaction arrow: R is the force of the scapula on the humerus (fixed frame); the arrow starts at
the joint centre, points along R and is 1 mm long per % body weight
(:data:`REACTION_SCALE_M_PER_PCT_BW`): 87 % BW draws an 87 mm arrow.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator, Sequence
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from shoulder_pin.model.arm import HUMERUS_LENGTH_M, ArmModel
from shoulder_pin.model.kinematics import humerus_rotation, rot_x
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.viz.glenoid_rim import POINT_NODES, draw_glenoid, glenoid_point_transforms

logger = logging.getLogger(__name__)

DISPLAY_ROTATION = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""Meshcat world <- model fixed frame: p_meshcat = DISPLAY_ROTATION @ p_model (Rx(+90 deg))."""

COLOUR_STOPS: tuple[tuple[float, tuple[float, float, float]], ...] = (
    (0.0, (0.50, 0.50, 0.50)),
    (50.0, (1.00, 0.85, 0.00)),
    (100.0, (0.85, 0.00, 0.00)),
)
"""Muscle colour map: (force [% F_max], RGB in [0, 1]) stops, linear in between, clipped."""

REACTION_SCALE_M_PER_PCT_BW = 1e-3
ARROW_HEAD_M = 0.012
"""Length of the reaction arrow's cone at full size [m]."""
"""Length of the reaction arrow per % body weight [m / % BW]."""

REACTION_COLOUR = 0x1F5FD0
"""Colour of the reaction arrow (blue, apart from the muscle colour map and the bone)."""

N_ARC = 16
"""Points sampled on each wrapped arc (:meth:`MusclePaths.points`): polylines of N_ARC + 2."""

TUBE_RADIUS_M = 0.003
"""Radius of the tube drawn along each muscle path [m]."""

TUBE_SIDES = 8
"""Vertices around the tube."""

SPHERE_COLOUR = 0x9FC8E8
SPHERE_OPACITY = 0.25
SCAPULA_COLOUR = 0xA9B4C2
_CAMERA_TARGET_MODEL_M = np.array([0.0, -0.025, 0.0])
"""Point the camera orbits about, model fixed frame [m]: just below the joint centre, amid the
muscles (origins medial on the scapula, insertions lateral on the humerus)."""
_CAMERA_OFFSET_MODEL_M = np.array([0.18, 0.05, 0.11])
"""Camera position relative to the target, model fixed frame [m]: antero-lateral, a bit above,
0.22 m away; :func:`framing` keeps the direction and sets the distance."""

CAMERA_FOV_DEG = 75.0
"""Meshcat's default vertical field of view [deg]."""

INFEASIBLE_RGB = 0xD00000
INFEASIBLE_HALO_RADIUS_M = 0.045
"""The red halo around the joint shown on infeasible frames [m]."""

TOGGLED = ("reaction", "infeasible", *POINT_NODES)
"""Moving nodes whose visibility changes from frame to frame."""


def force_colour(pct_max: np.ndarray | float) -> np.ndarray:
    """RGB colour of a muscle force by the colour map :data:`COLOUR_STOPS`.

    Args:
        pct_max: force in % of F_max, any shape (...) [%]; NaN counts as 0.

    Returns:
        RGB in [0, 1], shape (..., 3).
    """
    x = np.nan_to_num(np.asarray(pct_max, dtype=float), nan=0.0)
    stops = np.array([s for s, _ in COLOUR_STOPS])
    rgb = np.array([c for _, c in COLOUR_STOPS])
    return np.stack([np.interp(x, stops, rgb[:, i]) for i in range(3)], axis=-1)


def colour_int(rgb: Sequence[float] | np.ndarray) -> int:
    """0xRRGGBB of an RGB triple in [0, 1]."""
    r, g, b = (round(255 * min(max(float(c), 0.0), 1.0)) for c in rgb)
    return (r << 16) | (g << 8) | b


def homogeneous(rotation: np.ndarray | None = None, translation: Any = None) -> np.ndarray:
    """The (4, 4) transform of a rotation (3, 3) and a translation (3,) [m] (None: none)."""
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    if translation is not None:
        T[:3, 3] = translation
    return T


def root_transform(target_model_m: np.ndarray | None = None) -> np.ndarray:
    """Transform of the display root ``shoulder``: Meshcat world <- model fixed frame, (4, 4).

    The rotation is :data:`DISPLAY_ROTATION`; the translation puts the point the camera orbits
    about (``target_model_m``, model fixed frame [m]; default a little below the joint centre)
    at Meshcat's world origin, since Meshcat's orbit controls look at the world origin.
    """
    target = _CAMERA_TARGET_MODEL_M if target_model_m is None else np.asarray(target_model_m)
    return homogeneous(DISPLAY_ROTATION, -DISPLAY_ROTATION @ target)


def framing(points_model_m: np.ndarray, margin: float = 1.08) -> tuple[np.ndarray, float]:
    """Camera target and distance that keep every given point in view.

    Args:
        points_model_m: points to keep in view, shape (..., 3) [m], model fixed frame.
        margin: distance factor beyond the bounding sphere's fit [-].

    Returns:
        target (the bounding box centre), shape (3,) [m], and the camera's distance from it [m]:
        the bounding sphere about the target fills the vertical field of view.
    """
    p = np.asarray(points_model_m, dtype=float).reshape(-1, 3)
    p = p[np.isfinite(p).all(axis=1)]
    target = (p.min(axis=0) + p.max(axis=0)) / 2
    radius = float(np.linalg.norm(p - target, axis=1).max())
    return target, margin * max(radius, 0.05) / math.sin(math.radians(CAMERA_FOV_DEG) / 2)


def arm_extent_points(q: np.ndarray) -> np.ndarray:
    """Points of the drawn humerus (head top, shaft end) at poses q (n, 3) [rad]: (n, 2, 3) [m]."""
    ends = np.array([[0.0, 0.03, 0.0], [0.0, -HUMERUS_LENGTH_M, 0.0]])
    return np.einsum("nij,kj->nki", humerus_rotation(np.atleast_2d(q)), ends)


def _rotation_y_to(u: np.ndarray) -> np.ndarray:
    """A rotation taking +y to the unit vector u (shape (3,))."""
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y, u)
    s, c = float(np.linalg.norm(axis)), float(np.dot(y, u))
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    angle = math.atan2(s, c)
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def tube_mesh(
    points: np.ndarray, radius: float = TUBE_RADIUS_M, sides: int = TUBE_SIDES
) -> tuple[np.ndarray, np.ndarray]:
    """A tube of triangles along a polyline (for display: WebGL draws lines 1 px wide).

    Args:
        points: polyline, shape (n, 3) [m]; repeated consecutive points are skipped.
        radius: tube radius [m].
        sides: vertices around the tube.

    Returns:
        vertices, shape (m * sides, 3) [m], and faces, shape (2 (m - 1) sides, 3) (indices).
    """
    p = np.asarray(points, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-9])
    p = p[keep]
    if p.shape[0] < 2:
        p = np.vstack([p[:1], p[:1] + np.array([0.0, 1e-6, 0.0])])
    tangent = np.gradient(p, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    helper = np.array([1.0, 0.0, 0.0]) if abs(tangent[0, 0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    normal = np.cross(tangent[0], helper)
    normal /= np.linalg.norm(normal)
    angles = 2 * np.pi * np.arange(sides) / sides
    rings = []
    for t in tangent:  # parallel transport of the normal along the curve
        normal = normal - np.dot(normal, t) * t
        normal /= np.linalg.norm(normal)
        binormal = np.cross(t, normal)
        rings.append(np.cos(angles)[:, None] * normal + np.sin(angles)[:, None] * binormal)
    vertices = (p[:, None, :] + radius * np.array(rings)).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(p.shape[0] - 1), np.arange(sides), indexing="ij")
    a, b = i * sides + j, i * sides + (j + 1) % sides
    c, d = a + sides, b + sides
    faces = np.concatenate(
        [np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)]
    )
    return vertices, faces


def build_scene(vis: meshcat.Visualizer, params: ModelParameters, arm: ArmModel) -> None:
    """Create every object of the scene under ``vis["shoulder"]`` (see the module docstring).

    Args:
        vis: the Visualizer at the scene root (``/meshcat``).
        params: the model (muscles, wrapping radii).
        arm: the arm model whose URDF gives the humerus geometry.
    """
    root = vis["shoulder"]
    vis["/Axes"].set_property("visible", False)
    vis["/Grid"].set_property("visible", False)  # it would cut through the shoulder
    root["thorax_triad"].set_object(mg.triad(0.05))

    plate = mg.Box([0.004, 0.10, 0.10])  # scapular plane y-z, medial of the glenoid
    root["scapula"]["plate"].set_object(
        plate, mg.MeshLambertMaterial(color=SCAPULA_COLOUR, opacity=0.6)
    )
    root["scapula"]["plate"].set_transform(homogeneous(translation=[-0.006, -0.01, -0.06]))
    root["scapula"]["triad"].set_object(mg.triad(0.03))
    draw_glenoid(root, params)

    geom = pin.buildGeomFromUrdfString(arm.euler_model, arm.urdf_xml, pin.GeometryType.VISUAL)
    # A segmented arm's forearm and hand are drawn with the elbow straight (in the humerus node).
    rest = arm.euler_model.createData()
    pin.forwardKinematics(arm.euler_model, rest, pin.neutral(arm.euler_model))
    for k, obj in enumerate(geom.geometryObjects):
        shape, name = obj.geometry, f"part{k}"
        if obj.name.startswith("humerus_"):
            name = ("head", "shaft")[k] if k < 2 else name
        colour = colour_int(obj.meshColor[:3])
        material = mg.MeshLambertMaterial(color=colour)
        M = (rest.oMi[obj.parentJoint] * obj.placement).homogeneous
        if hasattr(shape, "halfLength"):  # URDF cylinders are along z, meshcat's along y
            meshcat_shape: Any = mg.Cylinder(2 * shape.halfLength, shape.radius)
            M = M @ homogeneous(rot_x(math.pi / 2))
        elif hasattr(shape, "halfSide"):
            meshcat_shape = mg.Box(2 * np.asarray(shape.halfSide))
        elif hasattr(shape, "radius"):
            meshcat_shape = mg.Sphere(shape.radius)
        else:
            logger.warning("URDF visual %s: %s not drawn", obj.name, type(shape).__name__)
            continue
        root["humerus"][name].set_object(meshcat_shape, material)
        root["humerus"][name].set_transform(M)
    for label, (r, centre) in sphere_nodes(params).items():
        node = root["humerus"]["spheres"][label]
        node.set_object(
            mg.Sphere(r),
            mg.MeshLambertMaterial(color=SPHERE_COLOUR, opacity=SPHERE_OPACITY, depthWrite=False),
        )
        if centre.any():
            node.set_transform(homogeneous(translation=centre))
    root["reaction"]["shaft"].set_object(
        mg.Cylinder(1.0, 0.003), mg.MeshLambertMaterial(color=REACTION_COLOUR)
    )
    root["reaction"]["head"].set_object(
        mg.Cylinder(ARROW_HEAD_M, radiusTop=0.0, radiusBottom=0.007),
        mg.MeshLambertMaterial(color=REACTION_COLOUR),
    )
    root["infeasible"].set_object(
        mg.Sphere(INFEASIBLE_HALO_RADIUS_M),
        mg.MeshLambertMaterial(color=INFEASIBLE_RGB, opacity=0.35, depthWrite=False),
    )
    root["infeasible"].set_property("visible", False)
    rest = muscle_paths_points_at_rest(params)
    frame_camera(vis, *framing(np.concatenate([rest, arm_extent_points(np.zeros(3))[0]])))


def sphere_nodes(params: ModelParameters) -> dict[str, tuple[float, np.ndarray]]:
    """The distinct wrapping spheres: node name -> (radius [m], centre in the humerus frame [m]).

    Spheres on the joint centre are named by radius (``r30mm``); an off-centre one also by its
    centre in the model frame, in mm (``r22mm_at_3_-2_0mm``). Muscles sharing a sphere share
    its node.
    """
    nodes: dict[str, tuple[float, np.ndarray]] = {}
    for r, c in zip(params.wrap_radii_m, params.wrap_centres_humerus_m, strict=True):
        label = f"r{1e3 * round(float(r), 6):g}mm"
        if c.any():
            label += (
                "_at_"
                + "_".join(f"{1e3 * round(float(x), 6):g}" for x in c).replace(".", "p")
                + "mm"
            )
        nodes.setdefault(label, (float(r), np.array(c, dtype=float)))
    return nodes


def muscle_paths_points_at_rest(params: ModelParameters) -> np.ndarray:
    """Origins and insertions at q = 0, shape (2 n_muscles, 3) [m] (for the first framing)."""
    return np.concatenate([params.origins_scapula_m, params.insertions_humerus_m])


def frame_camera(
    vis: meshcat.Visualizer,
    target_model_m: np.ndarray | None = None,
    distance_m: float | None = None,
) -> None:
    """Aim the camera at ``target_model_m`` from ``distance_m`` (default: the shoulder, 0.22 m).

    The camera looks from the antero-lateral, slightly superior direction of
    ``_CAMERA_OFFSET_MODEL_M``; use :func:`framing` to get a target and distance that keep a
    whole movement in view.
    """
    # Meshcat's camera sits in its "rotated" frame, three.js y up: its axes are those of our
    # model frame (x, y, z)_three = (x, -z, y)_meshcat = model (x, y, z). The orbit target
    # is the world origin, where root_transform() puts the target.
    vis["shoulder"].set_transform(root_transform(target_model_m))
    offset = _CAMERA_OFFSET_MODEL_M
    if distance_m is not None:
        offset = offset / np.linalg.norm(offset) * distance_m
    vis["/Cameras/default"].set_transform(np.eye(4))
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(x) for x in offset])


def frame_transforms(
    params: ModelParameters,
    q: np.ndarray,
    R: np.ndarray | None,
    R_bw_pct: float | None,
    infeasible: bool = False,
) -> Iterator[tuple[str, np.ndarray, list[float] | None, bool]]:
    """(path below ``shoulder``, transform, scale or None, visible) of every moving node.

    Args:
        params: the model (its scapulohumeral ratio turns the scapula).
        q: (phi, theta, psi), shape (3,) [rad].
        R: joint reaction on the humerus, fixed frame, shape (3,) [N]; None hides the arrow.
        R_bw_pct: its magnitude [% BW] (the arrow's length, :data:`REACTION_SCALE_M_PER_PCT_BW`).
        infeasible: show the red halo of an infeasible frame.
    """
    yield "scapula", homogeneous(rot_x(params.scapular_ratio * q[1])), None, True
    yield "humerus", homogeneous(humerus_rotation(q)), None, True
    norm = float(np.linalg.norm(R)) if R is not None else 0.0
    visible = R is not None and norm > 0 and R_bw_pct is not None and R_bw_pct > 0
    length = REACTION_SCALE_M_PER_PCT_BW * (R_bw_pct or 0.0) if visible else 1e-3
    # The cone is ARROW_HEAD_M long, or 40 % of a shorter arrow (scaled down whole): the tip is
    # always at 1 mm per % BW.
    head = min(ARROW_HEAD_M, 0.4 * length)
    shaft = max(length - head, 1e-9)
    u = R / norm if visible and R is not None else np.array([0.0, 1.0, 0.0])
    yield "reaction", homogeneous(_rotation_y_to(u)), None, visible
    yield "reaction/shaft", homogeneous(translation=[0, shaft / 2, 0]), [1.0, shaft, 1.0], True
    s = head / ARROW_HEAD_M
    yield "reaction/head", homogeneous(translation=[0, shaft + head / 2, 0]), [s, s, s], True
    yield "infeasible", np.eye(4), None, infeasible
    yield from glenoid_point_transforms(params, q, R)


def set_moving_nodes(
    root: meshcat.Visualizer,
    transforms: Iterator[tuple[str, np.ndarray, list[float] | None, bool]],
) -> None:
    """Apply :func:`frame_transforms` to the scene at ``root`` (the ``shoulder`` node)."""
    for path, T, scale, visible in transforms:
        node = root[path]
        node.set_transform(T if scale is None else T @ np.diag([*scale, 1.0]))
        if path in TOGGLED:
            node.set_property("visible", visible)


def draw_muscles(names: Sequence[str], node: Any, points: np.ndarray, pct: np.ndarray) -> None:
    """Set the path and tube of every muscle at ``node[name]``.

    Args:
        names: muscle names, n_muscles of them.
        node: anything indexable by a muscle name giving a meshcat node.
        points: polylines, shape (n_muscles, k, 3) [m], fixed frame.
        pct: forces, shape (n_muscles,) [% F_max] (the colours).
    """
    for m, name in enumerate(names):
        colour = colour_int(force_colour(pct[m]))
        pts = np.ascontiguousarray(points[m], dtype=np.float32)
        node[name]["path"].set_object(
            mg.Line(mg.PointsGeometry(pts.T), mg.LineBasicMaterial(color=colour))
        )
        vertices, faces = tube_mesh(points[m])
        rgb = force_colour(pct[m])
        node[name]["tube"].set_object(
            mg.TriangularMeshGeometry(vertices, faces),
            mg.MeshLambertMaterial(color=colour, emissive=colour_int(0.25 * rgb)),
        )
