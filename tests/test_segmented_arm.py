"""The segmented arm (humerus, forearm, hand) against the rigid arm and closed forms."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from shoulder_pin import analyze, builtin_motion, load_parameters, static_pose
from shoulder_pin.errors import ModelFileError, ParameterError
from shoulder_pin.io.motion_files import read_motion_file
from shoulder_pin.model.arm import ArmModel, urdf_string
from shoulder_pin.model.kinematics import humerus_rotation
from shoulder_pin.model.motion import with_elbow
from shoulder_pin.model.segments import SEGMENT_NAMES

SEGMENTED = Path(__file__).resolve().parents[1] / "shoulder_pin" / "data" / "segmented_arm.toml"


@pytest.fixture(scope="module")
def segmented():
    return load_parameters(SEGMENTED)


def _axisymmetric(params):
    """The segmented parameters with equal x and z radii of gyration (a rigid arm can match)."""
    out = {}
    for name in SEGMENT_NAMES:
        gx, gy, _ = params.raw["segments"][name]["gyration_fractions"]
        out[f"segments.{name}.gyration_fractions"] = [gx, gy, gx]
    return params.with_overrides(out)


def _matched_rigid(seg_params):
    """The default (rigid) parameters with the arm and load of the straight segmented arm."""
    mass, com, inertia = seg_params.segments.straight_arm()
    assert inertia[0] == pytest.approx(inertia[2], rel=1e-12)
    return load_parameters(
        overrides={
            "arm.weight_N": mass * seg_params.gravity_mps2,
            "arm.com_distance_m": com,
            "arm.inertia_longitudinal_kgm2": float(inertia[1]),
            "arm.inertia_transverse_kgm2": float(inertia[0]),
            "load.mass_kg": seg_params.load_mass_kg,
            "load.distance_m": seg_params.load_distance_m,
        }
    )


def test_segmented_file_scales_de_leva_to_the_body(segmented):
    """The shipped file's arm is 4.94 % of body mass (de Leva, males) with three segments."""
    seg = segmented.segments
    body_mass = segmented.body_weight_N / segmented.gravity_mps2
    assert seg.mass_kg / body_mass == pytest.approx(0.0271 + 0.0162 + 0.0061, rel=1e-12)
    assert [s.name for s in seg.segments] == list(SEGMENT_NAMES)
    assert seg.segment("upper_arm").length_m == pytest.approx(0.1618 * 1.75, rel=1e-12)
    assert segmented.arm_mass_kg == pytest.approx(seg.mass_kg, rel=1e-12)


@pytest.mark.parametrize("name", ["slow-abduction-rotation", "fast-abduction"])
@pytest.mark.parametrize("load_kg", [0.0, 2.0])
def test_straight_elbow_equals_the_rigid_arm(segmented, name, load_kg):
    """With the elbow straight, the segmented arm gives the rigid arm's M, Q and reaction."""
    seg = _axisymmetric(segmented).with_overrides({"load.mass_kg": load_kg})
    rigid = _matched_rigid(seg)
    motion = builtin_motion(name, 60)
    res_seg = analyze(with_elbow(motion, 0.0), seg, formulation="euler")
    res_rig = analyze(motion, rigid, formulation="euler")
    scale = max(1.0, float(np.abs(res_rig.M).max()))
    assert np.abs(res_seg.M - res_rig.M).max() < 1e-9 * scale
    assert np.abs(res_seg.Q - res_rig.Q).max() < 1e-9 * scale
    np.testing.assert_allclose(res_seg.com_acceleration, res_rig.com_acceleration, atol=1e-9)
    # Same required moments -> same recruitment; the reaction from the chain's joint wrench.
    np.testing.assert_allclose(res_seg.F, res_rig.F, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(res_seg.R, res_rig.R, rtol=1e-6, atol=1e-6)


def _com_terms(params, elbow_deg):
    """Sum m_i r_i of the segments (+ load) in the humerus frame, elbow flexed [kg m]."""
    seg = params.segments
    upper, fore, hand = (seg.segment(n) for n in SEGMENT_NAMES)
    b = math.radians(elbow_deg)
    axis = np.array([math.sin(b), -math.cos(b), 0.0])  # the forearm's long axis (-y turned)
    elbow = np.array([0.0, -upper.length_m, 0.0])
    hand_com = elbow + (fore.length_m + hand.com_m) * axis
    return (
        upper.mass_kg * np.array([0.0, -upper.com_m, 0.0])
        + fore.mass_kg * (elbow + fore.com_m * axis)
        + (hand.mass_kg + params.load_mass_kg) * hand_com
    )


@pytest.mark.parametrize("load_kg", [0.0, 2.0])
def test_gravity_moment_at_90_deg_with_the_elbow_at_90_deg(segmented, load_kg):
    """At 90 deg of elevation, elbow at 90 deg: M = -(sum m_i r_i) x g, the closed form."""
    params = segmented.with_overrides({"load.mass_kg": load_kg})
    motion = with_elbow(static_pose(90.0), 90.0)
    res = analyze(motion, params)
    R = humerus_rotation(motion.q)[0]
    first_moment = R @ _com_terms(params, 90.0)  # fixed frame
    expected = -np.cross(first_moment, params.gravity_vector)  # what the muscles must provide
    assert np.abs(R @ res.M[0] - expected).max() < 1e-9 * np.abs(expected).max()
    # The forearm lies horizontal and its flexion axis is vertical: no elbow torque.
    assert np.abs(res.tau_elbow[0]).max() < 1e-9
    # Arm hanging, elbow at 90 deg: the elbow holds forearm and hand up.
    hang = analyze(with_elbow(static_pose(0.0), 90.0), params)
    fore, hand = params.segments.segment("forearm"), params.segments.segment("hand")
    lever = fore.mass_kg * fore.com_m + (hand.mass_kg + load_kg) * (fore.length_m + hand.com_m)
    assert hang.tau_elbow[0, 0] == pytest.approx(params.gravity_mps2 * lever, rel=1e-12)


def test_elbow_flexion_moves_the_centre_of_mass_up_the_arm(segmented):
    """Flexing the elbow at 90 deg of abduction lowers the elevation moment (a shorter lever)."""
    straight = analyze(with_elbow(static_pose(90.0), 0.0), segmented)
    flexed = analyze(with_elbow(static_pose(90.0), 90.0), segmented)
    assert abs(flexed.M[0, 0]) < abs(straight.M[0, 0])


def test_a_motion_without_elbow_angles_is_a_straight_elbow_with_a_note(segmented):
    """No elbow angles on a segmented arm: elbow straight, and the metadata says so."""
    motion = builtin_motion("slow-abduction", 20)
    bare, straight = analyze(motion, segmented), analyze(with_elbow(motion, 0.0), segmented)
    np.testing.assert_array_equal(bare.M, straight.M)
    assert any("no elbow angles" in note for note in bare.metadata()["arm_notes"])
    assert "tau_elbow_flexion_Nm" in bare.columns()
    assert "tau_elbow_flexion_Nm" not in analyze(motion).columns()


def _write_opensim_mot(path: Path, elbow_deg: float | None) -> None:
    """A .mot laid out as OpenSim 4 writes a MoBL-ARMS coordinates file (inDegrees=yes)."""
    t = np.linspace(0.0, 1.0, 101)
    cols = {"elv_angle": 0 * t, "shoulder_elv": 90.0 + 0 * t, "shoulder_rot": 0 * t}
    if elbow_deg is not None:
        cols |= {"elbow_flexion": elbow_deg + 0 * t, "pro_sup": 0 * t}
    header = [
        "Coordinates",
        "version=1",
        f"nRows={t.size}",
        f"nColumns={len(cols) + 1}",
        "inDegrees=yes",
        "",
        "Units are S.I. units (second, meters, Newtons, ...)",
        "If the header above contains a line with 'inDegrees', this indicates whether rotational"
        " values are in degrees (yes) or radians (no).",
        "",
        "endheader",
        "time\t" + "\t".join(cols),
    ]
    rows = [
        "\t".join(f"{v: .8f}" for v in (t[k], *(c[k] for c in cols.values())))
        for k in range(t.size)
    ]
    path.write_text("\n".join(header + rows) + "\n", encoding="utf-8")


def test_opensim_mot_with_elbow_flexion_changes_the_moment_as_the_closed_form_says(
    segmented, tmp_path
):
    """An OpenSim .mot's elbow_flexion column is read: M moves by the closed form's amount."""
    flexed_file, plain_file = tmp_path / "flexed.mot", tmp_path / "plain.mot"
    _write_opensim_mot(flexed_file, 60.0)
    _write_opensim_mot(plain_file, None)
    flexed, plain = read_motion_file(flexed_file), read_motion_file(plain_file)
    assert flexed.has_elbow and not plain.has_elbow
    assert "no elbow_flexion" in plain.metadata["elbow"]
    np.testing.assert_allclose(np.degrees(flexed.q_elbow[:, 0]), 60.0, atol=1e-9)
    res_f, res_p = analyze(flexed, segmented), analyze(plain, segmented)
    R = humerus_rotation(flexed.q[50])
    g = segmented.gravity_vector
    delta = -np.cross(R @ (_com_terms(segmented, 60.0) - _com_terms(segmented, 0.0)), g)
    assert np.abs(R @ (res_f.M[50] - res_p.M[50]) - delta).max() < 1e-6 * np.abs(delta).max()
    assert np.abs(delta).max() > 0.5  # a real change [N m]


def test_segments_and_arm_exclude_each_other(segmented):
    """A file with both [arm] and [segments] is refused, naming both."""
    raw = dict(segmented.raw)
    raw["arm"] = {"weight_N": 37.5}
    from shoulder_pin.model.parameters import parameters_from_dict

    with pytest.raises(ParameterError, match=r"\[arm\] and \[segments\]"):
        parameters_from_dict(raw)


def test_a_bad_segment_value_is_named(segmented):
    """An implausible fraction names its key."""
    with pytest.raises(ParameterError, match=r"segments\.forearm\.mass_fraction"):
        segmented.with_overrides({"segments.forearm.mass_fraction": 3.0})


def test_segmented_urdf_round_trips_and_rigid_urdf_is_refused_for_it(segmented, tmp_path):
    """The segmented URDF loads back; a rigid URDF with segmented parameters is refused."""
    path = tmp_path / "arm.urdf"
    path.write_text(urdf_string(segmented))
    arm = ArmModel(segmented, path)
    assert arm.n_distal == 2
    assert tuple(arm.euler_model.names)[-2:] == ("elbow_flexion", "pro_sup")
    rigid = tmp_path / "rigid.urdf"
    rigid.write_text(urdf_string(load_parameters()))
    with pytest.raises(ModelFileError, match="segmented"):
        ArmModel(segmented, rigid)


def test_rigid_only_methods_refuse_the_segmented_arm(segmented):
    """The rigid arm's shortcuts name ArmModel.dynamics on a segmented arm."""
    arm = ArmModel(segmented)
    with pytest.raises(ModelFileError, match="dynamics"):
        arm.generalized_forces(np.zeros(3), np.zeros(3), np.zeros(3))


def test_the_closed_form_twin_state_is_the_generic_one(segmented):
    """ArmModel.dynamics (YXY closed forms) equals the generic twin route, in both models."""
    import pinocchio as pin

    arm = ArmModel(segmented.with_overrides({"load.mass_kg": 1.5}))
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-1.5, 1.5, (5, 3)) for _ in range(3))
    dq, dqd, dqdd = (rng.uniform(-1.0, 1.0, (5, 2)) for _ in range(3))
    dyn = arm.dynamics(q, qd, qdd, (dq, dqd, dqdd), euler=True)
    data = arm.spherical_model.createData()
    for k in range(5):
        qe, ve, ae = (np.concatenate([x[k], y[k]]) for x, y in ((q, dq), (qd, dqd), (qdd, dqdd)))
        tau_twin = pin.rnea(arm.spherical_model, data, *arm.twin.twin_state(qe, ve, ae))
        scale = max(1.0, float(np.abs(tau_twin).max()))
        assert np.abs(tau_twin[:3] - dyn.M[k]).max() < 1e-9 * scale
        assert np.abs(tau_twin[3:] - dyn.tau_distal[k]).max() < 1e-9 * scale
        chain = pin.rnea(arm.euler_model, arm.euler_model.createData(), qe, ve, ae)
        assert np.abs(arm.twin.chain_forces(qe, tau_twin) - chain).max() < 1e-9 * scale
        assert np.abs(chain[:3] - dyn.Q[k]).max() < 1e-9 * scale
