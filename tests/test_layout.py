"""The package layout: one room per subsystem, no import cycles, no robot names outside ``robots/``.

The import graph is read from the source (``ast``), so a cycle hidden behind a function-level import
counts too: a module that imports another inside a function still depends on it.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("reference", "controller", "robots")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """Project modules imported anywhere in ``path`` (each name resolved to the longest existing module),
    ignoring imports under ``if TYPE_CHECKING:`` (they never run)."""
    tree = ast.parse(path.read_text())
    type_only: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            type_only.update(id(n) for n in ast.walk(node))
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in type_only:
            continue
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            subs = [f"{node.module}.{a.name}" for a in node.names]
            names = [n for n in subs if n in modules] or [node.module]
            if len(names) < len(subs):  # some names are objects of node.module itself
                names.append(node.module)
        for name in names:
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name:
                out.add(name)
    return out


def _graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports (``from a.b import c`` depends on ``a.b``, or on ``a.b.c``
    when that is a module)."""
    modules = _modules()
    return {m: _imports(p, modules) - {m} for m, p in modules.items()}


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    WHITE, GREY, BLACK = 0, 1, 2
    colour = dict.fromkeys(graph, WHITE)
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        colour[m] = GREY
        stack.append(m)
        for d in sorted(graph[m]):
            if colour[d] == GREY:
                return [*stack[stack.index(d):], d]
            if colour[d] == WHITE and (cycle := visit(d)):
                return cycle
        stack.pop()
        colour[m] = BLACK
        return None

    for m in sorted(graph):
        if colour[m] == WHITE and (cycle := visit(m)):
            return cycle
    return None


def test_the_graph_reader_finds_a_planted_cycle() -> None:
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycles() -> None:
    graph = _graph()
    assert len(graph) > 50  # the reader saw the project
    assert "controller.mpc.model" in graph["controller.mpc.problem"]
    cycle = _find_cycle(graph)
    assert cycle is None, " -> ".join(cycle)


def test_data_flows_one_way_between_subsystems() -> None:
    """reference knows nothing of robots or controllers; the MPC knows nothing of the WBC or the walk."""
    graph = _graph()
    forbidden = {
        "reference": ("controller", "robots"),
        "controller.mpc": ("controller.wbc", "controller.walk", "robots"),
        "controller.wbc": ("controller.mpc", "controller.walk"),
        "robots": ("controller",),
    }
    for module, deps in graph.items():
        for owner, banned in forbidden.items():
            if module == owner or module.startswith(owner + "."):
                bad = sorted(d for d in deps if any(d == b or d.startswith(b + ".") for b in banned))
                assert not bad, f"{module} imports {bad}"


def test_controller_holds_only_subpackages_and_its_entry_points() -> None:
    loose = sorted(p.name for p in (ROOT / "controller").glob("*.py"))
    assert loose == ["__init__.py", "__main__.py", "cli.py"]


_NAME_FIELDS = ("left_sole_frame", "right_sole_frame", "left_hand_frame", "right_hand_frame", "torso_frame",
                "locked_joints", "posture_joints_rad", "upright_frames", "sole")


def _strings(value: object) -> list[str]:
    """Every string inside ``value`` (tuples and dataclasses searched through; floats skipped)."""
    import dataclasses

    if isinstance(value, str):
        return [value]
    if isinstance(value, tuple):
        return [s for v in value for s in _strings(v)]
    if dataclasses.is_dataclass(value):
        return [s for f in dataclasses.fields(value) for s in _strings(getattr(value, f.name))]
    return []


def _robot_names() -> set[str]:
    """Every frame and joint name a robot config names: sole, hand and torso frames, locked and posture
    joints, upright frames and their parents, the config soles' parent frames."""
    from robots import ROBOT_CONFIGS

    names: set[str] = set()
    for cfg in ROBOT_CONFIGS.values():
        for field in _NAME_FIELDS:
            names.update(_strings(getattr(cfg, field)))
    return names


def test_no_robot_frame_or_joint_name_outside_robots() -> None:
    names = _robot_names()
    assert {"left_sole_link", "torso_2_link", "l_sole", "chest", "l_elbow", "chest_upright"} <= names
    offenders = []
    for pkg in ("controller", "reference"):
        for path in (ROOT / pkg).rglob("*.py"):
            text = path.read_text()
            offenders += [f"{path.relative_to(ROOT)}: {n}" for n in names if re.search(rf"\b{n}\b", text)]
    assert not offenders, offenders


@pytest.mark.parametrize("pkg", ["controller.mpc", "controller.wbc", "controller.walk"])
def test_subpackages_name_their_public_objects(pkg: str) -> None:
    import importlib

    mod = importlib.import_module(pkg)
    assert mod.__doc__ and mod.__all__
    for name in mod.__all__:
        assert getattr(mod, name).__doc__, f"{pkg}.{name} has no docstring"
