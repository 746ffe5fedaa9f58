"""The exported OpenSim model, checked by OpenSim 4.6 itself (the ``opensim`` extra).

Outside CI these tests skip when OpenSim is not installed; under CI (env var CI set) they fail.

OpenSim's WrapSphere gives up within about 1 um of collinearity: when the sphere centre lies
closer than that to the line through origin and insertion, it drops the wrap and returns the
straight line (about 20 mm shorter for MD, 30 mm off in moment arm). The agreement tests keep out
of that band (:data:`GIVE_UP_BAND_M`), and :func:`test_opensim_drops_the_wrap_in_its_give_up_band`
documents it.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from shoulder_pin.bench.opensim_so import static_optimization
from shoulder_pin.io.opensim_model import (
    HUMERUS_COORDINATES,
    RHYTHM_CONSTRAINT,
    SCAPULA_COORDINATE,
    humerus_mass_properties,
    osim_model_xml,
    write_osim,
)
from shoulder_pin.model.kinematics import humerus_rotation
from shoulder_pin.model.moment_arms import moment_arms
from shoulder_pin.model.muscle_paths import insertions_fixed, muscle_paths, origins_fixed
from shoulder_pin.model.parameters import load_parameters
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.pipeline import analyze

if os.environ.get("CI"):
    import opensim as osim
else:
    osim = pytest.importorskip(
        "opensim", reason="OpenSim is not installed: pip install 'shoulder-pin[opensim]'"
    )

GIVE_UP_BAND_M = 1e-6
"""Distance of a sphere centre from the origin-insertion line below which OpenSim drops a wrap."""


@pytest.fixture(scope="module")
def params():
    return load_parameters()


@pytest.fixture(scope="module")
def osim_file(params, tmp_path_factory) -> Path:
    return write_osim(tmp_path_factory.mktemp("osim") / "shoulder.osim", params)


class _Loaded:
    """An OpenSim model with the rhythm constraint off (the scapula held at what we set)."""

    def __init__(self, path: Path) -> None:
        self.model = osim.Model(str(path))
        self.state = self.model.initSystem()
        self.model.getConstraintSet().get(RHYTHM_CONSTRAINT).setIsEnforced(self.state, False)
        self.coords = self.model.getCoordinateSet()
        forces = self.model.getForceSet()
        self.paths = [
            osim.PathActuator.safeDownCast(forces.get(i)).getGeometryPath()
            for i in range(forces.getSize())
        ]

    def pose(self, q: np.ndarray, scapula: float) -> None:
        for name, value in zip(HUMERUS_COORDINATES, q, strict=True):
            self.coords.get(name).setValue(self.state, float(value), False)
        self.coords.get(SCAPULA_COORDINATE).setValue(self.state, float(scapula), False)
        self.model.realizePosition(self.state)

    def lengths_and_moment_arms(self, q: np.ndarray, scapula: float) -> tuple[np.ndarray, ...]:
        """Path lengths (m,) [m] and moment arms (3, m) [m] (computeMomentArm, scapula held)."""
        self.pose(q, scapula)
        lengths = np.array([p.getLength(self.state) for p in self.paths])
        W = np.array(
            [
                [p.computeMomentArm(self.state, self.coords.get(c)) for p in self.paths]
                for c in HUMERUS_COORDINATES
            ]
        )
        return lengths, W


@pytest.fixture(scope="module")
def loaded(osim_file) -> _Loaded:
    return _Loaded(osim_file)


def _collinearity_m(params, q: np.ndarray) -> np.ndarray:
    """Distance of each sphere centre from its origin-insertion line, shape (n, m) [m]."""
    o, i = origins_fixed(params, q), insertions_fixed(params, q)
    centres = np.einsum("nij,mj->nmi", humerus_rotation(q), _centres(params))
    u = (i - o) / np.linalg.norm(i - o, axis=-1, keepdims=True)
    return np.linalg.norm(np.cross(centres - o, u), axis=-1)


def _centres(params) -> np.ndarray:
    return np.array([getattr(m, "wrap_centre_humerus_m", (0.0, 0.0, 0.0)) for m in params.muscles])


def test_xml_names_our_coordinates_and_muscles_without_opensim(params) -> None:
    """The file is XML naming the coordinates phi, theta, psi and one actuator per muscle."""
    root = ET.fromstring(osim_model_xml(params))
    coords = [c.get("name") for c in root.iter("Coordinate")]
    assert coords == [SCAPULA_COORDINATE, *HUMERUS_COORDINATES]
    assert [a.get("name") for a in root.iter("PathActuator")] == list(params.muscle_names)
    assert len(list(root.iter("WrapSphere"))) == params.n_muscles


def test_opensim_loads_the_model_without_warnings(osim_file, tmp_path) -> None:
    """OpenSim loads the exported file and builds its system with no warning or error logged."""
    log = tmp_path / "opensim.log"
    osim.Logger.addFileSink(str(log))
    try:
        model = osim.Model(str(osim_file))
        model.initSystem()
    finally:
        osim.Logger.removeFileSink()
    lines = log.read_text().splitlines()
    bad = [line for line in lines if "[warning]" in line or "[error]" in line]
    assert not bad, bad
    assert any("Loaded model" in line for line in lines)


def test_mass_properties_are_the_arm_and_load(loaded, params) -> None:
    """OpenSim's humerus carries our mass, centre of mass and inertia (I_t, I_l, I_t)."""
    body = loaded.model.getBodySet().get("humerus")
    _, com, inertia = humerus_mass_properties(params)
    assert body.getMass() == pytest.approx(params.arm_mass_kg + params.load_mass_kg, rel=1e-15)
    c = body.getMassCenter()
    np.testing.assert_allclose([c.get(k) for k in range(3)], com, rtol=1e-15)
    moments = body.getInertia().getMoments()
    np.testing.assert_allclose([moments.get(k) for k in range(3)], inertia[:3], rtol=1e-15)
    g = loaded.model.getGravity()
    np.testing.assert_allclose([g.get(k) for k in range(3)], params.gravity_vector)


def test_humerus_orientation_is_ry_rx_ry(loaded, params) -> None:
    """At random poses OpenSim's humerus orientation in ground equals Ry(phi) Rx(theta) Ry(psi)."""
    rng = np.random.default_rng(1)
    for q in rng.uniform(-math.pi, math.pi, size=(20, 3)):
        loaded.pose(q, params.scapular_ratio * q[1])
        R = loaded.model.getBodySet().get("humerus").getTransformInGround(loaded.state).R()
        matrix = np.array([[R.get(i, j) for j in range(3)] for i in range(3)])
        np.testing.assert_allclose(matrix, humerus_rotation(q), atol=1e-14)


def _poses(params) -> np.ndarray:
    sweep = np.zeros((181, 3))
    sweep[:, 1] = -np.radians(np.arange(0.0, 181.0))
    rng = np.random.default_rng(2026)
    n = 300
    random = np.column_stack(
        [
            rng.uniform(-math.pi, math.pi, n),
            rng.uniform(-math.pi, 0.0, n),
            rng.uniform(-math.pi / 2, math.pi / 2, n),
        ]
    )
    return np.vstack([sweep, random])


def test_lengths_and_moment_arms_equal_ours(loaded, params) -> None:
    """Lengths agree to 1e-9 m and moment arms (scapula held) to 1e-6 mm, off the give-up band.

    On an abduction sweep and random poses, wherever OpenSim keeps its wrap.
    """
    q = _poses(params)
    paths = muscle_paths(params, q, continuous=False)  # OpenSim: the shortest path of each pose
    W = moment_arms(paths).W
    outside = _collinearity_m(params, q) > 10 * GIVE_UP_BAND_M
    assert outside.mean() > 0.99
    for k in range(q.shape[0]):
        lengths, W_osim = loaded.lengths_and_moment_arms(q[k], params.scapular_ratio * q[k, 1])
        ok = outside[k]
        np.testing.assert_allclose(lengths[ok], paths.lengths_m[k, ok], rtol=0, atol=1e-9)
        np.testing.assert_allclose(W_osim[:, ok], W[k][:, ok], rtol=0, atol=1e-9)  # 1e-6 mm


def test_opensim_drops_the_wrap_in_its_give_up_band(loaded, params) -> None:
    """Within 1 um of a collinear pose OpenSim returns the straight line; we stay wrapped."""
    m = 0
    o, p_ins = params.origins_scapula_m[m], params.insertions_humerus_m[m]
    # theta that turns MD's insertion opposite its origin (phi = psi = 0: rotation about x)
    angle = lambda v: math.atan2(v[2], v[1])  # noqa: E731
    theta = 0.0
    for _ in range(60):  # the origin turns with the rhythm: fixed-point iteration
        turned = _rx(params.scapular_ratio * theta) @ o
        theta = angle(-turned) - angle(p_ins)
        theta = (theta + math.pi) % (2 * math.pi) - math.pi
    for eps, inside in ((1e-4, False), (1e-8, True)):
        q = np.array([[0.0, theta + eps, 0.0]])
        distance = _collinearity_m(params, q)[0, m]
        assert (distance < GIVE_UP_BAND_M) == inside
        ours = muscle_paths(params, q, continuous=False).lengths_m[0, m]
        lengths, _ = loaded.lengths_and_moment_arms(q[0], params.scapular_ratio * q[0, 1])
        straight = np.linalg.norm(
            insertions_fixed(params, q)[0, m] - origins_fixed(params, q)[0, m]
        )
        if inside:
            assert lengths[m] == pytest.approx(straight, abs=1e-9)
            assert ours - straight > 0.01  # the arc is much longer than the cut through
        else:
            assert lengths[m] == pytest.approx(ours, abs=1e-9)


def _rx(a: float) -> np.ndarray:
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def test_static_optimization_agrees_with_simulate(params, tmp_path) -> None:
    """OpenSim's StaticOptimization and our analysis give the same forces within 0.01 N.

    With the scapula still (k = 0), on a slow abduction, every frame but the first (the gimbal
    lock at theta = 0, where OpenSim's mass matrix is singular and its optimizer fails). The
    largest differences are at the last frame (about 7e-3 N), where OpenSim's accelerations
    come from the end of a spline through the coordinates, ours from the motion's formula.
    """
    still = params.with_overrides({"rhythm.scapular_ratio": 0.0})
    model_file = write_osim(tmp_path / "still.osim", still)
    motion = builtin_motion("slow-abduction", 101)
    ours = analyze(motion, still)
    time, F = static_optimization(model_file, motion, tmp_path)
    frame = np.abs(motion.time_s[None, :] - time[:, None]).argmin(axis=1)
    np.testing.assert_allclose(motion.time_s[frame], time, atol=1e-6)  # printed to 1e-8 s
    away = np.abs(motion.q[frame, 1]) > 1e-6  # all but the first frame
    assert away.sum() == motion.n_frames - 1
    assert all(str(s) == "solved" for s in ours.status[frame[away]])
    np.testing.assert_allclose(F[away], ours.F[frame[away]], rtol=0, atol=0.01)
