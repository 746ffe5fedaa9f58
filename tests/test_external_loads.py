"""External loads: forces at a point of a segment and moments, through RNEA's external forces."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shoulder_pin import analyze, builtin_motion, load_parameters, static_pose
from shoulder_pin.errors import MotionFileError, ParameterError
from shoulder_pin.io.external_loads import opensim_body, read_external_loads
from shoulder_pin.io.storage import write_sto
from shoulder_pin.model.arm import ArmModel, load_point_m
from shoulder_pin.model.external_loads import ExternalLoad, segment_frames, weight_in_hand
from shoulder_pin.model.kinematics import body_acceleration, body_velocity, humerus_rotation
from shoulder_pin.model.motion import with_elbow
from shoulder_pin.pipeline import analyze_chunks

SEGMENTED = Path(__file__).resolve().parents[1] / "shoulder_pin" / "data" / "segmented_arm.toml"
POSES = [(0.0, 0.0, 0.0), (45.0, 0.0, 0.0), (90.0, 30.0, -20.0), (140.0, -20.0, 35.0)]


@pytest.fixture(scope="module", params=["rigid", "segmented"])
def params(request):
    return load_parameters(None if request.param == "rigid" else SEGMENTED)


@pytest.mark.parametrize("pose", POSES)
def test_two_kg_as_a_force_at_the_hand_equals_load_kg_2_at_rest(params, pose):
    """A 2 kg weight given as an external force at the hand equals --load-kg 2 (static)."""
    motion = static_pose(*pose)
    if params.segments is not None:
        motion = with_elbow(motion, 35.0, 10.0)
    as_force = analyze(motion, params, loads=[weight_in_hand(2.0, params.gravity_mps2)])
    as_mass = analyze(motion, params.with_overrides({"load.mass_kg": 2.0}))
    assert np.abs(as_force.M - as_mass.M).max() < 1e-9
    np.testing.assert_allclose(as_force.R, as_mass.R, rtol=1e-9, atol=1e-9)


def test_load_kg_differs_from_the_force_by_the_mass_inertia_only():
    """In motion, --load-kg 2 minus the 2 kg force is the point mass's r x m a (rigid arm)."""
    params = load_parameters()
    motion = builtin_motion("slow-abduction-rotation", 40)
    motion_fast = builtin_motion("fast-abduction", 40)
    for mo in (motion, motion_fast):
        as_force = analyze(mo, params, loads=[weight_in_hand(2.0, params.gravity_mps2)])
        as_mass = analyze(mo, params.with_overrides({"load.mass_kg": 2.0}))
        r = load_point_m(params)
        w, dw = body_velocity(mo.q, mo.qd), body_acceleration(mo.q, mo.qd, mo.qdd)
        a = np.cross(dw, r) + np.cross(w, np.cross(w, r))  # the point's acceleration, body axes
        inertial = 2.0 * np.cross(r, a)
        scale = np.abs(as_mass.M).max()
        assert np.abs(as_mass.M - as_force.M - inertial).max() < 1e-9 * scale
        assert np.abs(inertial).max() > 1e-3  # the check has something to check


def test_a_point_in_ground_equals_the_same_point_in_the_body(params):
    """A force at the grip given in fixed-frame coordinates acts as the default point does."""
    motion = static_pose(70.0, 20.0, -30.0)
    if params.segments is not None:
        motion = with_elbow(motion, 50.0, 0.0)
    arm = ArmModel(params)
    _, R, origin, _, grip = segment_frames(arm, motion.q, motion.q_elbow)["hand"]
    grip_ground = origin[0] + R[0] @ grip
    force = np.array([3.0, -20.0, 5.0])
    a = analyze(motion, params, loads=[ExternalLoad(force)])
    b = analyze(motion, params, loads=[ExternalLoad(force, grip_ground, point_frame="ground")])
    assert np.abs(a.M - b.M).max() < 1e-12 * np.abs(a.M).max()


def test_a_pure_torque_adds_its_opposite_to_the_shoulder_moment():
    """A moment tau on the humerus lowers the required shoulder moment by R^T tau."""
    params = load_parameters()
    motion = static_pose(60.0, 10.0, 5.0)
    tau = np.array([1.0, -2.0, 0.5])
    base = analyze(motion, params)
    loaded = analyze(
        motion, params, loads=[ExternalLoad(np.zeros(3), torque_Nm=tau, body="humerus")]
    )
    R = humerus_rotation(motion.q)[0]
    np.testing.assert_allclose(loaded.M[0], base.M[0] - R.T @ tau, atol=1e-12)


def test_per_frame_loads_are_cut_with_the_chunks(params):
    """analyze_chunks with a per-frame load gives the frames of one analyze call."""
    motion = builtin_motion("slow-abduction", 30)
    t = motion.time_s
    load = ExternalLoad(np.column_stack([np.sin(t), -10 - t, 0 * t]), body="humerus")
    whole = analyze(motion, params, loads=[load])
    parts = list(analyze_chunks(motion, params, chunk_frames=7, loads=[load]))
    np.testing.assert_allclose(np.concatenate([p.M for p in parts]), whole.M, atol=1e-12)


def test_a_forearm_load_needs_the_segmented_arm():
    """A load on the forearm of the rigid arm is refused, naming the forearm."""
    with pytest.raises(ParameterError, match="forearm"):
        analyze(static_pose(30.0), loads=[ExternalLoad(np.ones(3), body="forearm")])


def test_a_load_of_another_length_is_refused():
    """A per-frame load with the wrong number of frames names the load and both lengths."""
    with pytest.raises(ParameterError, match="5 frames"):
        analyze(builtin_motion("slow-abduction", 10), loads=[ExternalLoad(np.ones((5, 3)))])


def _write_loads(tmp_path: Path, t: np.ndarray, fy: np.ndarray) -> Path:
    cols = {
        "time": t,
        "hand_force_vx": 0 * t,
        "hand_force_vy": fy,
        "hand_force_vz": 0 * t,
        "hand_force_px": 0 * t,
        "hand_force_py": -0.0684 + 0 * t,
        "hand_force_pz": 0 * t,
        "hand_torque_x": 0 * t,
        "hand_torque_y": 0 * t,
        "hand_torque_z": 0 * t,
    }
    return write_sto(tmp_path / "hand.mot", cols, name="hand", in_degrees=False)


def test_opensim_external_loads_xml_is_read_and_interpolated(tmp_path):
    """An ExternalLoads .xml's force is read from its datafile and interpolated on the motion."""
    t = np.linspace(0.0, 2.0, 21)
    _write_loads(tmp_path, t, -10.0 * t)
    xml = tmp_path / "loads.xml"
    xml.write_text(
        """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <ExternalLoads name="loads">
    <objects>
      <ExternalForce name="carry">
        <applied_to_body>hand_r</applied_to_body>
        <force_expressed_in_body>ground</force_expressed_in_body>
        <point_expressed_in_body>hand_r</point_expressed_in_body>
        <force_identifier>hand_force_v</force_identifier>
        <point_identifier>hand_force_p</point_identifier>
        <torque_identifier>hand_torque_</torque_identifier>
        <data_source_name>Unassigned</data_source_name>
      </ExternalForce>
    </objects>
    <groups />
    <datafile>hand.mot</datafile>
  </ExternalLoads>
</OpenSimDocument>
""",
        encoding="utf-8",
    )
    motion_t = np.linspace(0.05, 1.95, 7)
    (load,) = read_external_loads(xml, motion_t)
    assert load.body == "hand" and load.point_frame == "body" and load.name == "carry"
    np.testing.assert_allclose(load.force_N[:, 1], -10.0 * motion_t, atol=1e-12)
    np.testing.assert_allclose(load.point_m[:, 1], -0.0684, atol=1e-12)
    (bare,) = read_external_loads(tmp_path / "hand.mot", motion_t)
    np.testing.assert_allclose(bare.force_N, load.force_N)
    with pytest.raises(MotionFileError, match="cover"):
        read_external_loads(xml, np.linspace(0.0, 3.0, 4))


def test_opensim_body_names_map_onto_our_segments():
    """MoBL-ARMS body names (with or without a side) map onto humerus, forearm and hand."""
    assert opensim_body("humerus_r") == "humerus"
    assert opensim_body("r_ulna") == "forearm" and opensim_body("radius") == "forearm"
    assert opensim_body("hand") == "hand" and opensim_body("thorax") is None


def test_shipped_carry_example_is_what_the_generator_writes_now(tmp_path):
    """data/example_carry.mot and the hand-load files equal write_example_carry() afresh."""
    from shoulder_pin.io.example_carry import DATA, write_example_carry

    for fresh in write_example_carry(tmp_path):
        assert fresh.read_text() == (DATA / fresh.name).read_text(), fresh.name


def test_cli_runs_the_segmented_arm_with_an_external_loads_file(tmp_path, capsys):
    """The CLI with --params segmented_arm.toml --loads X.xml writes and notes the elbow torque."""
    from shoulder_pin.cli import main
    from shoulder_pin.io.csv_table import read_table_csv
    from shoulder_pin.io.example_carry import DATA
    from shoulder_pin.io.motion_files import read_motion_file

    motion_file, xml = DATA / "example_carry.mot", DATA / "example_hand_load.xml"
    args = ["simulate", str(motion_file), "--params", str(SEGMENTED), "--loads", str(xml)]
    assert main([*args, "--out", str(tmp_path)]) == 0
    assert "do not cross the elbow" in capsys.readouterr().out
    cols, _ = read_table_csv(tmp_path / "example_carry.results.csv")
    motion = read_motion_file(motion_file)
    res = analyze(motion, load_parameters(SEGMENTED), loads=read_external_loads(xml, motion.time_s))
    np.testing.assert_allclose(cols["tau_elbow_flexion_Nm"], res.tau_elbow[:, 0], rtol=1e-12)
    np.testing.assert_allclose(cols["elbow_flexion_deg"][-1], 70.0, atol=0.5)


def test_cli_elbow_flag_needs_the_segmented_arm(tmp_path, capsys):
    """--elbow-deg on the paper's rigid arm is one clear error (exit 2)."""
    from shoulder_pin.cli import main

    assert main(["simulate", "slow-abduction", "--elbow-deg", "90", "--out", str(tmp_path)]) == 2
    assert "segmented arm" in capsys.readouterr().err


def test_cli_load_distance_on_the_segmented_arm_says_where_the_load_is(tmp_path, capsys):
    """--load-distance with the segmented arm is one error naming the hand's centre of mass."""
    from shoulder_pin.cli import main

    args = ["simulate", "slow-abduction", "--params", str(SEGMENTED), "--load-distance", "0.5"]
    assert main([*args, "--out", str(tmp_path)]) == 2
    assert "hand's centre of mass" in capsys.readouterr().err
