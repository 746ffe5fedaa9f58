"""Tests of the shoulder-pin command line: outputs, schema, reproduction end to end."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shoulder_pin.cli import main
from shoulder_pin.io.csv_table import read_table_csv
from shoulder_pin.model.moment_arms import ROWS
from shoulder_pin.model.parameters import MUSCLE_NAMES
from shoulder_pin.paper.literature import PAPER
from shoulder_pin.paper.movements import MOVEMENTS

ROOT = Path(__file__).resolve().parents[1]

SCHEMA = (
    [
        "time_s",
        "phi_rad",
        "theta_rad",
        "psi_rad",
        "elevation_deg",
        "Q_phi_Nm",
        "Q_theta_Nm",
        "Q_psi_Nm",
    ]
    + [f"W_{r}_{m}_mm" for r in ROWS for m in MUSCLE_NAMES]
    + [f"F_{m}_N" for m in MUSCLE_NAMES]
    + [f"F_{m}_pct_max" for m in MUSCLE_NAMES]
    + ["R_x_N", "R_y_N", "R_z_N", "R_bw_pct", "status"]
)


def test_moment_arms_command(tmp_path, capsys):
    """moment-arms writes the sweep CSV (elevation + 18 W columns, paper's sign) and the figure."""
    assert main(["moment-arms", "--out", str(tmp_path), "--step", "5"]) == 0
    cols, meta = read_table_csv(tmp_path / "moment_arms.csv")
    assert float(meta["rhythm.scapular_ratio"]) == 0.5  # the file states the rhythm it used
    assert "parameters" in meta
    assert list(cols) == ["elevation_deg"] + [f"W_{r}_{m}_mm" for r in ROWS for m in MUSCLE_NAMES]
    assert cols["elevation_deg"][0] == 0 and cols["elevation_deg"][-1] == 180
    assert np.all(cols["W_theta_MD_mm"] < 0)  # MD elevates: negative theta row
    assert (tmp_path / "moment_arms.png").stat().st_size > 10_000
    assert "wrote" in capsys.readouterr().out


def test_simulate_writes_the_schema(tmp_path, capsys):
    """Simulate writes DIR/<motion>.csv with the documented columns, in this order, first."""
    code = main(["simulate", "fast-abduction", "--out", str(tmp_path), "--frames", "30", "--sto"])
    assert code == 0
    cols, meta = read_table_csv(tmp_path / "fast-abduction.results.csv")
    assert list(cols)[: len(SCHEMA)] == SCHEMA
    assert len(cols["time_s"]) == 30
    assert set(cols["status"]) == {"solved"}
    assert meta["motion"] == "fast-abduction"
    assert (tmp_path / "fast-abduction.results.sto").exists()
    assert "max joint reaction" in capsys.readouterr().out


def test_simulate_heavy_load_warns_and_strict_fails(tmp_path, capsys):
    """A 20 kg load: the run completes, says so on stderr; --strict makes it exit 3."""
    args = [
        "simulate",
        "slow-abduction",
        "--out",
        str(tmp_path),
        "--frames",
        "20",
        "--load-kg",
        "20",
    ]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "frames infeasible" in err and "elevation" in err
    cols, _ = read_table_csv(tmp_path / "slow-abduction.results.csv")
    assert "infeasible" in set(cols["status"])
    assert main([*args, "--force", "--strict"]) == 3


def test_existing_output_needs_force(tmp_path, capsys):
    """A second run refuses to overwrite without --force (exit 2, one-line message)."""
    args = ["simulate", "slow-abduction", "--out", str(tmp_path), "--frames", "10"]
    assert main(args) == 0
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "--force" in err and "\n" not in err
    assert main([*args, "--force"]) == 0


def test_reproduce_end_to_end(tmp_path, capsys):
    """Reproduce (few frames) writes summary.json with the documented keys, report.md, figures."""
    code = main(
        ["reproduce", "--out", str(tmp_path), "--frames", "40", "--sensitivity-frames", "20"]
    )
    assert code == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    for name in MOVEMENTS:
        h = summary["headlines"][name]
        for key in ("max_R_bw_pct", "elevation_at_max_deg", "n_frames", "n_infeasible"):
            assert key in h["summary"]
        assert h["summary"]["n_frames"] == 40
        assert (tmp_path / f"{name}.csv").exists()
        assert summary["paper"]["max_R_bw_pct"][name] == PAPER.max_R_bw_pct[name]
    no_load, load = summary["cases_45"]
    assert no_load["load_mass_kg"] == 0 and load["load_mass_kg"] == PAPER.load_mass_kg
    assert summary["parameters"]["rhythm.scapular_ratio"] == pytest.approx(0.5)
    assert summary["parameters"]["recruitment.cost_weighting"] == "stress"
    crossings = {c["muscle"]: c for c in summary["moment_arm_crossings"]}
    for name, paper_deg in PAPER.elevating_from_deg.items():
        assert abs(crossings[name]["elevation_deg"] - paper_deg) < 1.0
    report = (tmp_path / "report.md").read_text()
    assert "## Sensitivity" in report and "## Qualitative statements" in report
    for png in ("moment_arms.png", "forces.png", "kinematics.png"):
        assert (tmp_path / png).stat().st_size > 10_000
    out = capsys.readouterr().out
    assert "[ 1]" in out  # progress lines
    assert "rhythm: k = 0.5" in out
    for c in crossings.values():
        assert f"{c['muscle']} elevating from {c['elevation_deg']:.1f} deg" in out


def test_bad_parameter_override_is_one_line(tmp_path, capsys):
    """A bad --set value exits 2 with one line naming the key, no traceback."""
    code = main(
        ["simulate", "slow-abduction", "--out", str(tmp_path), "--set", "muscles.SS.pcsa_cm2=-5"]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert "muscles.SS.pcsa_cm2" in err and "Traceback" not in err


def test_streamed_simulation_equals_the_single_run(tmp_path, capsys):
    """Simulate gives the same table whatever --chunk-frames (the frames written at a time).

    Text columns are identical; numbers equal to rounding (1e-12 relative): the batched linear
    algebra is not bitwise independent of where a chunk starts.
    """
    one, streamed = tmp_path / "one", tmp_path / "streamed"
    base = ["simulate", "slow-abduction-rotation", "--frames", "120"]
    assert main([*base, "--out", str(one)]) == 0
    assert main([*base, "--out", str(streamed), "--chunk-frames", "50"]) == 0
    assert "of 120 frames" in capsys.readouterr().out
    a, _ = read_table_csv(one / "slow-abduction-rotation.results.csv")
    b, _ = read_table_csv(streamed / "slow-abduction-rotation.results.csv")
    assert list(a) == list(b)
    for name in a:
        if a[name].dtype.kind in "US":
            assert np.array_equal(a[name], b[name]), name
        else:
            np.testing.assert_allclose(a[name], b[name], rtol=1e-12, atol=1e-12, err_msg=name)


def test_version_flag(capsys):
    """--version prints the package version."""
    import shoulder_pin

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert shoulder_pin.__version__ in capsys.readouterr().out


def test_export_osim_writes_the_current_parameters(tmp_path, capsys):
    """export-osim writes an .osim with --set applied, and refuses to overwrite without --force."""
    import xml.etree.ElementTree as ET

    out = tmp_path / "shoulder.osim"
    assert main(["export-osim", str(out), "--set", "rhythm.scapular_ratio=0.25"]) == 0
    assert str(out) in capsys.readouterr().out
    root = ET.parse(out).getroot()
    coefficients = root.find(".//CoordinateCouplerConstraint/coupled_coordinates_function/*")
    assert coefficients is not None
    assert float(coefficients.find("coefficients").text.split()[0]) == 0.25
    before = out.read_bytes()
    assert main(["export-osim", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert out.read_bytes() == before
    assert main(["export-osim", str(tmp_path / "model.xml")]) == 2


def _on_a_terminal(argv: list[str], env: dict[str, str]) -> tuple[int, str, str]:
    """Run ``python -m shoulder_pin ARGV`` with stderr on a pseudo-terminal: (code, stdout, tty)."""
    import pty
    import threading

    master, slave = pty.openpty()
    chunks: list[bytes] = []

    def read() -> None:
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # the terminal closed
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "shoulder_pin", *argv],
            stdout=subprocess.PIPE,
            stderr=slave,
            text=True,
            env=env,
            timeout=600,
        )
    finally:
        os.close(slave)
    reader.join(timeout=30)
    os.close(master)
    return proc.returncode, proc.stdout, b"".join(chunks).decode(errors="replace")


def test_a_first_run_at_a_terminal_says_that_numba_compiles(tmp_path):
    """An empty numba cache, stderr a terminal: simulate says it compiles; cached or piped, not."""
    if os.environ.get("CI"):
        import numba  # noqa: F401  (CI installs the fast extra)
    else:
        pytest.importorskip("numba")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(ROOT)}
    runs = []
    for k in range(2):
        argv = ["simulate", "fast-abduction", "--frames", "20", "--out", str(tmp_path / f"o{k}")]
        runs.append(_on_a_terminal(argv, env))
    assert [code for code, _, _ in runs] == [0, 0], runs
    first, second = runs[0][2], runs[1][2]
    assert "compiling the numba kernels" in first
    assert re.search(r"numba kernels compiled in \d+ s", first)
    assert "numba kernels" not in second
    assert "numba" not in runs[0][1] + runs[1][1]
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "other-cache")  # empty again, but stderr a pipe
    argv = ["simulate", "fast-abduction", "--frames", "20", "--out", str(tmp_path / "o2")]
    piped = subprocess.run(
        [sys.executable, "-m", "shoulder_pin", *argv],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert piped.returncode == 0 and "numba kernels" not in piped.stderr
