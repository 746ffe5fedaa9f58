"""Bad input of every kind ends in a specific ShoulderPinError naming the fault; nothing is lost.

Parameter files, overrides, motions, motion files and command-line arguments: each bad input
raises the specific subclass of :class:`~shoulder_pin.errors.ShoulderPinError` whose message names
the file, key, muscle, frame or flag at fault. The CLI turns them into one line on stderr and exit
code 2 (3 for infeasible frames under ``--strict``). Outputs are checked before anything is
written, and a writer that fails part-way leaves neither a partial file nor a temporary one.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from shoulder_pin import errors
from shoulder_pin.cli import main
from shoulder_pin.errors import (
    InfeasibleRecruitmentError,
    MotionError,
    MotionFileError,
    OutputError,
    OutputExistsError,
    ParameterError,
    ShoulderPinError,
)
from shoulder_pin.io.atomic import atomic_writer
from shoulder_pin.io.csv_table import read_table_csv, write_table_csv
from shoulder_pin.io.motion_files import read_motion_file
from shoulder_pin.io.motion_writing import write_motion_file
from shoulder_pin.io.storage import write_sto
from shoulder_pin.model.motion import Motion
from shoulder_pin.model.parameters import default_parameters_path, load_parameters, parse_override
from shoulder_pin.paper.movements import builtin_motion, cosine_abduction, static_pose
from shoulder_pin.pipeline import analyze

DEFAULT_TOML = default_parameters_path().read_text(encoding="utf-8")


def _listing(directory: Path) -> list[str]:
    """Every name in ``directory``, hidden temporary files included."""
    return sorted(p.name for p in directory.iterdir()) if directory.exists() else []


def _edit(old: str, new: str) -> str:
    assert DEFAULT_TOML.count(old) == 1, old
    return DEFAULT_TOML.replace(old, new)


# --------------------------------------------------------------------------------------------
# Parameter files
# --------------------------------------------------------------------------------------------

BAD_PARAMETER_FILES = [
    pytest.param(
        _edit("weight_N = 37.5", "weight_N = = 37.5"), r"not valid TOML.*line 19", id="toml-syntax"
    ),
    pytest.param(
        _edit("weight_N = 750.0", "weight_N = 750.0\nweight_N = 700.0"),
        r"not valid TOML.*line 31",
        id="toml-duplicate-key",
    ),
    pytest.param(
        _edit("weight_N = 37.5", 'weight_N = "37.5"'),
        r"arm\.weight_N = '37\.5': must be a number",
        id="string-for-number",
    ),
    pytest.param(
        _edit("weight_N = 750.0", "weight_N = true"),
        r"body\.weight_N = True: must be a number",
        id="bool-for-number",
    ),
    pytest.param(
        DEFAULT_TOML + "\n[extras]\nx = 1\n",
        r"unknown parameter key\(s\) 'extras' \(sections allowed at the top level: arm,",
        id="unknown-section",
    ),
    pytest.param(
        _edit("pcsa_cm2 = 5.0", "pcsa_cm2 = 5.0\npcsa_mm2 = 500.0"),
        r"unknown parameter key\(s\) 'muscles\.SS\.pcsa_mm2' \(allowed in \[muscles\.SS\]:",
        id="unknown-muscle-key",
    ),
    pytest.param(
        DEFAULT_TOML + "\n[muscles.TM]\npcsa_cm2 = 3.0\n",
        r"missing parameter\(s\) 'muscles\.TM\.origin_mm', 'muscles\.TM\.insertion_mm',"
        r" 'muscles\.TM\.wrap_radius_mm' \(a muscle needs",
        id="incomplete-muscle",
    ),
    pytest.param(
        DEFAULT_TOML[: DEFAULT_TOML.index("[muscles.MD]")] + "[muscles]\n",
        r"\[muscles\] defines no muscle",
        id="no-muscle",
    ),
    pytest.param(
        DEFAULT_TOML + "\n[muscles.MD]\npcsa_cm2 = 3.0\n",
        r"not valid TOML: Cannot declare \('muscles', 'MD'\) twice",
        id="duplicate-muscle",
    ),
    pytest.param(
        DEFAULT_TOML.replace("[muscles.AD]", "[muscles.md]"),
        r"\[muscles\.md\]: duplicate muscle name \(same as \[muscles\.MD\] up to case\)",
        id="duplicate-muscle-case",
    ),
    pytest.param(
        DEFAULT_TOML.replace("[muscles.AD]", '[muscles."anterior deltoid"]'),
        r"\[muscles\.anterior deltoid\]: muscle name 'anterior deltoid' must be a letter",
        id="bad-muscle-name",
    ),
    pytest.param(
        _edit("wrap_radius_mm = 26.0", "wrap_radius_mm = 26.0\nwrap_centre_mm = [20.0, 0.0, 0.0]"),
        r"muscles\.SS\.insertion_mm = \[26\.0, 0\.0, 7\.0\]: 9\.22 mm from the centre of its"
        r" wrapping sphere, muscles\.SS\.wrap_centre_mm = \[20\.0, 0\.0, 0\.0\], inside",
        id="insertion-inside-off-centre-sphere",
    ),
    pytest.param(
        _edit("wrap_radius_mm = 26.0", "wrap_radius_mm = 26.0\nwrap_centre_mm = [0.3, 0.0]"),
        r"muscles\.SS\.wrap_centre_mm = \[0\.3, 0\.0\]: must be a list of three numbers",
        id="bad-sphere-centre",
    ),
    pytest.param(
        _edit("f_min_N = 0.0 ", "# f_min_N = 0.0 "),
        r"missing parameter 'recruitment\.f_min_N' \(a number in N, plausible range \[0, 1000\]\)",
        id="missing-key",
    ),
    pytest.param(
        _edit("pcsa_cm2 = 5.0", "pcsa_cm2 = 0.0"),
        r"muscles\.SS\.pcsa_cm2 = 0 cm\^2: out of the plausible range \[0\.1, 200\]",
        id="zero-pcsa",
    ),
    pytest.param(
        _edit("pcsa_cm2 = 5.0", "pcsa_cm2 = -5.0"),
        r"muscles\.SS\.pcsa_cm2 = -5 cm\^2: out of the plausible range",
        id="negative-pcsa",
    ),
    pytest.param(
        _edit("wrap_radius_mm = 26.0", "wrap_radius_mm = -26.0"),
        r"muscles\.SS\.wrap_radius_mm = -26 mm: out of the plausible range \[1, 200\] mm",
        id="negative-radius",
    ),
    pytest.param(
        _edit("origin_mm = [2.0, 0.0, 33.0]", "origin_mm = [2.0, 0.0, 25.0]"),
        r"muscles\.MD\.origin_mm = \[2\.0, 0\.0, 25\.0\]: 25\.1 mm from the joint centre, inside"
        r" its wrapping sphere of radius muscles\.MD\.wrap_radius_mm = 30 mm",
        id="origin-inside-sphere",
    ),
    pytest.param(
        _edit("insertion_mm = [5.0, 21.0, 5.0]", "insertion_mm = [5.0, 15.0, 5.0]"),
        r"muscles\.SC\.insertion_mm = \[5\.0, 15\.0, 5\.0\]: 16\.6 mm .* inside its wrapping"
        r" sphere of radius muscles\.SC\.wrap_radius_mm = 22 mm",
        id="insertion-inside-sphere",
    ),
    pytest.param(
        _edit("origin_mm = [-81.0, 0.0, 25.0]", "origin_mm = [-0.081, 0.0, 0.025]"),
        r"muscles\.SS\.origin_mm = .*outside \[1, 1000\] mm \(millimetres are declared; were"
        r" metres written\?\)",
        id="point-in-metres",
    ),
    pytest.param(
        _edit("wrap_radius_mm = 26.0", "wrap_radius_mm = 0.026"),
        r"muscles\.SS\.wrap_radius_mm = 0\.026 mm: out of the plausible range \[1, 200\] mm"
        r" \(check the unit\)",
        id="radius-in-metres",
    ),
    pytest.param(
        _edit("com_distance_m = 0.32", "com_distance_m = 320.0"),
        r"arm\.com_distance_m = 320 m: out of the plausible range \[0\.01, 1\.5\] m",
        id="distance-in-mm",
    ),
    pytest.param(
        _edit("weight_N = 750.0", "weight_N = nan"),
        r"body\.weight_N = nan: must be finite",
        id="nan-number",
    ),
    pytest.param(
        _edit("origin_mm = [2.0, 0.0, 33.0]", "origin_mm = [2.0, inf, 33.0]"),
        r"muscles\.MD\.origin_mm = \[2\.0, inf, 33\.0\]: must be finite",
        id="infinite-point",
    ),
    pytest.param(
        _edit("origin_mm = [2.0, 0.0, 33.0]", "origin_mm = [2.0, 33.0]"),
        r"muscles\.MD\.origin_mm = \[2\.0, 33\.0\]: must be a list of three numbers",
        id="point-with-two-numbers",
    ),
    pytest.param(
        _edit('cost_weighting = "stress"', 'cost_weighting = "energy"'),
        r"recruitment\.cost_weighting = 'energy': must be 'stress' or 'force_per_pcsa' or 'force'",
        id="unknown-choice",
    ),
    pytest.param(
        _edit("f_min_N = 0.0 ", "f_min_N = 300.0 "),
        r"recruitment\.f_min_N = 300 N: must be below the smallest F_max = 200 N",
        id="f-min-above-f-max",
    ),
]


@pytest.mark.parametrize(("text", "pattern"), BAD_PARAMETER_FILES)
def test_bad_parameter_file_names_file_and_key(tmp_path: Path, text: str, pattern: str) -> None:
    """A bad parameter file raises ParameterError naming the file, the key and what is valid."""
    path = tmp_path / "model.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError, match=pattern) as info:
        load_parameters(path)
    assert str(info.value).startswith(f"{path}: ")


def test_parameter_file_not_utf8_or_missing(tmp_path: Path) -> None:
    """A binary file or a missing file is a ParameterError naming it (not a UnicodeDecodeError)."""
    binary = tmp_path / "model.toml"
    binary.write_bytes(b"\xff\xfe[arm]\n")
    with pytest.raises(ParameterError, match=rf"{binary}: not a UTF-8 text file \(byte 0"):
        load_parameters(binary)
    with pytest.raises(ParameterError, match=r"nope\.toml: cannot read parameter file"):
        load_parameters(tmp_path / "nope.toml")


def test_override_error_is_not_blamed_on_the_file(tmp_path: Path) -> None:
    """A good file with a bad override: the message names the override, not the file."""
    path = tmp_path / "model.toml"
    path.write_text(DEFAULT_TOML, encoding="utf-8")
    with pytest.raises(ParameterError) as info:
        load_parameters(path, {"rhythm.scapular_ratio": 1.5})
    msg = str(info.value)
    assert str(path) not in msg
    assert msg.startswith("with the override(s) of rhythm.scapular_ratio: rhythm.scapular_ratio")


# --------------------------------------------------------------------------------------------
# Overrides
# --------------------------------------------------------------------------------------------

BAD_OVERRIDES = [
    pytest.param("rhythm.ratio=0.5", r"unknown parameter key 'rhythm\.ratio'", id="unknown-key"),
    pytest.param(
        "shoulder.k=1",
        r"unknown parameter key 'shoulder\.k': no section 'shoulder' \(sections: arm,",
        id="unknown-section",
    ),
    pytest.param(
        "muscles.XX.pcsa_cm2=3",
        r"no section 'muscles\.XX' \(sections: AD, IS, MD, PD, SC, SS\)",
        id="unknown-muscle",
    ),
    pytest.param(
        "arm.weight_N.value=3",
        r"'arm\.weight_N' is a value, not a section",
        id="key-under-a-value",
    ),
    pytest.param(
        "arm.weight_N=heavy",
        r"override\(s\) of arm\.weight_N: arm\.weight_N = 'heavy': must be a number",
        id="string-value",
    ),
    pytest.param("arm.weight_N=", r"arm\.weight_N = '': must be a number", id="empty-value"),
    pytest.param(
        "arm.weight_N=" + "9" * 400,
        r"arm\.weight_N = an integer of 400 digits: too large",
        id="huge-integer",
    ),
    pytest.param(
        "rhythm.scapular_ratio=1.5",
        r"rhythm\.scapular_ratio = 1\.5: out of the range \[0, 0\.95\]",
        id="out-of-range",
    ),
    pytest.param("arm=3", r"\[arm\] must be a table of keys, got 3", id="section-replaced"),
    pytest.param(
        "muscles.SC.wrap_radius_mm=50",
        r"muscles\.SC\.insertion_mm = \[5\.0, 21\.0, 5\.0\]: .* inside its wrapping sphere",
        id="radius-swallows-insertion",
    ),
    pytest.param(
        "muscles.MD.origin_mm=[1, 2]",
        r"muscles\.MD\.origin_mm = \[1, 2\]: must be a list of three numbers",
        id="short-list",
    ),
    pytest.param(
        "recruitment.cost_weighting=3",
        r"recruitment\.cost_weighting = 3: must be 'stress'",
        id="number-for-string",
    ),
]


@pytest.mark.parametrize(("text", "pattern"), BAD_OVERRIDES)
def test_bad_override_names_the_key(params, text: str, pattern: str) -> None:
    """KEY=VALUE overrides with a nonexistent key or a bad value raise ParameterError naming it."""
    with pytest.raises(ParameterError, match=pattern):
        params.with_overrides(dict([parse_override(text)]))


def test_override_without_equals_sign() -> None:
    """An override without '=' says what the syntax is."""
    with pytest.raises(ParameterError, match=r"'rhythm\.scapular_ratio' is not KEY=VALUE"):
        parse_override("rhythm.scapular_ratio")


# --------------------------------------------------------------------------------------------
# Motions
# --------------------------------------------------------------------------------------------


def _motion(n: int = 6, **change) -> dict:
    t = np.linspace(0.0, 1.0, n)
    q = np.zeros((n, 3))
    q[:, 1] = -np.linspace(0.1, 1.0, n)
    fields = {"name": "m", "time_s": t, "q": q, "qd": np.zeros((n, 3)), "qdd": np.zeros((n, 3))}
    for key, (frame, col, value) in change.items():
        a = np.array(fields[key], dtype=float)
        if a.ndim == 1:
            a[frame] = value
        else:
            a[frame, col] = value
        fields[key] = a
    return fields


BAD_MOTIONS = [
    pytest.param(_motion(q=(3, 1, np.nan)), r"q is not finite at frame 3", id="nan-angle"),
    pytest.param(_motion(qdd=(2, 0, np.inf)), r"qdd is not finite at frame 2", id="inf-accel"),
    pytest.param(
        _motion(time_s=(2, None, 0.1)),
        r"time is not strictly increasing at frame 2",
        id="time-goes-back",
    ),
    pytest.param(
        _motion(time_s=(4, None, 0.6)),
        r"time is not strictly increasing at frame 4 \(t = 0\.6 s then 0\.6 s\)",
        id="time-repeats",
    ),
    pytest.param(
        _motion(q=(5, 1, -90.0)),
        r"theta = -90 rad at frame 5 is beyond \+-2 pi \(degrees given where radians",
        id="degrees-as-radians",
    ),
]


@pytest.mark.parametrize(("fields", "pattern"), BAD_MOTIONS)
def test_bad_motion_names_the_frame(fields: dict, pattern: str) -> None:
    """A non-finite or out-of-range angle or a non-increasing time: MotionError naming the frame."""
    with pytest.raises(MotionError, match=rf"motion 'm': .*{pattern}"):
        Motion(**fields)


def test_absurd_velocities_are_an_error_not_nan_results(params) -> None:
    """Finite angles with velocities so large the moments overflow: MotionError naming the frame.

    Before, analyze returned NaN/inf joint reactions, flagged only as 'infeasible'.
    """
    f = _motion(4)
    f["qd"] = np.zeros((4, 3))
    f["qd"][2] = 1e160
    with pytest.raises(
        MotionError, match=r"motion 'm': the joint moments are not finite at frame 2"
    ):
        analyze(Motion(**f), params)


@pytest.mark.parametrize(
    ("call", "error", "pattern"),
    [
        pytest.param(
            lambda p: analyze(static_pose(30.0), p, formulation="lagrange"),
            ParameterError,
            r"formulation 'lagrange': must be one of body, euler",
            id="unknown-formulation",
        ),
        pytest.param(
            lambda p: builtin_motion("slow-abductoin"),
            MotionError,
            r"unknown movement 'slow-abductoin': choose one of slow-abduction,",
            id="unknown-movement",
        ),
        pytest.param(
            lambda p: cosine_abduction(20.0, max_elevation_deg=200.0),
            MotionError,
            r"max_elevation_deg = 200: must be in \(0, 180\]",
            id="elevation-beyond-180",
        ),
        pytest.param(
            lambda p: cosine_abduction(0.0),
            MotionError,
            r"period_s = 0: must be > 0",
            id="zero-period",
        ),
    ],
)
def test_bad_analysis_arguments(params, call, error, pattern) -> None:
    """Bad arguments to the pipeline raise the specific ShoulderPinError subclass, named."""
    with pytest.raises(error, match=pattern):
        call(params)


def _mot(rows: list[tuple[float, str]], degrees: str = "yes") -> str:
    body = "".join(f"{t:.3f}\t{v}\n" for t, v in rows)
    return f"trial\ninDegrees={degrees}\nendheader\ntime\tshoulder_elv\n{body}"


_GOOD_ROWS = [(0.01 * i, f"{2.0 * i:g}") for i in range(60)]


def _rows(k: int, t: float | None = None, v: str | None = None) -> list[tuple[float, str]]:
    rows = list(_GOOD_ROWS)
    rows[k] = (rows[k][0] if t is None else t, rows[k][1] if v is None else v)
    return rows


BAD_MOTION_FILES = [
    pytest.param(
        "trial.mot",
        _mot(_rows(7, v="nan")),
        r"line 12, column 'shoulder_elv' \(field 2\): 'nan' is not a finite value",
        id="mot-nan-angle",
    ),
    pytest.param(
        "trial.mot",
        _mot(_rows(9, t=0.05)),
        r"line 14: time 0\.05 s does not increase \(line 13 has 0\.08 s\)",
        id="mot-time-goes-back",
    ),
    pytest.param(
        "trial.mot",
        _mot(_GOOD_ROWS, degrees="no"),
        r"line 9, column 'shoulder_elv': 8 rad: values look like degrees",
        id="mot-degrees-declared-radians",
    ),
    pytest.param(
        "trial.mot",
        _mot(_rows(20, v="400")),
        r"line 25, column 'shoulder_elv': 400 deg: beyond \+-360 deg",
        id="mot-beyond-360-deg",
    ),
    pytest.param(
        "trial.mot",
        _mot(_rows(3, v="12,5")),
        r"line 8, column 'shoulder_elv' \(field 2\): '12,5' is not a number",
        id="mot-decimal-comma",
    ),
    pytest.param(
        "trial.csv",
        "time,shoulder_elv\n0,1\n0.01,2\n",
        r"trial\.csv: a CSV file does not say its angle unit; give --degrees or --radians",
        id="csv-no-unit",
    ),
    pytest.param(
        "trial.csv",
        "time,elevation_deg\n0,1\n",
        r"no column 'shoulder_elv' for the elevation angle \(line 1 has the columns: time,",
        id="csv-missing-column",
    ),
]


@pytest.mark.parametrize(("name", "text", "pattern"), BAD_MOTION_FILES)
def test_bad_motion_file_names_file_line_and_column(
    tmp_path: Path, name: str, text: str, pattern: str
) -> None:
    """A bad recorded motion raises MotionFileError naming the file and the line or column."""
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    with pytest.raises(MotionFileError, match=pattern) as info:
        read_motion_file(path)
    assert str(path) in str(info.value)


def test_binary_motion_file(tmp_path: Path) -> None:
    """A motion file that is not text is a MotionFileError naming it."""
    path = tmp_path / "trial.mot"
    path.write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(MotionFileError, match=rf"{path}: not a UTF-8 text file"):
        read_motion_file(path)


# --------------------------------------------------------------------------------------------
# The command line: ShoulderPinErrors -> one line on stderr, exit 2
# --------------------------------------------------------------------------------------------


def _run(capsys, argv: list[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _cli_files(tmp_path: Path) -> dict[str, str]:
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text(_edit("weight_N = 37.5", "weight_N = = 37.5"), encoding="utf-8")
    nan_mot = tmp_path / "nan.mot"
    nan_mot.write_text(_mot(_rows(7, v="nan")), encoding="utf-8")
    good_mot = tmp_path / "good.mot"
    good_mot.write_text(_mot(_GOOD_ROWS), encoding="utf-8")
    a_file = tmp_path / "a_file"
    a_file.write_text("not a directory")
    (tmp_path / "exists").mkdir()
    (tmp_path / "exists" / "slow-abduction.results.csv").write_text("old")
    return {
        "BAD_TOML": str(bad_toml),
        "NAN_MOT": str(nan_mot),
        "GOOD_MOT": str(good_mot),
        "A_FILE": str(a_file),
        "EXISTS": str(tmp_path / "exists"),
        "OUT": str(tmp_path / "out"),
    }


CLI_ERRORS = [
    pytest.param(
        ["simulate", "slow-abductoin", "--out", "OUT"],
        r"unknown movement 'slow-abductoin': choose one of",
        id="cli-unknown-movement",
    ),
    pytest.param(
        ["simulate", "OUT/missing.mot", "--out", "OUT"],
        r"missing\.mot: file not found",
        id="cli-missing-motion-file",
    ),
    pytest.param(
        ["simulate", "NAN_MOT", "--out", "OUT"],
        r"nan\.mot, line 12, column 'shoulder_elv' \(field 2\): 'nan' is not a finite value",
        id="cli-nan-in-motion-file",
    ),
    pytest.param(
        ["simulate", "GOOD_MOT", "--columns", "a,b", "--out", "OUT"],
        r"--columns 'a,b': give three names PLANE,ELEVATION,ROTATION",
        id="cli-two-columns",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--params", "BAD_TOML", "--out", "OUT"],
        r"bad\.toml: not valid TOML: .*line 19",
        id="cli-toml-syntax",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--params", "OUT/none.toml", "--out", "OUT"],
        r"none\.toml: cannot read parameter file",
        id="cli-missing-params",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--set", "rhythm.scapular_ratio", "--out", "OUT"],
        r"'rhythm\.scapular_ratio' is not KEY=VALUE",
        id="cli-set-without-value",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--set", "rhythm.ratio=0.5", "--out", "OUT"],
        r"unknown parameter key 'rhythm\.ratio'",
        id="cli-set-unknown-key",
    ),
    pytest.param(
        ["moment-arms", "--set", "muscles.MD.pcsa_cm2=-3", "--out", "OUT"],
        r"muscles\.MD\.pcsa_cm2 = -3 cm\^2: out of the plausible range",
        id="cli-set-bad-value",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--frames", "20", "--load-kg", "300", "--out", "OUT"],
        r"--load-kg 300: .*load\.mass_kg = 300 kg: out of the plausible range \[0, 200\] kg",
        id="cli-load-too-heavy",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--load-distance", "5", "--out", "OUT"],
        r"--load-distance 5: .*load\.distance_m = 5 m: out of the plausible range",
        id="cli-load-too-far",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--frames", "20", "--out", "EXISTS"],
        r"slow-abduction\.results\.csv: the output file exists already; use --force",
        id="cli-output-exists",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--frames", "20", "--out", "A_FILE/sub"],
        r"slow-abduction\.results\.csv: cannot write the output file: .*a_file is a file,"
        " not a directory",
        id="cli-out-under-a-file",
    ),
]


@pytest.mark.parametrize(("argv", "pattern"), CLI_ERRORS)
def test_cli_error_is_one_line_and_exit_2(tmp_path: Path, capsys, argv, pattern) -> None:
    """A ShoulderPinError in the CLI: exit 2, one line 'shoulder-pin: error: ...', no traceback."""
    files = _cli_files(tmp_path)
    argv = [_subst(a, files) for a in argv]
    code, _, err = _run(capsys, argv)
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("shoulder-pin: error: ")
    assert re.search(pattern, lines[0]), lines[0]
    assert not (tmp_path / "out").exists() or _listing(tmp_path / "out") == []


def _subst(arg: str, files: dict[str, str]) -> str:
    for key, value in files.items():
        if arg == key or arg.startswith(key + "/"):
            return value + arg[len(key) :]
    return arg


def test_cli_debug_shows_the_traceback(capsys) -> None:
    """--debug lets the ShoulderPinError propagate (the traceback is shown)."""
    with pytest.raises(errors.MotionError, match="unknown movement"):
        main(["--debug", "simulate", "no-such-movement"])


# --------------------------------------------------------------------------------------------
# The command line: argparse-level mistakes -> usage + one error line naming the flag, exit 2
# --------------------------------------------------------------------------------------------

CLI_USAGE_ERRORS = [
    pytest.param(
        ["simulate", "slow-abduction", "--frames", "0"],
        "--frames: 0: must be an integer >= 2",
        id="frames-0",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--frames", "-5"],
        "--frames: -5: must be an integer >= 2",
        id="frames-neg",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--frames", "ten"],
        "--frames: 'ten' is not an integer",
        id="frames-text",
    ),
    pytest.param(
        ["reproduce", "--frames", "1"],
        "--frames: 1: must be an integer >= 2",
        id="reproduce-frames-1",
    ),
    pytest.param(
        ["reproduce", "--sensitivity-frames", "0"],
        "--sensitivity-frames: 0: must be",
        id="sensitivity-0",
    ),
    pytest.param(
        ["moment-arms", "--step", "0"],
        "--step: 0: must be a number in (0, 90]",
        id="step-0",
    ),
    pytest.param(
        ["moment-arms", "--step", "nan"],
        "--step: nan: must be a number in (0, 90]",
        id="step-nan",
    ),
    pytest.param(
        ["moment-arms", "--step", "120"],
        "--step: 120: must be a number in (0, 90]",
        id="step-120",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--load-kg", "-1"],
        "--load-kg: -1: must be a finite number >= 0",
        id="load-neg",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--load-kg", "inf"],
        "--load-kg: inf: must be a finite number >= 0",
        id="load-inf",
    ),
    pytest.param(
        ["simulate", "slow-abduction", "--load-distance", "0"],
        "--load-distance: 0: must be a finite number > 0",
        id="distance-0",
    ),
    pytest.param(
        ["simulate", "x.mot", "--window-s", "0"],
        "--window-s: 0: must be a finite number > 0",
        id="window-0",
    ),
    pytest.param(
        ["simulate", "x.mot", "--polyorder", "1"],
        "--polyorder: 1: must be an integer in [2, 6]",
        id="polyorder-1",
    ),
    pytest.param(
        ["simulate", "x.mot", "--plane-offset-deg", "nan"],
        "--plane-offset-deg: nan: must be a finite number",
        id="offset-nan",
    ),
    pytest.param(
        ["simulate", "x.mot", "--smoothing", "kalman"],
        "--smoothing: invalid choice: 'kalman'",
        id="smoothing-choice",
    ),
    pytest.param(
        ["simulate", "x.mot", "--degrees", "--radians"],
        "--radians: not allowed with argument --degrees",
        id="units-both",
    ),
    pytest.param(
        ["simulatte", "slow-abduction"],
        "invalid choice: 'simulatte'",
        id="unknown-subcommand",
    ),
]


@pytest.mark.parametrize(("argv", "fragment"), CLI_USAGE_ERRORS)
def test_cli_usage_error_names_the_flag(capsys, argv, fragment) -> None:
    """Bad flag values are refused before any work: exit 2, usage, one error line with the flag."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    _, err = capsys.readouterr()
    assert info.value.code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert lines[0].startswith("usage: shoulder-pin")
    assert lines[-1].startswith("shoulder-pin") and ": error: " in lines[-1]
    assert fragment in lines[-1], lines[-1]


# --------------------------------------------------------------------------------------------
# Infeasible recruitment: completes, flags every frame, counts them, says so; strict -> error
# --------------------------------------------------------------------------------------------


def test_heavy_load_completes_flags_frames_and_exits_3_when_strict(tmp_path: Path, capsys):
    """20 kg in the hand: the run completes; every infeasible frame has its residual in the CSV.

    The summary line counts them, stderr names the frames and the elevation range, and --strict
    turns that into exit code 3 (the CSV is still written).
    """
    argv = ["simulate", "slow-abduction", "--frames", "30", "--load-kg", "20"]
    code, out, err = _run(capsys, [*argv, "--out", str(tmp_path / "a")])
    assert code == 0
    cols, _ = read_table_csv(tmp_path / "a" / "slow-abduction.results.csv")
    bad = cols["status"] == "infeasible"
    assert bad.sum() > 0 and set(cols["status"]) == {"solved", "infeasible"}
    assert np.all(cols["residual_Nm"][bad] > 1e-3) and np.all(cols["residual_Nm"][~bad] < 1e-6)
    assert np.all(np.isfinite(cols["R_bw_pct"]))
    n_bad = int(bad.sum())
    first = int(np.flatnonzero(bad)[0])
    assert f"{30 - n_bad} solved, {n_bad} infeasible of 30 frames" in out
    assert "(an infeasible frame; solved frames:" in out
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith(
        f"shoulder-pin: warning: slow-abduction: {n_bad} of 30 frames infeasible"
        f" (frames {first}-29, elevation "
    )
    assert "status 'infeasible'" in lines[0] and "residual_Nm" in lines[0]
    code, _, err = _run(capsys, [*argv, "--out", str(tmp_path / "b"), "--strict"])
    assert code == 3
    assert "exit code 3 (--strict)" in err
    assert (tmp_path / "b" / "slow-abduction.results.csv").exists()


def test_analyze_strict_raises_naming_frames(params) -> None:
    """analyze(strict=True) raises InfeasibleRecruitmentError listing the frames and residuals."""
    heavy = params.with_overrides({"load.mass_kg": 20.0})
    motion = builtin_motion("slow-abduction", 30)
    res = analyze(motion, heavy)
    bad = np.flatnonzero(res.status != "solved")
    assert res.summary().infeasible_frames == ((int(bad[0]), 29),)
    with pytest.raises(InfeasibleRecruitmentError) as info:
        analyze(motion, heavy, strict=True)
    exc = info.value
    assert exc.frames == bad.tolist()
    assert exc.residual_Nm == pytest.approx(res.recruitment.residual_norm_Nm[bad])
    assert f"{bad.size} of 30 frames not solved, {bad.size} infeasible (frames {bad[0]}-29," in (
        str(exc)
    )
    assert isinstance(exc, ShoulderPinError)
    ok = analyze(motion, params, strict=True)  # nothing to complain about: returns
    assert np.all(ok.status == "solved")


# --------------------------------------------------------------------------------------------
# Outputs: refused up front, never half-written
# --------------------------------------------------------------------------------------------


def test_simulate_refuses_before_writing_anything(tmp_path: Path, capsys) -> None:
    """With the .sto present and the .csv not, simulate --sto writes nothing (not even the CSV)."""
    (tmp_path / "slow-abduction.results.sto").write_text("old")
    code, out, err = _run(
        capsys, ["simulate", "slow-abduction", "--frames", "20", "--sto", "--out", str(tmp_path)]
    )
    assert code == 2 and "nothing was written" in err
    assert "simulating" not in out  # refused before computing
    assert _listing(tmp_path) == ["slow-abduction.results.sto"]
    assert (tmp_path / "slow-abduction.results.sto").read_text() == "old"


def test_moment_arms_refuses_before_writing_anything(tmp_path: Path, capsys) -> None:
    """An existing moment_arms.png: moment-arms writes no CSV either."""
    (tmp_path / "moment_arms.png").write_bytes(b"old")
    code, _, err = _run(capsys, ["moment-arms", "--step", "10", "--out", str(tmp_path)])
    assert code == 2 and "moment_arms.png: the output file exists already" in err
    assert _listing(tmp_path) == ["moment_arms.png"]


def test_reproduce_refuses_before_computing(tmp_path: Path) -> None:
    """Reproducing with summary.json present: OutputExistsError at once, nothing written."""
    from shoulder_pin.paper.reproduction import output_paths, reproduce

    names = [p.name for p in output_paths(tmp_path)]
    assert names[-2:] == ["report.md", "summary.json"] and "forces.png" in names
    (tmp_path / "summary.json").write_text("{}")
    (tmp_path / "forces.png").write_bytes(b"old")
    with pytest.raises(OutputExistsError, match=r"2 output files exist already: .*forces\.png"):
        reproduce(tmp_path, n_frames=20, sensitivity_frames=20)
    assert _listing(tmp_path) == ["forces.png", "summary.json"]


def _fail_fsync(monkeypatch) -> None:
    """Make the last step of every atomic write fail, after the data went to the temp file."""
    import shoulder_pin.io.atomic as atomic

    def broken(fd: int) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", broken)


def _plot_forces(path: Path) -> None:
    from shoulder_pin.viz.plots import plot_forces

    plot_forces({"static": analyze(static_pose(45.0), load_parameters())}, path)


WRITERS = [
    pytest.param(
        lambda p: write_table_csv(p, {"x": np.arange(1000.0)}, metadata={"a": 1}), id="csv"
    ),
    pytest.param(
        lambda p: write_sto(p, {"time": np.arange(100.0)}, name="t", in_degrees=False), id="sto"
    ),
    pytest.param(lambda p: write_motion_file(p, builtin_motion("slow-abduction", 20)), id="mot"),
    pytest.param(_plot_forces, id="png"),
]


@pytest.mark.parametrize("write", WRITERS)
def test_writer_failing_midway_leaves_nothing(tmp_path: Path, monkeypatch, write) -> None:
    """Every writer goes through atomic_writer: a failure after part of the data leaves no file.

    The failure (disk full at the sync) is an OutputError naming the file, and no temporary
    file is left in the directory.
    """
    _fail_fsync(monkeypatch)
    target = tmp_path / "out.file"
    with pytest.raises(OutputError, match=rf"{target}: cannot write the output file: No space"):
        write(target)
    assert _listing(tmp_path) == []


def test_interrupted_write_keeps_the_old_file(tmp_path: Path) -> None:
    """Interrupted (Ctrl-C) half-way through a forced overwrite: the old content stays."""
    target = tmp_path / "results.csv"
    target.write_text("old results\n")
    with pytest.raises(KeyboardInterrupt), atomic_writer(target, force=True) as f:
        f.write("time_s,F\n0.0,1.0\n")
        f.flush()
        raise KeyboardInterrupt
    assert target.read_text() == "old results\n"
    assert _listing(tmp_path) == ["results.csv"]


def test_cli_write_failure_leaves_no_partial_output(tmp_path: Path, capsys, monkeypatch) -> None:
    """A write failing inside the CLI: one-line error, exit 2, no output, no temp file."""
    _fail_fsync(monkeypatch)
    code, _, err = _run(capsys, ["moment-arms", "--step", "30", "--out", str(tmp_path)])
    assert code == 2
    assert err.strip().splitlines() == [
        f"shoulder-pin: error: {tmp_path / 'moment_arms.csv'}: cannot write the output file:"
        " No space left on device"
    ]
    assert _listing(tmp_path) == []


def test_atomic_writer_under_a_file_is_an_output_error(tmp_path: Path) -> None:
    """A target whose parent is a file: OutputError (was NotADirectoryError with a traceback)."""
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match=r"output file: .*f is a file, not a directory"):
        write_table_csv(tmp_path / "f" / "t.csv", {"x": [1.0]})
    with pytest.raises(OutputError, match="it is a directory"):
        write_table_csv(tmp_path, {"x": [1.0]}, force=True)
    assert issubclass(OutputExistsError, OutputError) and issubclass(OutputError, OSError)


def test_motion_file_flags_on_a_builtin_movement_are_an_error(tmp_path, capsys):
    """--columns/--degrees with a built-in movement exit 2 naming the flag (not ignored)."""
    from shoulder_pin.cli import main

    code = main(["simulate", "slow-abduction", "--degrees", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "--degrees applies to motion files" in err


@pytest.mark.parametrize(
    ("motion", "params", "error", "match"),
    [
        ("slow-abduction", None, "MotionError", "motion must be a Motion, not str"),
        (None, "params.toml", "ParameterError", "params must be ModelParameters"),
    ],
)
def test_analyze_rejects_wrong_types(motion, params, error, match):
    """analyze() given a name or a path where an object belongs says what it needs."""
    import shoulder_pin as sp

    m = sp.builtin_motion("slow-abduction", 5) if motion is None else motion
    with pytest.raises(getattr(sp, error), match=match):
        sp.analyze(m, params)
