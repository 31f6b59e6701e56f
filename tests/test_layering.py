"""The import arrows of DESIGN.md, read from the source with `ast`:

    perception <- mapping <- motion <- behaviours <- trees <- mission

plus: rclpy only under mission/backends/ros2, mujoco only under mission/backends/sim, and
py_trees nowhere below behaviours.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("perception", "mapping", "motion", "behaviours", "trees", "mission")
CONFINED = {
    "rclpy": "mission/backends/ros2",
    "mujoco": "mission/backends/sim",
}
NO_PY_TREES = ("perception", "mapping", "motion")


def _imports(path: Path) -> list[tuple[int, str]]:
    """(line, top-level module) for every absolute import in a file."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name.split(".")[0]) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module.split(".")[0]))
    return found


def _sources() -> list[Path]:
    return sorted(p for layer in LAYERS for p in (ROOT / layer).rglob("*.py"))


def violations(paths: list[Path], root: Path = ROOT) -> list[str]:
    """Every import in `paths` (files under `root`) that breaks a rule, as 'file:line: reason'."""
    bad: list[str] = []
    for path in paths:
        rel = path.relative_to(root).as_posix()
        own = LAYERS.index(rel.split("/")[0])
        for line, module in _imports(path):
            where = f"{rel}:{line}"
            if module in LAYERS and LAYERS.index(module) > own:
                bad.append(f"{where}: {LAYERS[own]} must not import {module}")
            if module in CONFINED and not rel.startswith(CONFINED[module] + "/"):
                bad.append(f"{where}: {module} may only be imported under {CONFINED[module]}")
            if module == "py_trees" and LAYERS[own] in NO_PY_TREES:
                bad.append(f"{where}: {LAYERS[own]} must not import py_trees")
    return bad


def test_every_package_exists() -> None:
    for layer in LAYERS:
        assert (ROOT / layer / "__init__.py").is_file(), f"missing package {layer}"


def test_sources_found() -> None:
    assert len(_sources()) > len(LAYERS)


def test_imports_follow_the_layers() -> None:
    assert violations(_sources()) == []


@pytest.mark.parametrize(
    ("rel", "source", "reason"),
    [
        ("mapping/bad.py", "from behaviours.ports import Camera\n", "must not import behaviours"),
        ("perception/bad.py", "import mission.cli\n", "must not import mission"),
        ("behaviours/bad.py", "import rclpy\n", "rclpy may only"),
        ("mission/cli_bad.py", "import mujoco\n", "mujoco may only"),
        ("motion/bad.py", "import py_trees\n", "must not import py_trees"),
    ],
)
def test_checker_catches_a_wrong_arrow(tmp_path: Path, rel: str, source: str, reason: str) -> None:
    target = tmp_path / rel
    target.parent.mkdir(parents=True)
    target.write_text(source)
    found = violations([target], root=tmp_path)
    assert len(found) == 1 and reason in found[0]
