"""The model as an OpenSim 4 model file (.osim), written as XML without OpenSim installed.

What the file holds (every name is the one of shoulder_pin, so that no mapping table is needed):

- ``ground`` is our fixed frame (x anterior, y superior, z lateral, origin at the joint centre);
  gravity (0, -g, 0).
- Bodies: ``humerus`` (frame = our humerus frame; mass of the arm plus the load in the hand,
  their common centre of mass on the long axis -y, inertia diag(I_t, I_l, I_t) moved to it),
  ``scapula`` (carries the origins; a nominal 1 g at the joint centre, since OpenSim refuses a
  massless terminal body, and its weight has no moment about its axis through the centre) and
  ``humerus_plane`` (massless, between the two humerus joints).
- The paper's R = Ry(phi) Rx(theta) Ry(psi) as TWO joints, since OpenSim refuses one CustomJoint
  with collinear axes Y, X, Y: ``shoulder_elevation`` (CustomJoint ground -> humerus_plane,
  body-fixed rotations about Y by ``phi`` then X by ``theta``, third axis Z without coordinate)
  and ``shoulder_rotation`` (CustomJoint humerus_plane -> humerus, about Y by ``psi``). The
  coordinates are our angles in radians with our signs (elevation in the scapular plane has
  theta < 0).
- ``scapula_joint`` (CustomJoint ground -> scapula about X, coordinate ``scapula_rotation``)
  and the CoordinateCouplerConstraint ``scapulohumeral_rhythm``: scapula_rotation = k theta.
  To hold the scapula still (as our W = -dL/dq does), disable the constraint and lock the
  coordinate.
- One PathActuator per muscle, named as the muscle, from its origin (on the scapula) to its
  insertion (on the humerus), wrapping over the WrapSphere ``<name>_sphere`` on the humerus
  (the muscle's radius and centre). ``optimal_force`` and the control bounds make OpenSim's
  StaticOptimization (cost: sum of squared controls) minimise our cost F^T E F with our bounds:
  optimal_force_i = c / sqrt(E_i) (c sets stress weighting to F_max), force = control *
  optimal_force, control in [f_min / optimal_force, F_max / optimal_force].

OpenSim and we differ where OpenSim's WrapSphere gives up: within about 1 um of a pose where
origin, insertion and sphere centre are collinear it drops the wrap; we keep the path on the
sphere.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from shoulder_pin.io.atomic import atomic_write_text
from shoulder_pin.model.parameters import ModelParameters

OPENSIM_DOCUMENT_VERSION = "40600"
"""The ``OpenSimDocument Version`` written (OpenSim 4.6's own)."""

HUMERUS_COORDINATES: tuple[str, ...] = ("phi", "theta", "psi")
"""OpenSim coordinate names of the humerus angles, in the order of q."""

SCAPULA_COORDINATE = "scapula_rotation"
"""OpenSim coordinate of the scapula (about x), coupled to k theta."""

RHYTHM_CONSTRAINT = "scapulohumeral_rhythm"
"""Name of the CoordinateCouplerConstraint scapula_rotation = k theta."""

SCAPULA_MASS_KG = 1e-3
"""Nominal mass of the scapula body [kg] at the joint centre (OpenSim needs a mass there)."""


def _num(x: float) -> str:
    """A float as the shortest text that reads back to the same double."""
    return repr(float(x))


def _vec(v: np.ndarray | tuple[float, ...]) -> str:
    return " ".join(_num(x) for x in v)


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attrs: str) -> ET.Element:
    e = ET.SubElement(parent, tag, attrs)
    if text is not None:
        e.text = text
    return e


def humerus_mass_properties(params: ModelParameters) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia of the humerus body (arm + load in the hand).

    Returns:
        mass [kg]; centre of mass in the humerus frame, shape (3,) [m]; inertia about it,
        (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) in the humerus frame [kg m^2].
    """
    m, d = params.arm_mass_kg, params.com_distance_m
    ml, dl = params.load_mass_kg, params.load_distance_m
    mass = m + ml
    c = (m * d + ml * dl) / mass  # distance of the common centre of mass down the long axis
    transverse = params.inertia_transverse_kgm2 + m * (d - c) ** 2 + ml * (dl - c) ** 2
    inertia = np.array([transverse, params.inertia_longitudinal_kgm2, transverse, 0.0, 0.0, 0.0])
    return mass, np.array([0.0, -c, 0.0]), inertia


def actuator_scaling(params: ModelParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Optimal force and control bounds that make sum(control^2) our cost F^T E F.

    Returns:
        optimal_force, min_control, max_control, each shape (n_muscles,) [N], [-], [-];
        force = control * optimal_force and sum(control^2) = F^T E F / c^2.
    """
    c = params.fick_k_N_per_m2 * 1e-4  # [N/cm^2]: the stress weighting then gives F_max
    optimal = c / np.sqrt(params.cost_diagonal)
    return optimal, params.f_min_vector_N / optimal, params.f_max_N / optimal


def _body(
    bodies: ET.Element, name: str, mass: float, com: np.ndarray, inertia: np.ndarray
) -> ET.Element:
    b = _sub(bodies, "Body", name=name)
    _sub(b, "mass", _num(mass))
    _sub(b, "mass_center", _vec(com))
    _sub(b, "inertia", _vec(inertia))
    return b


def _custom_joint(
    joints: ET.Element,
    name: str,
    parent: str,
    child: str,
    axes: list[tuple[tuple[float, float, float], str | None]],
    coordinates: list[tuple[str, float, tuple[float, float]]],
) -> None:
    j = _sub(joints, "CustomJoint", name=name)
    _sub(j, "socket_parent_frame", parent)
    _sub(j, "socket_child_frame", child)
    coords = _sub(j, "coordinates")
    for coord, default, (lo, hi) in coordinates:
        c = _sub(coords, "Coordinate", name=coord)
        _sub(c, "default_value", _num(default))
        _sub(c, "range", f"{_num(lo)} {_num(hi)}")
        _sub(c, "clamped", "false")
        _sub(c, "locked", "false")
    st = _sub(j, "SpatialTransform")
    names = ("rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3")
    all_axes = [*axes, ((1.0, 0.0, 0.0), None), ((0.0, 1.0, 0.0), None), ((0.0, 0.0, 1.0), None)]
    for axis_name, (axis, coord) in zip(names, all_axes, strict=True):
        t = _sub(st, "TransformAxis", name=axis_name)
        _sub(t, "coordinates", coord or "")
        _sub(t, "axis", _vec(axis))
        if coord is not None:
            _sub(_sub(t, "LinearFunction", name="function"), "coefficients", "1 0")


def osim_model_xml(params: ModelParameters) -> str:
    """The OpenSim 4 model of these parameters, as the text of an .osim file.

    Args:
        params: the model (any muscle set: one PathActuator and WrapSphere per muscle).

    Returns:
        The XML text (see the module docstring for its content).
    """
    doc = ET.Element("OpenSimDocument", Version=OPENSIM_DOCUMENT_VERSION)
    model = _sub(doc, "Model", name="shoulder_pin")
    _sub(
        model,
        "credits",
        f"shoulder_pin export of {params.name} (parameters: {params.source})",
    )
    _sub(
        model,
        "publications",
        "Terrier A, Aeberhard M, Michellod Y, Mullhaupt P, Gillet D, Farron A, Pioletti DP."
        " A musculoskeletal shoulder model based on pseudo-inverse and null-space optimization."
        " Med Eng Phys 2010.",
    )
    _sub(model, "length_units", "meters")
    _sub(model, "force_units", "N")
    _sub(model, "gravity", _vec(params.gravity_vector))

    bodies = _sub(_sub(model, "BodySet", name="bodyset"), "objects")
    _body(bodies, "scapula", SCAPULA_MASS_KG, np.zeros(3), np.full(3, 1e-9).tolist() + [0.0] * 3)
    _body(bodies, "humerus_plane", 0.0, np.zeros(3), np.zeros(6))
    mass, com, inertia = humerus_mass_properties(params)
    humerus = _body(bodies, "humerus", mass, com, inertia)
    wraps = _sub(_sub(humerus, "WrapObjectSet", name="wrapobjectset"), "objects")
    for muscle in params.muscles:
        w = _sub(wraps, "WrapSphere", name=f"{muscle.name}_sphere")
        _sub(w, "translation", _vec(_wrap_centre(muscle)))
        _sub(w, "quadrant", "all")
        _sub(w, "radius", _num(muscle.wrap_radius_m))

    joints = _sub(_sub(model, "JointSet", name="jointset"), "objects")
    turn = (-2 * math.pi, 2 * math.pi)
    x, y, z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    _custom_joint(
        joints, "scapula_joint", "/ground", "/bodyset/scapula",
        [(x, SCAPULA_COORDINATE), (y, None), (z, None)], [(SCAPULA_COORDINATE, 0.0, turn)],
    )  # fmt: skip
    _custom_joint(
        joints, "shoulder_elevation", "/ground", "/bodyset/humerus_plane",
        [(y, "phi"), (x, "theta"), (z, None)], [("phi", 0.0, turn), ("theta", 0.0, turn)],
    )  # fmt: skip
    _custom_joint(
        joints, "shoulder_rotation", "/bodyset/humerus_plane", "/bodyset/humerus",
        [(y, "psi"), (x, None), (z, None)], [("psi", 0.0, turn)],
    )  # fmt: skip

    constraints = _sub(_sub(model, "ConstraintSet", name="constraintset"), "objects")
    cc = _sub(constraints, "CoordinateCouplerConstraint", name=RHYTHM_CONSTRAINT)
    f = _sub(_sub(cc, "coupled_coordinates_function"), "LinearFunction")
    _sub(f, "coefficients", f"{_num(params.scapular_ratio)} 0")
    _sub(cc, "independent_coordinate_names", "theta")
    _sub(cc, "dependent_coordinate_name", SCAPULA_COORDINATE)

    forces = _sub(_sub(model, "ForceSet", name="forceset"), "objects")
    optimal, lo, hi = actuator_scaling(params)
    for i, muscle in enumerate(params.muscles):
        a = _sub(forces, "PathActuator", name=muscle.name)
        _sub(a, "min_control", _num(lo[i]))
        _sub(a, "max_control", _num(hi[i]))
        path = _sub(a, "GeometryPath", name="path")
        points = _sub(_sub(path, "PathPointSet"), "objects")
        for point, body, where in (
            ("origin", "scapula", muscle.origin_scapula_m),
            ("insertion", "humerus", muscle.insertion_humerus_m),
        ):
            p = _sub(points, "PathPoint", name=f"{muscle.name}_{point}")
            _sub(p, "socket_parent_frame", f"/bodyset/{body}")
            _sub(p, "location", _vec(where))
        wrap = _sub(
            _sub(_sub(path, "PathWrapSet"), "objects"), "PathWrap", name=f"{muscle.name}_wrap"
        )
        _sub(wrap, "wrap_object", f"{muscle.name}_sphere")
        _sub(wrap, "method", "hybrid")
        _sub(a, "optimal_force", _num(optimal[i]))

    ET.indent(doc, space="\t")
    return '<?xml version="1.0" encoding="UTF-8" ?>\n' + ET.tostring(doc, encoding="unicode") + "\n"


def _wrap_centre(muscle: object) -> tuple[float, float, float]:
    """Centre of a muscle's wrapping sphere in the humerus frame [m] (the joint centre if unset)."""
    return tuple(getattr(muscle, "wrap_centre_humerus_m", (0.0, 0.0, 0.0)))  # type: ignore[return-value]


def write_osim(
    path: str | os.PathLike[str], params: ModelParameters, *, force: bool = False
) -> Path:
    """Write the OpenSim model of ``params`` to ``path``, atomically.

    Args:
        path: the .osim file to write.
        params: the model.
        force: overwrite an existing file.

    Returns:
        The path written.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is False.
    """
    return atomic_write_text(path, osim_model_xml(params), force=force)
