"""Tests of shoulder_pin.io.motion_files: reading, mapping, smoothing, writing recorded motions."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from shoulder_pin.errors import MotionFileError, OutputExistsError
from shoulder_pin.io.csv_table import write_table_csv
from shoulder_pin.io.motion_files import (
    SmoothingOptions,
    read_motion_file,
)
from shoulder_pin.io.motion_writing import (
    example_recording_path,
    make_example_recording,
    motion_to_mobl_deg,
    write_motion_file,
)
from shoulder_pin.io.sidecar import read_sidecar
from shoulder_pin.io.storage import read_sto_table
from shoulder_pin.model.motion import Motion
from shoulder_pin.paper.movements import builtin_motion

EDGE = 10  # frames at each end counted as "ends" in the tolerances below


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _axis_rotation(axis: np.ndarray, a: float) -> np.ndarray:
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(a) * kx + (1 - math.cos(a)) * kx @ kx


@pytest.mark.parametrize("name", ["slow-abduction", "slow-abduction-rotation"])
def test_round_trip_of_builtin_motion_recovers_analytic_derivatives(
    tmp_path: Path, name: str
) -> None:
    """A built-in motion written as .mot and read back (default Savitzky-Golay) matches it.

    Tolerances (400 frames, dt = 18.4 ms, measured errors about 3x smaller): q within 1e-7 rad
    everywhere; qd within 1e-7 rad/s in the interior, 1e-5 rad/s at the 10 end frames; qdd within
    1e-4 rad/s^2 in the interior, 5e-4 rad/s^2 at the ends (peak |qdd| = 0.155 rad/s^2).
    """
    motion = builtin_motion(name, 400)
    path = write_motion_file(tmp_path / f"{name}.mot", motion)
    back = read_motion_file(path)
    np.testing.assert_array_equal(back.time_s, motion.time_s)
    inner = slice(EDGE, -EDGE)
    np.testing.assert_allclose(back.q, motion.q, rtol=0, atol=1e-7)
    np.testing.assert_allclose(back.qd[inner], motion.qd[inner], rtol=0, atol=1e-7)
    np.testing.assert_allclose(back.qd, motion.qd, rtol=0, atol=1e-5)
    np.testing.assert_allclose(back.qdd[inner], motion.qdd[inner], rtol=0, atol=1e-4)
    np.testing.assert_allclose(back.qdd, motion.qdd, rtol=0, atol=5e-4)
    assert back.metadata["smoothing"]["method"] == "savgol"
    assert back.metadata["resampled"] is False


def test_written_mot_has_opensim_header_and_mobl_columns(tmp_path: Path) -> None:
    """write_motion_file writes version/nRows/nColumns/inDegrees=yes and MoBL column names."""
    motion = builtin_motion("slow-abduction-rotation", 50)
    path = write_motion_file(tmp_path / "m.mot", motion)
    lines = path.read_text().splitlines()
    assert lines[:5] == ["slow-abduction-rotation", "version=1", "nRows=50", "nColumns=4",
                         "inDegrees=yes"]  # fmt: skip
    assert lines[lines.index("endheader") + 1] == "time\telv_angle\tshoulder_elv\tshoulder_rot"
    cols, _ = read_sto_table(path)
    np.testing.assert_allclose(cols["shoulder_elv"], -np.degrees(motion.q[:, 1]), atol=1e-12)
    assert cols["shoulder_elv"].max() == pytest.approx(150.0)
    with pytest.raises(OutputExistsError):
        write_motion_file(path, motion)


def test_mobl_mapping_reproduces_the_mobl_rotation() -> None:
    """Our R = Ry(phi) Rx(theta) Ry(psi) from the mapped angles equals MoBL-ARMS's rotation.

    MoBL-ARMS: R = R_e(elv_angle) R_x'(shoulder_elv) R_e(-elv_angle) R_r(shoulder_rot), with the
    axes of the model file (elv_angle and shoulder_rot ~ +y, shoulder_elv ~ -x), here idealized.
    """
    rng = np.random.default_rng(3)
    for _ in range(20):
        e, se, sr = np.radians(rng.uniform([-90, 0, -90], [130, 180, 20]))
        r_mobl = (
            _axis_rotation([0, 1, 0], e)
            @ _axis_rotation([-1, 0, 0], se)
            @ _axis_rotation([0, 1, 0], -e)
            @ _axis_rotation([0, 1, 0], sr)
        )
        phi, theta, psi = e, -se, sr - e
        np.testing.assert_allclose(_ry(phi) @ _rx(theta) @ _ry(psi), r_mobl, atol=1e-12)


def test_signs_elevation_is_lateral_and_positive_rotation_is_internal() -> None:
    """Elevation is lateral for theta < 0, and positive shoulder_rot (psi > 0) is internal.

    shoulder_elv > 0 in plane 0 swings the humerus (-y) laterally (+z); positive rotation about
    the humeral axis +y turns an anterior forearm medially (-z).
    """
    phi, theta, psi = 0.0, -math.radians(90), 0.0
    axis = _ry(phi) @ _rx(theta) @ _ry(psi) @ np.array([0.0, -1.0, 0.0])
    np.testing.assert_allclose(axis, [0, 0, 1], atol=1e-12)
    forearm = _ry(math.radians(30)) @ np.array([1.0, 0.0, 0.0])  # arm at the side
    assert forearm[2] < 0


def test_plane_offset_and_rotation_coupling_round_trip(tmp_path: Path) -> None:
    """With a plane offset and phi != 0, write then read gives q back (within 1e-12 rad).

    The columns follow elv_angle = phi + offset, shoulder_rot = psi + elv_angle.
    """
    n = 60
    t = np.linspace(0, 3, n)
    q = np.column_stack([0.3 * np.sin(t), -1.0 * t / 3, -0.2 * t / 3])
    zeros = np.zeros_like(q)
    motion = Motion("m", t, q, zeros, zeros)
    cols = motion_to_mobl_deg(motion, plane_offset_deg=30.0)
    np.testing.assert_allclose(np.radians(cols["elv_angle"]), q[:, 0] + math.radians(30))
    np.testing.assert_allclose(np.radians(cols["shoulder_rot"]), q[:, 2] + q[:, 0] + math.pi / 6)
    path = write_motion_file(tmp_path / "o.mot", motion, plane_offset_deg=30.0)
    back = read_motion_file(path, plane_offset_deg=30.0, smoothing=SmoothingOptions(method="none"))
    np.testing.assert_allclose(back.q, q, atol=1e-12)


def test_csv_with_custom_columns_deg_suffix_and_missing_plane(tmp_path: Path) -> None:
    """A CSV with time_s, *_deg columns and '-' for the plane reads in degrees, with plane 0.

    q is within 2e-5 rad of the curve (the Savitzky-Golay bias on this curvature is 7e-6 rad).
    """
    t = np.linspace(0, 2, 101)
    elev = 60 * (1 - np.cos(np.pi * t / 2))
    rot = -10 * t
    path = write_table_csv(tmp_path / "r.csv", {"time_s": t, "elev_deg": elev, "rot_deg": rot})
    motion = read_motion_file(path, columns=("-", "elev_deg", "rot_deg"))
    np.testing.assert_allclose(motion.q[:, 0], 0.0)
    np.testing.assert_allclose(motion.q[:, 1], -np.radians(elev), atol=2e-5)
    np.testing.assert_allclose(motion.q[:, 2], np.radians(rot), atol=1e-12)
    assert motion.metadata["units_source"] == "column names"
    assert motion.metadata["zero_columns"] == ["plane"]


def test_default_columns_missing_plane_and_rotation_read_as_zero(tmp_path: Path) -> None:
    """A .mot with only shoulder_elv reads phi = psi = 0 and says so in the metadata."""
    path = tmp_path / "e.mot"
    rows = "\n".join(f"{0.01 * i}\t{i * 0.5}" for i in range(40))
    path.write_text(
        f"e\nnRows=40\nnColumns=2\ninDegrees=yes\nendheader\ntime\tshoulder_elv\n{rows}\n"
    )
    motion = read_motion_file(path)
    assert motion.metadata["zero_columns"] == ["plane", "rotation"]
    np.testing.assert_allclose(motion.q[:, [0, 2]], 0.0)
    np.testing.assert_allclose(motion.qd[:, 1], -np.radians(50.0), rtol=1e-9)


def test_non_uniform_time_is_resampled_and_reported(tmp_path: Path) -> None:
    """Non-uniform times are resampled onto a uniform grid, and the metadata says so.

    The grid uses the median step; a smooth curve survives: q within 1e-5 rad, qd within
    1e-3 rad/s in the interior.
    """
    rng = np.random.default_rng(1)
    t = np.sort(np.concatenate([[0.0, 4.0], rng.uniform(0, 4, 300)]))
    elev = 40 * np.sin(t / 2)
    path = tmp_path / "nu.sto"
    body = "\n".join(f"{float(a)!r}\t{float(b)!r}" for a, b in zip(t, elev, strict=True))
    path.write_text(f"nu\ninDegrees=yes\nendheader\ntime\tshoulder_elv\n{body}\n")
    motion = read_motion_file(path)
    assert motion.metadata["resampled"] is True
    assert motion.metadata["resampling"]["reason"] == "non-uniform time steps"
    dt = np.diff(motion.time_s)
    np.testing.assert_allclose(dt, dt[0], rtol=1e-9)
    truth = -np.radians(40 * np.sin(motion.time_s / 2))
    truth_d = -np.radians(20 * np.cos(motion.time_s / 2))
    inner = slice(EDGE, -EDGE)
    np.testing.assert_allclose(motion.q[inner, 1], truth[inner], atol=1e-5)
    np.testing.assert_allclose(motion.qd[inner, 1], truth_d[inner], atol=1e-3)


def test_example_recording_is_what_the_generator_writes_now(tmp_path: Path) -> None:
    """The shipped example .mot equals make_example_recording() written afresh (regenerable)."""
    shipped = example_recording_path()
    assert shipped.is_file()
    fresh = write_motion_file(tmp_path / "fresh.mot", make_example_recording())
    cols_a, head_a = read_sto_table(shipped)
    cols_b, head_b = read_sto_table(fresh)
    assert list(cols_a) == list(cols_b)
    for label in cols_a:
        np.testing.assert_allclose(cols_a[label], cols_b[label], rtol=1e-13, atol=1e-12)
    assert head_a.pop("metadata_file") == f"{shipped.name}.json"
    assert head_b.pop("metadata_file") == "fresh.mot.json"
    assert head_a == head_b
    assert "deterministic noise" in head_a["motion_note"]
    assert read_sidecar(shipped)["metadata"] == read_sidecar(fresh)["metadata"]


def test_smoothing_the_example_recovers_the_underlying_curve() -> None:
    """Reading the noisy example recovers the derivatives of the smooth curve behind it.

    With +-0.1 deg noise at 100 Hz: qd within 0.05 rad/s and qdd within 0.5 rad/s^2 in the
    interior (peaks 2.0 rad/s and 3.0 rad/s^2).
    """
    truth = make_example_recording()
    motion = read_motion_file(example_recording_path())
    inner = slice(25, -25)
    assert np.abs(motion.qd - truth.qd)[inner].max() < 0.05
    assert np.abs(motion.qdd - truth.qdd)[inner].max() < 0.5


def test_spline_smoothing_option_is_recorded(tmp_path: Path) -> None:
    """The smoothing-spline method runs and its settings are recorded in the metadata."""
    path = write_motion_file(tmp_path / "s.mot", builtin_motion("slow-abduction", 100))
    motion = read_motion_file(path, smoothing=SmoothingOptions(method="spline", lam=1e-6))
    assert motion.metadata["smoothing"]["method"] == "spline"
    assert motion.metadata["smoothing"]["lam"] == 1e-6


def _mot(rows: str, header: str = "inDegrees=yes\n") -> str:
    return (
        f"trial\nversion=1\n{header}endheader\ntime\telv_angle\tshoulder_elv\tshoulder_rot\n{rows}"
    )


_GOOD_ROWS = "".join(f"{0.01 * i:.2f}\t0\t{i}\t0\n" for i in range(30))


@pytest.mark.parametrize(
    ("suffix", "text", "fragment"),
    [
        (".mot", "", "empty"),
        (".mot", "trial\nnRows=2\ntime\tshoulder_elv\n0\t1\n", "endheader"),
        (".mot", _mot("0\t0\t1\n"), "line 6: 3 fields, expected 4"),
        (".mot", _mot("0\t0\tx1\t0\n"), "line 6, column 'shoulder_elv' (field 3): 'x1'"),
        (".mot", _mot("0\t0\t1\t0\n0\t0\t2\t0\n"), "line 7: time 0 s does not increase"),
        (".mot", _mot("0\t0\tnan\t0\n"), "line 6, column 'shoulder_elv'"),
        (".mot", _mot("0\t0\t1\tinf\n"), "line 6, column 'shoulder_rot'"),
        (".mot", _mot("0\t0\t1\t0\n0.01\t0\t2\t0\n"), "needs at least 25 frames"),
        (".mot", _mot(_GOOD_ROWS, "inDegrees=no\n"), "values look like degrees"),
        (".mot", _mot(_GOOD_ROWS, ""), "inDegrees"),
        (".sto", "t\ninDegrees=yes\nendheader\ntime\tfoo\tbar\n0\t1\t2\n", "shoulder_elv"),
        (".csv", "time,shoulder_elv\n0,1\n", "--degrees or --radians"),
        (".csv", "t,shoulder_elv_deg\n0,1\n", "'time' or 'time_s'"),
    ],
)
def test_bad_motion_files_name_the_file_line_and_column(
    tmp_path: Path, suffix: str, text: str, fragment: str
) -> None:
    """Every bad motion file raises MotionFileError naming the file and the line/column at fault."""
    path = tmp_path / f"bad{suffix}"
    path.write_text(text)
    with pytest.raises(MotionFileError) as info:
        read_motion_file(path)
    message = str(info.value)
    assert str(path) in message
    assert fragment in message, message


def test_missing_column_lists_the_available_ones(tmp_path: Path) -> None:
    """An explicitly named column that is absent is an error listing the file's columns."""
    path = tmp_path / "m.mot"
    path.write_text(_mot(_GOOD_ROWS))
    with pytest.raises(MotionFileError, match="time, elv_angle, shoulder_elv, shoulder_rot"):
        read_motion_file(path, columns=("elv_angle", "elevation", "shoulder_rot"))


def test_missing_file_and_unknown_suffix(tmp_path: Path) -> None:
    """A missing file and an unknown extension are MotionFileErrors naming the file."""
    with pytest.raises(MotionFileError, match="not found"):
        read_motion_file(tmp_path / "absent.mot")
    other = tmp_path / "m.txt"
    other.write_text("x")
    with pytest.raises(MotionFileError, match="unknown motion file type"):
        read_motion_file(other)


def test_explicit_degrees_override_and_radians_files(tmp_path: Path) -> None:
    """degrees=False reads a header-less file as radians; degrees=True scales by pi/180."""
    rows = "".join(f"{0.01 * i:.2f}\t0\t{0.02 * i}\t0\n" for i in range(30))
    path = tmp_path / "r.mot"
    path.write_text(_mot(rows, ""))
    rad = read_motion_file(path, degrees=False)
    deg = read_motion_file(path, degrees=True)
    np.testing.assert_allclose(deg.q, rad.q * math.pi / 180, atol=1e-15)
    assert rad.metadata["units_source"] == "argument"


@pytest.mark.parametrize(
    ("name", "q_tol_Nm", "f_tol_N"),
    [
        ("slow-abduction", 1e-4, 1e-2),
        ("slow-abduction-rotation", 1e-4, 1e-2),
        ("fast-abduction", 0.5, 12.0),  # 0.73 s movement: the 0.25 s smoothing window shows
    ],
)
def test_round_trip_gives_the_analytic_dynamics(tmp_path, name, q_tol_Nm, f_tol_N):
    """A movement written as .mot and read back gives the analytic Q and forces.

    Within q_tol_Nm of the analytic Q and f_tol_N of its forces, same status on every frame.
    """
    from shoulder_pin.pipeline import analyze

    motion = builtin_motion(name, 400)
    path = tmp_path / f"{name}.mot"
    write_motion_file(path, motion)
    recorded = read_motion_file(path)
    a, b = analyze(motion), analyze(recorded)
    assert np.max(np.abs(a.Q - b.Q)) < q_tol_Nm
    assert np.max(np.abs(a.F - b.F)) < f_tol_N
    assert np.array_equal(a.status, b.status)


def test_motion_from_angles_differentiates_a_known_curve():
    """Motion.from_angles of theta = -A sin(w t) gives qd and qdd within 1 % of the analytic."""
    from shoulder_pin.model.motion import Motion

    t = np.linspace(0.0, 2.0, 401)
    A, w = 1.2, 1.5  # [rad], [rad/s]
    zero = np.zeros_like(t)
    m = Motion.from_angles(t, zero, -A * np.sin(w * t), zero)
    inner = slice(40, -40)  # away from the smoother's edges
    scale = A * w * w
    assert np.allclose(m.q[inner, 1], -A * np.sin(w * t[inner]), atol=1e-3 * A)
    assert np.allclose(m.qd[inner, 1], -A * w * np.cos(w * t[inner]), atol=1e-2 * A * w)
    assert np.allclose(m.qdd[inner, 1], A * w * w * np.sin(w * t[inner]), atol=1e-2 * scale)
    assert m.metadata["smoothing"]["method"] == "savgol"


def test_motion_from_mobl_equals_reading_the_same_mot_file(tmp_path):
    """Motion.from_mobl maps MoBL-ARMS coordinates exactly as read_motion_file does for a .mot."""
    from shoulder_pin.model.motion import Motion

    t = np.linspace(0.0, 1.5, 151)
    elv, up, rot = 30.0 + 5.0 * t, 100.0 * t**2, -10.0 * t
    path = tmp_path / "m.mot"
    rows = "".join(
        f"{float(a)!r}\t{float(b)!r}\t{float(c)!r}\t{float(d)!r}\n"
        for a, b, c, d in zip(t, elv, up, rot, strict=True)
    )
    path.write_text(
        "m\nversion=1\nnRows=151\nnColumns=4\ninDegrees=yes\nendheader\n"
        "time\telv_angle\tshoulder_elv\tshoulder_rot\n" + rows
    )
    read = read_motion_file(path, plane_offset_deg=30.0)
    made = Motion.from_mobl(t, elv, up, rot, plane_offset_deg=30.0)
    for a, b in ((read.q, made.q), (read.qd, made.qd), (read.qdd, made.qdd)):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))


def test_motion_from_angles_names_bad_input():
    """Arrays of different lengths or time that does not increase are MotionErrors."""
    from shoulder_pin.errors import MotionError
    from shoulder_pin.model.motion import Motion

    with pytest.raises(MotionError, match="one length"):
        Motion.from_angles([0.0, 1.0, 2.0], [0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(MotionError, match="strictly increasing"):
        Motion.from_angles([0.0, 0.0, 1.0], [0.0] * 3, [0.0] * 3, [0.0] * 3)
