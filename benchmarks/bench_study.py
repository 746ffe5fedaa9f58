"""Benchmark of a population study on Dask: samples per second with one worker and with two.

Runs the same Monte Carlo study (the slow abduction, 150 frames; body weight, a common PCSA
factor, the rhythm and the supraspinatus origin drawn per sample) on a local cluster of one worker
process and then of two, each cluster started and warmed up before the clock starts. Prints the
rate of each, the scaling efficiency rate(2) / (2 rate(1)) and the time 10 000 samples take at the
two-worker rate; ``--full`` also runs the 10 000 samples on two workers and prints their time.
On a shared machine the wall-clock rates depend on the other users' load (printed beside them);
the workers' CPU time per sample does much less, and gives the rate two idle cores would reach.

    python benchmarks/bench_study.py [--samples 1000] [--frames 150] [--chunk-size 100] [--full]

The time of a study includes writing its chunks, tables, summary.json and report.md (no figures).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from distributed import Client, LocalCluster

from shoulder_pin.bench.machine import machine_scaling
from shoulder_pin.studies import study

TARGET_SAMPLES = 10_000
TARGET_S = 300.0


def spec(samples: int, frames: int, chunk_size: int) -> dict:
    """The benchmark's study (a dict in the spec's form)."""
    return {
        "study": {"name": "bench", "samples": samples, "seed": 1, "chunk_size": chunk_size},
        "movements": [{"name": "slow-abduction", "frames": frames}],
        "parameters": {
            "body.weight_N": {
                "distribution": "normal",
                "mean": 750,
                "sd": 110,
                "min": 450,
                "max": 1100,
            },
            "muscles.all.pcsa_cm2": {
                "distribution": "lognormal",
                "median": 1.0,
                "sigma": 0.2,
                "relative": True,
            },
            "rhythm.scapular_ratio": {"distribution": "uniform", "min": 0.3, "max": 0.6},
            "muscles.SS.origin_mm": {"distribution": "jitter", "sd_mm": 3.0},
        },
    }


def timed_run(workers: int, s: dict, tmp: Path, label: str = "") -> tuple[float, float, float]:
    """One study on a started, warmed-up local cluster of ``workers`` processes.

    Returns:
        The wall-clock seconds, the CPU seconds its workers spent (summed), and the machine's
        1-minute load average at the end (other users' processes included).
    """
    with (
        LocalCluster(
            n_workers=workers, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        warm = {**s, "study": {**s["study"], "samples": 2 * workers, "chunk_size": 1}}
        study(warm, client, out=tmp / f"warm{workers}", figures=False)
        cpu0 = client.run(time.process_time)
        t0 = time.perf_counter()
        study(s, client, out=tmp / f"run{workers}{label}", figures=False)
        wall = time.perf_counter() - t0
        cpu1 = client.run(time.process_time)
        cpu = sum(cpu1[w] - cpu0[w] for w in cpu0)
        return wall, cpu, os.getloadavg()[0]


def main() -> None:
    """Run the benchmark and print its lines."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--chunk-size", type=int, default=100)
    ap.add_argument("--full", action="store_true", help="also run 10 000 samples on two workers")
    args = ap.parse_args()
    s = spec(args.samples, args.frames, args.chunk_size)
    print(
        f"study: {args.samples} samples of slow-abduction ({args.frames} frames), chunks of"
        f" {args.chunk_size}; {os.cpu_count()} cores"
    )
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        (t1, c1, l1), (t2, c2, l2) = timed_run(1, s, tmp), timed_run(2, s, tmp)
        r1, r2 = args.samples / t1, args.samples / t2
        eff = r2 / (2 * r1)
        for n, t, c, load in ((1, t1, c1, l1), (2, t2, c2, l2)):
            print(
                f"{n} worker{'s' if n > 1 else ' '}: {t:.1f} s = {args.samples / t:.1f} samples/s"
                f" (workers' CPU {1e3 * c / args.samples:.1f} ms/sample; load average {load:.1f})"
            )
        print(f"scaling efficiency 1 -> 2 workers: {100 * eff:.0f} % (target > 80 %)")
        alone, both, ceiling = machine_scaling()
        print(
            f"the machine's own scaling (two independent processes of 150-frame analyses):"
            f" {alone:.0f}/s alone, {both:.0f}/s for both = {100 * ceiling:.0f} %; the study's"
            f" efficiency is {100 * eff / ceiling:.0f} % of that"
        )
        print(
            f"10 000 samples at the 2-worker rate: {TARGET_SAMPLES / r2:.0f} s"
            f" (target < {TARGET_S:.0f} s)"
        )
        if args.full:
            full = spec(TARGET_SAMPLES, args.frames, args.chunk_size)
            tf, _, _ = timed_run(2, full, tmp, label="-full")
            print(
                f"10 000 samples on 2 workers, measured: {tf:.0f} s"
                f" = {TARGET_SAMPLES / tf:.1f} samples/s"
            )
        idle = 2 * args.samples / c2
        print(
            f"on 2 idle cores (from the workers' CPU time): {idle:.1f} samples/s,"
            f" 10 000 samples in {TARGET_SAMPLES / idle:.0f} s"
        )
        print(
            f"samples_per_s_1={r1:.2f} samples_per_s_2={r2:.2f} efficiency={eff:.3f}"
            f" machine_efficiency={ceiling:.3f}"
        )


if __name__ == "__main__":
    main()
