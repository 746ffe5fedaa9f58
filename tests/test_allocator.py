"""Tests of shoulder_pin.allocator: the command line keeps freed memory for reuse (glibc).

Each case runs in a fresh interpreter, so that the test process's own allocator is left alone and
the settings start from glibc's defaults.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GLIBC = platform.system() == "Linux" and platform.libc_ver()[0] == "glibc"

# Three 24 MB arrays at a time, freed together, ten times: with glibc's defaults the 72 MB freed
# at the top of the heap exceed its trim threshold and are given back, so every round faults its
# pages in again; kept, the later rounds reuse them. Prints whether the settings took, and the
# page faults of rounds 3 to 10.
_ROUNDS = """
import resource, sys
import numpy as np
from shoulder_pin.allocator import allocator_description, keep_freed_memory
kept = keep_freed_memory() if sys.argv[1] == "keep" else False
def rounds(k):
    for _ in range(k):
        arrays = [np.ones(3_000_000) for _ in range(3)]
        del arrays
rounds(2)
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
rounds(8)
print(kept, resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
print(allocator_description())
"""


def _run(mode: str, env_extra: dict[str, str] | None = None) -> tuple[bool, int, str]:
    env = {k: v for k, v in os.environ.items() if k != "SHOULDER_PIN_MALLOC"}
    env.update(PYTHONPATH=str(ROOT), **(env_extra or {}))
    out = subprocess.run(
        [sys.executable, "-c", _ROUNDS, mode],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        timeout=120,
    ).stdout.splitlines()
    kept, faults = out[0].split()
    return kept == "True", int(faults), out[1]


@pytest.mark.skipif(not GLIBC, reason="the settings exist only in glibc's malloc")
def test_kept_memory_is_reused_without_page_faults():
    """With freed memory kept, rounds of large arrays fault ten times less than by default."""
    kept, faults_kept, line = _run("keep")
    default, faults_default, default_line = _run("default")
    assert kept and not default
    assert "keeps freed memory" in line and "default" in default_line
    assert faults_default > 0
    assert 10 * faults_kept < faults_default, (faults_kept, faults_default)


def test_the_opt_out_leaves_the_allocator_alone():
    """SHOULDER_PIN_MALLOC=system: nothing is changed, and the description says so."""
    kept, _, line = _run("keep", {"SHOULDER_PIN_MALLOC": "system"})
    assert not kept
    assert line == "the C library's default settings"


def test_the_command_line_keeps_freed_memory_and_the_library_does_not():
    """`shoulder-pin` sets the allocator at start; the library, imported and run, does not."""
    code = (
        "import sys\n"
        "import shoulder_pin\n"
        "from shoulder_pin.allocator import allocator_description\n"
        "shoulder_pin.analyze(shoulder_pin.builtin_motion('slow-abduction', n_frames=20))\n"
        "print(allocator_description())\n"
        "from shoulder_pin.cli import main\n"
        "try:\n"
        "    main(['--version'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "print(allocator_description())\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "SHOULDER_PIN_MALLOC"}
    env["PYTHONPATH"] = str(ROOT)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    ).stdout.splitlines()
    assert out[0] == "the C library's default settings"
    if GLIBC:
        assert "keeps freed memory" in out[-1]
