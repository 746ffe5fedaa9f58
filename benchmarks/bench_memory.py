"""Peak memory of a long ``simulate``: the results are streamed, so memory stays bounded.

Run: ``python benchmarks/bench_memory.py [--frames 300000] [--chunk-frames 10000] [--recording]``.

It runs ``shoulder-pin simulate`` in a child process (a built-in movement with ``--frames N``, or
with ``--recording`` a ``.mot`` file of N frames written first) and prints the child's peak resident
memory (``ru_maxrss``), its wall time and the size of the table written. The last line is
``peak_rss_mb=<MB> frames=<N>``. The limit the issue sets is 600 MB for 300 000 frames.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    """Parse the options, run the child, print its peak memory."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=300_000)
    parser.add_argument("--chunk-frames", type=int, default=10_000)
    parser.add_argument("--recording", action="store_true", help="read a .mot of N frames")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        motion = "slow-abduction"
        extra = ["--frames", str(args.frames)]
        if args.recording:
            from shoulder_pin import builtin_motion
            from shoulder_pin.io.motion_writing import write_motion_file

            motion = str(
                write_motion_file(Path(tmp) / "long.mot", builtin_motion(motion, args.frames))
            )
            extra = []
        cmd = [sys.executable, "-m", "shoulder_pin", "simulate", motion, *extra]
        cmd += ["--chunk-frames", str(args.chunk_frames), "--out", str(Path(tmp) / "out")]
        start = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - start
        peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss  # kB on Linux
        table = next((Path(tmp) / "out").glob("*.results.csv"))
        print(f"command: {' '.join(cmd[1:])}")
        print(f"wall time {wall:.1f} s, table {table.stat().st_size / 1e6:.0f} MB")
        print(f"peak_rss_mb={peak_kb / 1024:.0f} frames={args.frames}")


if __name__ == "__main__":
    main()
