"""A careless user's data is never lost: each test is a user's action and the outcome they get.

Inputs are never written over; a run's files appear together or not at all, whenever it is
interrupted; two runs into one directory never mix (issue 13).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shoulder_pin.cli import main
from shoulder_pin.io.csv_table import read_table_csv
from shoulder_pin.io.motion_writing import write_motion_file
from shoulder_pin.io.storage import read_sto_table
from shoulder_pin.paper.movements import builtin_motion

ROOT = Path(__file__).resolve().parents[1]


def _checksums(directory: Path) -> dict[str, str]:
    """Every file below ``directory`` (hidden ones too) -> its SHA-256."""
    return {
        str(p.relative_to(directory)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(directory.rglob("*"))
        if p.is_file()
    }


def _start(argv: list[str], cwd: Path) -> subprocess.Popen:
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path}
    return subprocess.Popen(
        [sys.executable, "-u", "-m", "shoulder_pin", *argv],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(proc: subprocess.Popen, text: str) -> None:
    """Read the process's stdout until a line contains ``text`` (it has started computing)."""
    assert proc.stdout is not None
    for line in proc.stdout:
        if text in line:
            return
    raise AssertionError(f"the process ended without printing {text!r}: {proc.stderr.read()}")


# --------------------------------------------------------------------------------------------
# 1. simulate never writes over its input
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".csv", ".sto", ".mot"])
def test_simulating_a_recording_in_its_own_directory_keeps_it(tmp_path, capsys, suffix) -> None:
    """`simulate trial.X --out <its directory> --sto --force`: the recording is unchanged."""
    trial = tmp_path / f"trial{suffix}"
    write_motion_file(trial, builtin_motion("slow-abduction", 40))
    if suffix == ".csv":  # a CSV recording in degrees, as a user would export it
        cols, _ = read_sto_table(trial)
        trial.write_text(
            "time,elv_angle,shoulder_elv,shoulder_rot\n"
            + "".join(
                f"{t},{a},{b},{c}\n"
                for t, a, b, c in zip(
                    cols["time"],
                    cols["elv_angle"],
                    cols["shoulder_elv"],
                    cols["shoulder_rot"],
                    strict=True,
                )
            )
        )
    before = _checksums(tmp_path)
    argv = ["simulate", str(trial), "--out", str(tmp_path), "--sto", "--force"]
    if suffix == ".csv":
        argv.append("--degrees")
    assert main(argv) == 0
    assert main(argv) == 0  # again, over its own results
    after = _checksums(tmp_path)
    assert after[trial.name] == before[trial.name]
    results = ["trial.results.csv", "trial.results.sto"]
    assert sorted(after) == sorted([*before, *results, *(f"{r}.json" for r in results)])
    cols, _ = read_table_csv(tmp_path / "trial.results.csv")
    assert cols["time_s"].size == 40
    assert "wrote" in capsys.readouterr().out


def test_a_parameter_file_is_never_an_output(tmp_path, capsys) -> None:
    """`--params` naming the very file simulate would write: refused, the file unchanged."""
    from shoulder_pin.model.parameters import default_parameters_path

    params = tmp_path / "slow-abduction.results.csv"
    params.write_bytes(Path(default_parameters_path()).read_bytes())
    before = _checksums(tmp_path)
    argv = ["simulate", "slow-abduction", "--frames", "10", "--params", str(params)]
    code = main([*argv, "--out", str(tmp_path), "--force"])
    assert code == 2
    assert "is an input of this run" in capsys.readouterr().err
    assert _checksums(tmp_path) == before


# --------------------------------------------------------------------------------------------
# 2. a run's set of files is atomic
# --------------------------------------------------------------------------------------------

FRAMES = 1200
SIMULATE = ["simulate", "slow-abduction", "--frames", str(FRAMES), "--chunk-frames", "100"]


def _run_files(out: Path) -> tuple[float, float]:
    """The load [kg] recorded in the CSV's and in the .sto's metadata (both must be whole)."""
    cols, meta = read_table_csv(out / "slow-abduction.results.csv")
    assert cols["time_s"].size == FRAMES
    sto, header = read_sto_table(out / "slow-abduction.results.sto")
    assert sto["time"].size == FRAMES
    assert header["metadata_file"] == "slow-abduction.results.sto.json"
    sto_params = json.loads((out / header["metadata_file"]).read_text())["metadata"]["parameters"]
    return meta["parameters"]["load.mass_kg"], sto_params["load.mass_kg"]


def test_a_ctrl_c_caught_in_a_callback_still_stops_the_run(capsys) -> None:
    """A Ctrl-C raised in a finalizer reaches the main flow, and nothing is printed.

    CI once saw one land in an import lock's weakref callback: Python printed "Exception ignored"
    with a traceback, and the run went on.
    """
    from shoulder_pin.cli.messages import redelivered_interrupts

    class Finalizer:
        def __del__(self):
            raise KeyboardInterrupt

    previous = sys.unraisablehook
    deadline = time.monotonic() + 60.0
    with pytest.raises(KeyboardInterrupt), redelivered_interrupts():
        Finalizer()  # dropped at once: __del__ raises where nothing can catch it
        while time.monotonic() < deadline:  # the interrupt raised again arrives here
            pass
    assert time.monotonic() < deadline
    assert "Exception ignored" not in capsys.readouterr().err
    assert sys.unraisablehook is previous  # the hook is put back


@pytest.mark.parametrize("delay_s", [0.0, 0.7, 2.0, 4.0])
def test_ctrl_c_at_any_moment_leaves_the_old_files_or_the_new_ones(tmp_path, delay_s) -> None:
    """SIGINT during `simulate --sto --force` over an earlier run: old files or new, never a mix.

    The earlier run had no load, the new one 1 kg: afterwards both files say the same load, and
    either every file is byte for byte the old one, or the run completed. Nothing else is left.
    """
    out = tmp_path / "out"
    assert main([*SIMULATE, "--sto", "--out", str(out)]) == 0
    before = _checksums(out)
    proc = _start([*SIMULATE, "--sto", "--force", "--load-kg", "1", "--out", str(out)], tmp_path)
    _wait_for(proc, "simulating")
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    after = _checksums(out)
    assert "Traceback" not in err
    if after == before:
        assert proc.returncode == 130 and "interrupted" in err
    else:
        assert sorted(after) == sorted(before)  # the same files, nothing stale or hidden
        assert _run_files(out) == (1.0, 1.0)


def test_two_runs_into_one_directory_never_mix(tmp_path, capsys) -> None:
    """A second run into a directory another run is writing: refused at once; the first's files."""
    out = tmp_path / "out"
    first = _start([*SIMULATE, "--sto", "--load-kg", "1", "--out", str(out)], tmp_path)
    _wait_for(first, "simulating")
    code = main([*SIMULATE, "--sto", "--force", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "another shoulder-pin run is writing into this directory" in err
    assert first.wait(timeout=300) == 0
    assert _run_files(out) == (1.0, 1.0)
    tables = ["slow-abduction.results.csv", "slow-abduction.results.sto"]
    assert sorted(_checksums(out)) == sorted([*tables, *(f"{t}.json" for t in tables)])


def test_a_read_only_output_directory_is_reported_before_computing(tmp_path, capsys) -> None:
    """`--out` a read-only directory: exit 2 naming it, before any computation."""
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        pytest.skip("root writes into read-only directories (see test_output_set for the logic)")
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o555)
    try:
        code = main(["simulate", "slow-abduction", "--frames", "10", "--out", str(out)])
    finally:
        out.chmod(0o755)
    captured = capsys.readouterr()
    assert code == 2 and f"{out}: cannot write into the output directory" in captured.err
    assert "simulating" not in captured.out
    assert np.asarray(list(out.iterdir())).size == 0


REPRODUCE = ["reproduce", "--frames", "12", "--sensitivity-frames", "4"]


def _reproduce_state(out: Path) -> dict:
    """summary.json of a reproduction, checked whole: every table has the summary's frames."""
    summary = json.loads((out / "summary.json").read_text())
    for name in ("slow-abduction", "fast-abduction"):
        cols, _ = read_table_csv(out / f"{name}.csv")
        assert cols["time_s"].size == summary["parameters"]["n_frames"]
    return summary


@pytest.mark.parametrize("after", ["[ 2]", "figures"])
def test_ctrl_c_during_reproduce_leaves_the_old_reproduction(tmp_path, after) -> None:
    """Ctrl-C during `reproduce --force` over an earlier one: every file is the earlier one's."""
    out = tmp_path / "out"
    assert main([*REPRODUCE, "--out", str(out)]) == 0
    before = _checksums(out)
    proc = _start([*REPRODUCE, "--frames", "16", "--force", "--out", str(out)], tmp_path)
    _wait_for(proc, after)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    after_sums = _checksums(out)
    assert "Traceback" not in err
    if after_sums != before:  # it had finished: then everything is the new run's
        assert sorted(after_sums) == sorted(before)
        assert _reproduce_state(out)["parameters"]["n_frames"] == 16
    else:
        assert proc.returncode == 130


def test_two_reproductions_into_one_directory_never_mix(tmp_path, capsys) -> None:
    """`reproduce --force` while another writes the same directory: refused; one run's files."""
    out = tmp_path / "out"
    first = _start([*REPRODUCE, "--frames", "16", "--out", str(out)], tmp_path)
    _wait_for(first, "[ 1]")
    code = main([*REPRODUCE, "--force", "--set", "body.weight_N=700", "--out", str(out)])
    assert code == 2 and "another shoulder-pin run is writing into" in capsys.readouterr().err
    assert first.wait(timeout=300) == 0
    summary = _reproduce_state(out)
    assert summary["parameters"]["n_frames"] == 16
    assert summary["parameters"]["body.weight_N"] != 700


def test_reproduce_without_matplotlib_leaves_no_stale_figure(tmp_path, capsys, monkeypatch):
    """`reproduce --force` without matplotlib over a run with figures: the old figures go.

    The report then says it has no figures instead of listing the old ones.
    """
    import importlib.util

    out = tmp_path / "out"
    assert main([*REPRODUCE, "--out", str(out)]) == 0
    assert (out / "forces.png").exists()
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else real(name)
    )
    assert main([*REPRODUCE, "--force", "--out", str(out)]) == 0
    assert not list(out.glob("*.png"))
    report = (out / "report.md").read_text()
    assert "No figures" in report and "forces.png" not in report
    assert "no figures" in capsys.readouterr().out


# --------------------------------------------------------------------------------------------
# 3. no traceback on any input the CLI accepts
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "extra",
    [
        ["--frames", "2", "--sensitivity-frames", "2"],
        ["--frames", "12", "--sensitivity-frames", "2", "--set", "recruitment.fick_k_N_per_cm2=8"],
    ],
    ids=["frames-2", "fick-k-8"],
)
def test_reproduce_on_few_frames_or_weak_muscles_ends_in_results(tmp_path, capsys, extra):
    """`reproduce --frames 2` or with weak muscles: results (checks not evaluated), no crash."""
    assert main(["reproduce", *extra, "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert all(c["passed"] in (True, False, None) for c in summary["qualitative"])
    assert "Traceback" not in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# 5. no option is silently ignored
# --------------------------------------------------------------------------------------------

RECORDING = str(ROOT / "shoulder_pin" / "data" / "example_recorded_abduction.mot")


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["simulate", "slow-abduction", "--smoothing", "none"], "--smoothing applies to motion"),
        (["simulate", "slow-abduction", "--window-s", "0.1"], "--window-s applies to motion"),
        (["simulate", "slow-abduction", "--polyorder", "4"], "--polyorder applies to motion"),
        (["simulate", "fast-abduction", "--plane-offset-deg", "30"], "--plane-offset-deg applies"),
        (["simulate", RECORDING, "--frames", "30"], "--frames applies to the built-in movements"),
        (["reproduce", "--set", "load.mass_kg=2"], "reproduce sets the load itself"),
    ],
)
def test_an_option_that_does_not_apply_is_an_error(tmp_path, capsys, argv, fragment) -> None:
    """An option that would have no effect exits 2 naming it (and nothing is written)."""
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["view", "slow-abduction", "--port", "99999"], "--port: 99999: must be an integer in"),
        (["view", "slow-abduction", "--host", "no-such-host.invalid"], "neither an IP address"),
        (["view", "slow-abduction", "--fps", "0"], "--fps: 0: must be"),
        (["view", "slow-abduction", "--speed", "nan"], "--speed: nan: must be"),
        (["bench", "--naive-frames", "-3"], "--naive-frames: -3: must be an integer >= 1"),
        (["bench", "--frames", "1"], "--frames: 1: must be an integer >= 2"),
        (
            ["simulate", "x.mot", "--polyorder", "30"],
            "--polyorder: 30: must be an integer in [2, 6]",
        ),
    ],
)
def test_an_impossible_value_is_refused_before_any_work(capsys, argv, fragment) -> None:
    """Values the command cannot honour (a port above 65535, -3 frames): usage error, exit 2."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert fragment in capsys.readouterr().err


def test_debug_and_verbose_also_work_after_the_subcommand(tmp_path, capsys) -> None:
    """`simulate ... --debug -v` is accepted as `--debug -v simulate ...` is."""
    argv = ["simulate", "slow-abduction", "--frames", "10", "--out", str(tmp_path)]
    assert main([*argv, "--debug", "-v"]) == 0
    with pytest.raises(Exception, match="unknown movement"):
        main(["simulate", "no-such-movement", "--debug"])


def test_view_reads_a_recording_with_the_options_its_errors_recommend(tmp_path, capsys) -> None:
    """`view trial.csv` asks for --degrees; `view trial.csv --degrees --html F` then works."""
    if not os.environ.get("CI"):
        pytest.importorskip("meshcat")
    trial = tmp_path / "trial.csv"
    t = np.linspace(0.0, 2.0, 101)
    trial.write_text("time,shoulder_elv\n" + "".join(f"{a},{60 * a}\n" for a in t))
    code = main(["view", str(trial), "--html", str(tmp_path / "v.html")])
    assert code == 2 and "--degrees" in capsys.readouterr().err
    assert main(["view", str(trial), "--degrees", "--html", str(tmp_path / "v.html")]) == 0


def test_a_single_elevation_is_not_written_as_a_range() -> None:
    """Infeasible frames all at one elevation read 'elevation 150 deg', not '150-150 deg'."""
    from shoulder_pin.cli.messages import report_infeasible
    from shoulder_pin.results import Summary

    summary = Summary(
        max_R_bw_pct=100.0,
        elevation_at_max_deg=150.0,
        time_at_max_s=1.0,
        max_R_on_infeasible_frame=True,
        n_frames=3,
        n_solved=2,
        n_infeasible=1,
        n_failed=0,
        n_qp=0,
        max_residual_Nm=0.7,
        max_R_bw_pct_solved=90.0,
        elevation_at_max_solved_deg=149.0,
        infeasible_elevation_range_deg=(150.0, 150.2),
        infeasible_frames=((2, 2),),
        failed_frames=(),
    )
    with pytest.MonkeyPatch.context() as mp:
        lines: list[str] = []
        mp.setattr("shoulder_pin.cli.messages.warn", lines.append)
        report_infeasible(summary, "m", strict=False)
    assert "elevation 150 deg)" in lines[0] and "150-150" not in lines[0]


# --------------------------------------------------------------------------------------------
# 4. implausible recordings and parameters are named
# --------------------------------------------------------------------------------------------


def _mot(path: Path, t: np.ndarray, elevation: np.ndarray, *, degrees: bool = True) -> Path:
    rows = "".join(f"{float(a)!r}\t{float(b)!r}\n" for a, b in zip(t, elevation, strict=True))
    path.write_text(
        f"trial\nversion=1\nnRows={t.size}\nnColumns=2\ninDegrees={'yes' if degrees else 'no'}\n"
        f"endheader\ntime\tshoulder_elv\n{rows}"
    )
    return path


def _abduction(t: np.ndarray) -> np.ndarray:
    """A smooth rise to 120 deg over the trial (a plausible recording) [deg]."""
    s = (t - t[0]) / (t[-1] - t[0])
    return 120.0 * (3 * s**2 - 2 * s**3)


def _simulate(tmp_path: Path, trial: Path, *extra: str) -> tuple[int, str, dict]:
    out = tmp_path / "out"
    code = main(["simulate", str(trial), "--out", str(out), *extra])
    results = out / f"{trial.stem}.results.csv"
    meta = read_table_csv(results)[1] if results.exists() else {}
    return code, "", meta


def test_a_gap_filled_by_interpolation_is_named(tmp_path, capsys) -> None:
    """A recording with 1 s missing: it runs, and stderr and the metadata name the gap."""
    t = np.arange(0.0, 3.0, 0.01)
    t = t[(t < 1.0) | (t > 2.0)]
    trial = _mot(tmp_path / "gap.mot", t, _abduction(t))
    code, _, meta = _simulate(tmp_path, trial)
    err = capsys.readouterr().err
    assert code == 0
    assert f"gap.mot: 1 gap(s) in the time column, the longest {np.diff(t).max():.3g} s" in err
    assert any("gap(s)" in w for w in meta["warnings"])


def test_time_in_milliseconds_is_named(tmp_path, capsys) -> None:
    """Time written in milliseconds (a 2500 s 'trial' at 0.1 Hz): a warning says so."""
    t = np.arange(0.0, 2500.0, 10.0)
    trial = _mot(tmp_path / "ms.mot", t, _abduction(t))
    code, _, meta = _simulate(tmp_path, trial)
    err = capsys.readouterr().err
    assert code == 0 and "is the time in milliseconds?" in err
    assert any("milliseconds" in w for w in meta["warnings"])


def test_degrees_declared_as_radians_are_refused(tmp_path, capsys) -> None:
    """Degrees below 2 pi in a file that says radians (elevation up to 298 deg): exit 2.

    The message names the file's motion, the elevation and the override; with
    --allow-implausible the run goes on and the finding becomes a warning in the metadata.
    """
    t = np.arange(0.0, 2.0, 0.01)
    trial = _mot(tmp_path / "rad.mot", t, 5.2 * _abduction(t) / 120.0, degrees=False)
    code, _, _ = _simulate(tmp_path, trial)
    err = capsys.readouterr().err
    assert code == 2
    assert "implausible motion: rad.mot: elevation 298 deg" in err
    assert "--allow-implausible" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
    code, _, meta = _simulate(tmp_path, trial, "--allow-implausible")
    assert code == 0 and any("elevation 298 deg" in w for w in meta["warnings"])


def test_an_angle_speed_no_arm_reaches_is_refused(tmp_path, capsys) -> None:
    """Elevation swinging 0-150 deg twenty times a second (about 9000 deg/s): exit 2, named."""
    t = np.arange(0.0, 1.0, 0.001)
    trial = _mot(tmp_path / "fast.mot", t, 75.0 - 75.0 * np.cos(2 * np.pi * 20 * t))
    code, _, _ = _simulate(tmp_path, trial, "--smoothing", "none")
    err = capsys.readouterr().err
    assert code == 2 and "elevation (theta) speed" in err and "beyond any arm" in err


def test_a_single_frame_glitch_is_named(tmp_path, capsys) -> None:
    """One frame jumping 90 deg and back: a warning naming the time of the spike."""
    t = np.arange(0.0, 3.0, 0.01)
    elevation = _abduction(t)
    elevation[150] += 90.0
    trial = _mot(tmp_path / "glitch.mot", t, elevation)
    code, _, meta = _simulate(tmp_path, trial, "--allow-implausible")
    err = capsys.readouterr().err
    assert code == 0
    assert "glitch.mot: 1 single-frame spike(s) in the elevation, the largest" in err
    assert "at t = 1.5 s (data row 151)" in err
    assert any("spike" in w for w in meta["warnings"])


def test_a_clean_recording_has_no_warning(tmp_path, capsys) -> None:
    """The shipped example recording passes every plausibility check (no false alarm)."""
    code, _, meta = _simulate(tmp_path, Path(RECORDING))
    assert code == 0 and meta["warnings"] == []
    for line in capsys.readouterr().err.splitlines():  # only the infeasible-frames report
        assert "frames infeasible" in line, line


def test_a_body_weight_typed_in_kg_is_named(tmp_path, capsys) -> None:
    """`--set body.weight_N=75` (kg typed as N): warnings naming the key and the arm's share."""
    argv = ["simulate", "slow-abduction", "--frames", "10", "--set", "body.weight_N=75"]
    code = main([*argv, "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 0
    assert "body.weight_N = 75 N is outside the adult range" in err and "a mass in kg?" in err
    assert "is 50.0 % of the body weight" in err
    _, meta = read_table_csv(tmp_path / "slow-abduction.results.csv")
    assert len(meta["warnings"]) == 2


# --------------------------------------------------------------------------------------------
# 3. a fuzzed command line: results or a one-line error, never a traceback
# --------------------------------------------------------------------------------------------

_NUMBERS = st.one_of(
    st.integers(-10, 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True, width=32).map(repr),
    st.sampled_from(["0", "-0", "1e308", "-1e-300", "nan", "inf", "", "x", "3,5"]),
)
_KEYS = [
    "recruitment.fick_k_N_per_cm2",
    "body.weight_N",
    "arm.weight_N",
    "arm.com_distance_m",
    "rhythm.scapular_ratio",
    "load.mass_kg",
    "load.distance_m",
    "reaction.glenoid_inferior_tilt_deg",
]


@st.composite
def _simulate_argv(draw) -> list[str]:
    argv = ["simulate", draw(st.sampled_from(["slow-abduction", "fast-abduction"]))]
    argv += ["--frames", draw(st.one_of(st.integers(-3, 40).map(str), _NUMBERS))]
    for flag in ("--load-kg", "--load-distance", "--chunk-frames"):
        if draw(st.booleans()):
            argv += [flag, draw(_NUMBERS)]
    for key in draw(st.lists(st.sampled_from(_KEYS), max_size=2, unique=True)):
        argv += ["--set", f"{key}={draw(_NUMBERS)}"]
    return argv


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(argv=_simulate_argv())
def test_fuzzed_numeric_options_never_give_a_traceback(tmp_path_factory, argv) -> None:
    """Any numbers in the numeric options: exit 0 or 3 with results, or exit 2 with one line."""
    out = tmp_path_factory.mktemp("fuzz")
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main([*argv, "--out", str(out), "--force"])
        except SystemExit as exc:  # argparse: usage and one error line
            code = exc.code
    err = stderr.getvalue()
    assert code in (0, 2, 3), (argv, err)
    assert "Traceback" not in err
    if code == 2:
        errors = [line for line in err.splitlines() if ": error: " in line]
        assert len(errors) == 1, (argv, err)
    else:
        assert list(out.glob("*.results.csv")), argv


# --------------------------------------------------------------------------------------------
# 6. the viewer stays usable on long recordings
# --------------------------------------------------------------------------------------------


def test_a_long_recording_makes_a_bounded_static_page(tmp_path, capsys) -> None:
    """`view LONG.mot --html F` (40 s at 25 Hz): a page under 25 MB; the CLI says it decimated.

    The page weighs about 60 kB per distinct frame: 1000 frames would make about 60 MB.
    """
    if not os.environ.get("CI"):
        pytest.importorskip("meshcat")
    from shoulder_pin.viz.animation import MAX_CLIP_KEYFRAMES

    t = np.arange(0.0, 40.0, 0.04)
    trial = _mot(tmp_path / "long.mot", t, 60.0 - 60.0 * np.cos(2 * np.pi * t / 20.0))
    page = tmp_path / "long.html"
    assert main(["view", str(trial), "--html", str(page)]) == 0
    out = capsys.readouterr().out
    assert f"at most {MAX_CLIP_KEYFRAMES} keyframes" in out and "decimated" in out
    assert page.stat().st_size < 25e6


def test_the_live_viewer_draws_at_a_bounded_rate_in_real_time() -> None:
    """A 1 kHz motion played live: at most max_fps draws per second, ending on the last frame."""
    from shoulder_pin.viz.animation import play_realtime

    shown: list[int] = []
    t = np.arange(0.0, 0.5, 0.001)
    start = time.monotonic()
    drawn = play_realtime(shown.append, t, max_fps=20.0)
    wall = time.monotonic() - start
    assert shown[-1] == t.size - 1 and shown == sorted(set(shown))
    assert drawn <= 20.0 * wall + 1  # never more often than asked, however loaded the machine
