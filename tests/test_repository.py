"""Tests of the repository itself: the README's commands, CI, and self-containment."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _quick_start_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.+?)\n```", section)


def test_readme_quick_start_has_exactly_two_commands():
    """The quick start is two one-line commands: reproduce the paper, and run the tests."""
    cmds = _quick_start_commands()
    assert len(cmds) == 2
    assert all("\n" not in c for c in cmds)
    assert "shoulder-pin reproduce" in cmds[0]
    assert "pytest" in cmds[1]


def test_ci_runs_the_readme_test_command():
    """.ci/run runs the README's test command verbatim."""
    ci = (ROOT / ".ci" / "run").read_text()
    test_cmd = _quick_start_commands()[1]
    test_cmd = test_cmd.replace('pip install "', 'pip install -q "')
    assert test_cmd in ci


def test_nothing_reads_the_shared_folder():
    """No package, test, notebook or benchmark file refers to ../shared (a user has none)."""
    offenders = []
    for path in ROOT.rglob("*"):
        if not path.is_file() or any(p in path.parts for p in (".git", ".venv", "__pycache__")):
            continue
        if path.suffix not in (".py", ".ipynb", ".toml", ".md", ".cfg", ".txt", ".urdf", ""):
            continue
        if path.name == "test_repository.py":
            continue
        text = path.read_text(errors="ignore")
        if "../shared" in text or "/work/shared" in text:
            offenders.append(str(path.relative_to(ROOT)))
    assert not offenders
