"""`reproduce` on worker processes writes the same files as in one process."""

from __future__ import annotations

import importlib.util
import json

from shoulder_pin.paper.parts import Parts
from shoulder_pin.paper.reproduction import reproduce


def _without_created(text: str, created: str) -> str:
    assert text.count(created) == 1  # the time of the run, in the file once
    return text.replace(created, "<created>")


def test_reproduce_on_two_workers_writes_the_same_files(tmp_path, params):
    """The files of `reproduce` with 1 and 2 workers are identical, the run's time aside.

    Tables, their metadata and figures byte for byte; report.md and summary.json once their
    ``created`` time is set aside. The progress messages come in the same order.
    """
    figures = importlib.util.find_spec("matplotlib") is not None
    texts, messages = {}, {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        messages[workers] = []
        summary = reproduce(
            out,
            params,
            n_frames=30,
            sensitivity_frames=16,
            figures=figures,
            workers=workers,
            progress=messages[workers].append,
        )
        files = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
        for name in ("report.md", "summary.json"):
            files[name] = _without_created(files[name].decode(), summary["created"])
        texts[workers] = files
    assert messages[1] == messages[2]
    assert sorted(texts[1]) == sorted(texts[2])
    assert {"moment_arms.png", "summary.json"} <= set(texts[1]) or not figures
    for name, content in texts[1].items():
        assert content == texts[2][name], name
    summary = json.loads(texts[2]["summary.json"])
    assert len(summary["sensitivity"]) > 10 and summary["stability"]["movements"]


def test_parts_in_one_process_are_computed_when_asked_for():
    """With one worker a part runs when its answer is first asked for, and only once."""
    calls = []

    def count(x):
        calls.append(x)
        return x + 1

    with Parts(1) as parts:
        part = parts.submit(count, 2)
        assert calls == []
        assert part.result() == 3 and part.result() == 3
    assert calls == [2]
