"""The import contract: which room of the package may import which (an AST walk, no imports run).

The rooms and their rules are the README's layout section. A new module lands in a room and obeys
its rules, or this test names the module and the import at fault.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "shoulder_pin"
MAX_MODULE_LINES = 450
# Modules still above the limit, each to be split by the issue that reworks it (strict xfail: a
# module split below the limit fails here until it is taken off this list).
NOT_YET_SPLIT: set[str] = set()

# Room of a module: its first dotted part below shoulder_pin ("model", "solve", ..., or a top-level
# module name such as "pipeline"). Rooms that may be imported by each room (shoulder_pin.errors and
# the room itself are always allowed; "__init__" is the package's face and imports everything).
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "allocator": set(),
    "model": set(),
    "solve": set(),
    "io": {"model"},
    "summary": {"model", "solve", "io"},
    "results": {"model", "solve", "io", "summary"},
    "pipeline": {"model", "solve", "io", "results", "summary"},
    "parallel": {"model", "solve", "io", "results", "summary", "pipeline", "allocator"},
    "bench": {"model", "solve", "io", "results", "summary", "pipeline", "paper", "allocator"},
    "paper": {"model", "solve", "io", "results", "summary", "pipeline"},
    "studies": {"model", "solve", "io", "results", "summary", "pipeline", "paper"},
    "viz": {"model", "solve", "io", "results", "summary", "pipeline", "paper"},
    "cli": {"*"},
    "__main__": {"cli"},
    "__init__": {"*"},
}
# Rooms allowed to import viz lazily (inside a function, for figures they write on request).
LAZY_VIZ = {"paper", "studies", "cli"}
# Third-party packages that only one room may import.
OWNED_BY: dict[str, set[str]] = {
    "piqp": {"solve"},
    "numba": {"model", "solve"},
    "meshcat": {"viz"},
    "matplotlib": {"viz"},
    "tornado": {"viz"},
    "zmq": {"viz"},
    "dask": {"studies"},
    "distributed": {"studies"},
    "SALib": {"studies"},
    "pyarrow": {"studies"},
    "opensim": {"io", "bench"},
}


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _room(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imports(path: Path) -> list[tuple[str, bool, int]]:
    """(imported module, at module level?, line) for every import statement in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    top_level = {id(node) for node in tree.body}
    for node in tree.body:  # imports guarded by `if TYPE_CHECKING:` or try/except are top level
        if isinstance(node, ast.If | ast.Try):
            top_level.update(id(n) for n in ast.walk(node))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, id(node) in top_level, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module == "shoulder_pin":  # from shoulder_pin import x: x may be a room
                found += [
                    (f"shoulder_pin.{a.name}", id(node) in top_level, node.lineno)
                    for a in node.names
                ]
            else:
                found.append((node.module, id(node) in top_level, node.lineno))
    return found


def _violations() -> list[str]:
    bad = []
    for path in _modules():
        room = _room(path)
        allowed = ALLOWED.get(room)
        where = path.relative_to(PACKAGE.parent)
        if allowed is None:
            bad.append(f"{where}: room {room!r} is not in the contract (add it to ALLOWED)")
            continue
        for name, top, line in _imports(path):
            parts = name.split(".")
            if parts[0] == "shoulder_pin":
                target = parts[1] if len(parts) > 1 else "__init__"
                if target in ("errors", room, "__version__") or "*" in allowed:
                    continue
                if target == "viz" and room in LAZY_VIZ and not top:
                    continue
                if target not in allowed:
                    bad.append(f"{where}:{line}: {room} imports {name}")
            elif parts[0] in OWNED_BY and room not in OWNED_BY[parts[0]]:
                bad.append(f"{where}:{line}: {room} imports {name} (only {OWNED_BY[parts[0]]})")
    return bad


def test_rooms_import_only_what_the_contract_allows():
    """model/ and solve/ import nothing above them; viz only lazily; PIQP only in solve/, etc."""
    assert _violations() == []


def test_the_contract_catches_a_forbidden_import(tmp_path, monkeypatch):
    """A model module importing the pipeline, or solve importing pinocchio's viewer, is reported."""
    fake = tmp_path / "shoulder_pin"
    (fake / "model").mkdir(parents=True)
    (fake / "model" / "bad.py").write_text("from shoulder_pin.pipeline import analyze\n")
    (fake / "solve").mkdir()
    (fake / "solve" / "worse.py").write_text("def f():\n    import matplotlib\n")
    (fake / "paper").mkdir()
    (fake / "paper" / "fine.py").write_text("def f():\n    from shoulder_pin.viz import plots\n")
    (fake / "paper" / "eager.py").write_text("from shoulder_pin.viz import plots\n")
    monkeypatch.setattr(__import__(__name__), "PACKAGE", fake)
    found = "\n".join(_violations())
    assert "model imports shoulder_pin.pipeline" in found
    assert "solve imports matplotlib" in found
    assert "paper/eager.py:1: paper imports shoulder_pin.viz" in found
    assert "fine.py" not in found


@pytest.mark.parametrize(
    "path",
    [
        pytest.param(
            p,
            marks=pytest.mark.xfail(strict=True, reason="not split yet")
            if str(p.relative_to(PACKAGE)) in NOT_YET_SPLIT
            else (),
        )
        for p in _modules()
    ],
    ids=lambda p: str(p.relative_to(PACKAGE)),
)
def test_no_module_is_above_the_size_limit(path):
    """One concept per module: no module of the package is longer than about 450 lines."""
    n = len(path.read_text(encoding="utf-8").splitlines())
    assert n <= MAX_MODULE_LINES, f"{path.name} has {n} lines (limit {MAX_MODULE_LINES})"
