"""Studies on Dask (shoulder_pin.studies.run, worker, store, report): identical whatever runs them.

Real clusters of worker processes on 127.0.0.1: a serial run and a two-worker run write the same
bytes; a worker killed mid-study and an interrupted, resumed study change nothing; a separate
``dask scheduler`` and ``dask worker`` serve the CLI's ``--scheduler``. Small studies (30 frames,
a dozen samples) keep this file fast.
"""

from __future__ import annotations

import copy
import importlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import shoulder_pin
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.pipeline import analyze


def _need(name: str):
    """Under CI the studies extra is installed and its tests must run; elsewhere they may skip."""
    if os.environ.get("CI"):
        return importlib.import_module(name)
    return pytest.importorskip(name)


distributed = _need("distributed")
_need("pyarrow")
_need("SALib")

from shoulder_pin.studies import study  # noqa: E402
from shoulder_pin.studies.run import make_plan  # noqa: E402
from shoulder_pin.studies.spec import spec_from_dict  # noqa: E402
from shoulder_pin.studies.worker import run_chunk, worker_state  # noqa: E402

OUTPUTS = ("samples.parquet", "curves.parquet", "summary.json", "report.md")
PACKAGE_ROOT = Path(shoulder_pin.__file__).resolve().parents[1]

SPEC = {
    "study": {"name": "small", "samples": 12, "seed": 7, "chunk_size": 2, "angles_deg": [45.0]},
    "movements": [{"name": "slow-abduction-rotation", "frames": 30}],
    "parameters": {
        "body.weight_N": {
            "distribution": "normal",
            "mean": 750,
            "sd": 100,
            "min": 500,
            "max": 1000,
        },
        "muscles.all.pcsa_cm2": {
            "distribution": "uniform",
            "min": 0.8,
            "max": 1.2,
            "relative": True,
        },
        "muscles.PD.origin_mm": {"distribution": "jitter", "sd_mm": 2.0},
    },
}


def _same_outputs(a: Path, b: Path) -> None:
    for name in OUTPUTS:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def _cluster(n: int = 2):
    return distributed.LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    )


@pytest.fixture(scope="module")
def serial(tmp_path_factory) -> Path:
    """The reference: the study run chunk after chunk in this process, without Dask."""
    out = tmp_path_factory.mktemp("serial") / "study"
    study(SPEC, out=out, workers=0, figures=False)
    return out


@pytest.fixture(scope="module")
def client():
    """A real local cluster of two worker processes (loopback only)."""
    with _cluster(2) as cluster, distributed.Client(cluster) as cl:
        yield cl


def test_two_worker_processes_give_the_serial_results_bit_for_bit(serial, client, tmp_path):
    """Tables, summary.json and report.md of a two-process cluster equal the serial run's bytes."""
    res = study(SPEC, client, out=tmp_path / "s", figures=False)
    _same_outputs(serial, tmp_path / "s")
    assert res.computed_chunks == 6
    assert res.samples.column("sample").to_pylist() == list(range(12))
    assert len(set(client.run(os.getpid).values())) == 2


def test_an_interrupted_study_resumes_to_identical_results(serial, client, tmp_path):
    """Stopped after two chunks, then run again: only the others are computed, same bytes."""
    out = tmp_path / "s"

    def stop(done: int, total: int) -> None:
        if done >= 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        study(SPEC, out=out, workers=0, progress=stop, figures=False)
    chunks = sorted(p.name for p in (out / "chunks").iterdir())
    assert chunks == ["chunk-000000.parquet", "chunk-000001.parquet"]  # no partial file
    seen = []
    res = study(SPEC, client, out=out, figures=False, progress=lambda d, n: seen.append(d))
    assert res.computed_chunks == 4 and seen[0] == 4 and seen[-1] == 12
    _same_outputs(serial, out)


def test_a_worker_killed_mid_study_changes_nothing(serial, client, tmp_path):
    """SIGKILL one of two workers after the first chunk: Dask reruns its work, same bytes."""
    killed = []
    pids = list(client.run(os.getpid).values())

    def kill_one(done: int, total: int) -> None:
        if done and not killed:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(done)

    study(SPEC, client, out=tmp_path / "s", progress=kill_one, figures=False)
    assert killed and killed[0] < 12
    _same_outputs(serial, tmp_path / "s")
    client.wait_for_workers(2, timeout=120)  # the nanny restarts it, for the tests after this one


def test_a_folder_holding_another_study_is_refused(serial):
    """Rerunning a changed spec into a finished study's folder is an error, nothing written."""
    other = copy.deepcopy(SPEC)
    other["study"]["seed"] = 8
    before = {p: p.stat().st_mtime_ns for p in serial.rglob("*")}
    with pytest.raises(shoulder_pin.OutputExistsError, match="another study"):
        study(other, out=serial, workers=0)
    assert before == {p: p.stat().st_mtime_ns for p in serial.rglob("*")}


def test_the_tables_hold_every_sample_and_count_infeasible_frames(serial):
    """One row per sample; infeasible frames counted as analyze counts them, never dropped."""
    pq = _need("pyarrow.parquet")
    samples = pq.read_table(serial / "samples.parquet").to_pandas()
    curves = pq.read_table(serial / "curves.parquet").to_pandas()
    summary = json.loads((serial / "summary.json").read_text())
    assert list(samples["sample"]) == list(range(12))
    assert samples["error"].isna().all()
    row = samples.iloc[5]
    spec = spec_from_dict(SPEC)
    over = {
        "body.weight_N": row["body.weight_N"],
        **{
            f"muscles.{m}.pcsa_cm2": row["muscles.all.pcsa_cm2"]
            * spec.params.raw["muscles"][m]["pcsa_cm2"]
            for m in spec.params.muscle_names
        },
        "muscles.PD.origin_mm": [
            v + row[f"muscles.PD.origin_mm.{a}"]
            for v, a in zip(
                spec.params.raw["muscles"]["PD"]["origin_mm"], ("dX", "dY", "dZ"), strict=True
            )
        ],
    }
    res = analyze(builtin_motion("slow-abduction-rotation", 30), spec.params.with_overrides(over))
    s = res.summary()
    assert row["slow-abduction-rotation/peak_R_bw_pct"] == s.max_R_bw_pct
    assert row["slow-abduction-rotation/n_infeasible"] == s.n_infeasible
    n_inf = samples["slow-abduction-rotation/n_infeasible"]
    mov = summary["movements"]["slow-abduction-rotation"]
    assert mov["samples_with_infeasible_frames"] == int((n_inf > 0).sum())
    assert len(curves) == 12 * len(mov["grid_deg"])
    assert np.isfinite(curves["R_bw_pct"]).all()


def test_invalid_samples_are_recorded_with_their_error_not_dropped(tmp_path):
    """A jitter that puts a point inside its sphere makes that sample's row carry the error."""
    spec = copy.deepcopy(SPEC)
    spec["parameters"] = {"muscles.SS.insertion_mm": {"distribution": "jitter", "sd_mm": 3.0}}
    res = study(spec, out=tmp_path / "s", workers=0, figures=False)
    errors = res.samples.column("error").to_pylist()
    bad = [i for i, e in enumerate(errors) if e is not None]
    assert bad and len(bad) < 12
    assert all("muscles.SS.insertion_mm" in errors[i] for i in bad)
    peaks = res.samples.column("slow-abduction-rotation/peak_R_bw_pct").to_pylist()
    assert [i for i, p in enumerate(peaks) if p is None] == bad
    assert res.summary["n_invalid"] == len(bad)


def test_a_worker_builds_the_pinocchio_model_once_when_only_muscles_change():
    """PCSA, origin and body-weight draws reuse one ArmModel; arm-mass draws rebuild it."""
    plan = make_plan(spec_from_dict(SPEC))
    u = np.random.default_rng(0).random((5, plan.spec.n_dims))
    run_chunk(plan, 0, u)
    assert worker_state(plan.key).arm_builds == 1
    spec = copy.deepcopy(SPEC)
    spec["parameters"]["arm.weight_N"] = {"distribution": "uniform", "min": 30, "max": 45}
    plan = make_plan(spec_from_dict(spec))
    run_chunk(plan, 0, np.random.default_rng(0).random((5, plan.spec.n_dims)))
    assert worker_state(plan.key).arm_builds == 5


def test_sobol_indices_match_the_closed_form_of_body_weight(tmp_path):
    """Y = 100 V(load) / BW: S1, ST of BW as the product formula says; tilt's and BW on N are 0."""
    a, b = 600.0, 900.0
    spec = {
        "study": {"samples": 64, "seed": 1, "design": "sobol", "chunk_size": 80},
        "movements": [{"name": "slow-abduction", "frames": 30}],
        "parameters": {
            "body.weight_N": {"distribution": "uniform", "min": a, "max": b},
            "reaction.glenoid_inferior_tilt_deg": {"distribution": "uniform", "min": 0, "max": 10},
            "load.mass_kg": {"distribution": "uniform", "min": 0.0, "max": 2.0},
        },
    }
    res = study(spec, out=tmp_path / "s", workers=0, figures=False)
    ind = res.summary["sobol"]["slow-abduction/peak_R_bw_pct"]
    tilt = ind["reaction.glenoid_inferior_tilt_deg"]
    assert tilt["S1"] == 0.0 and tilt["ST"] == 0.0  # the reaction's size ignores the glenoid
    newtons = res.summary["sobol"]["slow-abduction/peak_R_N"]["body.weight_N"]
    assert newtons["S1"] == 0.0 and newtons["ST"] == 0.0  # in N, the body weight cannot matter
    # V(L) = peak reaction [N] at load L (independent of BW), by Gauss-Legendre quadrature.
    nodes, weights = np.polynomial.legendre.leggauss(12)
    params = spec_from_dict(spec).params
    motion = builtin_motion("slow-abduction", 30)
    V = np.array(
        [
            analyze(motion, params.with_overrides({"load.mass_kg": 1.0 + x})).R_bw_pct.max()
            * params.body_weight_N
            / 100.0
            for x in nodes
        ]
    )
    EV, EV2 = weights @ V / 2, weights @ V**2 / 2
    EU, EU2 = 100 * math.log(b / a) / (b - a), 100**2 / (a * b)  # U = 100 / BW, BW ~ U(a, b)
    var_u, var_y = EU2 - EU**2, EU2 * EV2 - EU**2 * EV**2
    s1 = EV**2 * var_u / var_y
    st = var_u * EV2 / var_y
    bw = ind["body.weight_N"]
    assert abs(bw["S1"] - s1) <= max(2 * bw["S1_conf"], 0.05)
    assert abs(bw["ST"] - st) <= max(2 * bw["ST_conf"], 0.05)
    report = (tmp_path / "s" / "report.md").read_text()
    assert "Sobol" in report and "body.weight_N" in report


def _start(cmd: list[str], env: dict[str, str], log: Path) -> subprocess.Popen:
    return subprocess.Popen(
        cmd, env=env, stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True
    )


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=20)


def test_the_cli_runs_a_study_on_a_separate_dask_scheduler_and_worker(serial, tmp_path):
    """`dask scheduler` + `dask worker` processes on 127.0.0.1 serve `study --scheduler`."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(PACKAGE_ROOT), *filter(None, env.get("PYTHONPATH", "").split(os.pathsep))]
    )
    sched_file = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    procs = []
    try:
        procs.append(
            _start(
                [
                    *dask,
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(sched_file),
                    # If this test is killed before its cleanup, the scheduler ends itself
                    # after 5 idle minutes and the worker 60 s later (--death-timeout).
                    "--idle-timeout",
                    "300s",
                ],
                env,
                tmp_path / "scheduler.log",
            )
        )
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(
            _start(
                [
                    *dask,
                    "worker",
                    address,
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "1",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                    "--death-timeout",
                    "60",
                ],
                env,
                tmp_path / "worker.log",
            )
        )
        spec_file = tmp_path / "spec.toml"
        spec_file.write_text(_toml(SPEC))
        run = subprocess.run(
            [
                sys.executable,
                "-m",
                "shoulder_pin",
                "study",
                str(spec_file),
                "--out",
                str(tmp_path / "s"),
                "--scheduler",
                address,
                "--no-figures",
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=240,
        )
        assert run.returncode == 0, run.stderr
    finally:
        for proc in reversed(procs):
            _stop(proc)
    _same_outputs(serial, tmp_path / "s")


def _toml(spec: dict) -> str:
    lines = []
    for section in ("study",):
        lines.append(f"[{section}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in spec[section].items()]
    for mov in spec["movements"]:
        lines.append("[[movements]]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in mov.items()]
    for key, dist in spec["parameters"].items():
        lines.append(f'[parameters."{key}"]')
        lines += [f"{k} = {json.dumps(v)}" for k, v in dist.items()]
    return "\n".join(lines) + "\n"


def test_a_recorded_movement_with_a_load_runs_as_read(tmp_path):
    """A recorded .mot movement with 1 kg in the hand runs as the file reads, with that load.

    Only body weight varies, which leaves the reaction in newtons alone: every sample's peak
    reaction [N] is the analysis of the file as read, with the load.
    """
    from shoulder_pin.io.motion_files import read_motion_file
    from shoulder_pin.io.motion_writing import write_motion_file
    from shoulder_pin.model.parameters import load_parameters

    recording = write_motion_file(
        tmp_path / "recorded.mot", builtin_motion("slow-abduction-rotation", 40)
    )
    spec = copy.deepcopy(SPEC)
    spec["study"]["samples"] = 4
    spec["movements"] = [{"file": str(recording), "label": "rec", "load_kg": 1.0}]
    spec["parameters"] = {k: v for k, v in SPEC["parameters"].items() if k == "body.weight_N"}
    res = study(spec, out=tmp_path / "s", workers=0, figures=False)
    peaks = np.array(res.samples.column("rec/peak_R_N").to_pylist())
    loaded = load_parameters().with_overrides({"load.mass_kg": 1.0})
    ref = analyze(read_motion_file(recording), loaded)
    expected = float(np.max(np.linalg.norm(ref.R, axis=1)))
    assert peaks.shape == (4,)
    assert np.allclose(peaks, expected, rtol=1e-12, atol=0.0)
    unloaded = float(np.max(np.linalg.norm(analyze(read_motion_file(recording)).R, axis=1)))
    assert expected > unloaded + 1.0  # the load is applied
