"""The core's layering (DESIGN.md §6): the model types and their loader, the algorithms, then
``sim``, then ``studies`` and the CLI on top. Lower layers never import higher ones, the
module graph has no cycle, and no function-local import hides one."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

CORE = Path(__file__).resolve().parents[2] / "src" / "uav_coop" / "uav_coop"

#: Each top-level part of the core and its layer; a module may import only its own layer's
#: and lower layers' modules.
LAYER = {
    "protocol": 0,
    "outputs": 0,
    "safe_yaml": 0,
    "search": 1,
    "comms": 1,
    "estimation": 1,
    "planning": 1,
    "model": 1,
    "scenario": 1,
    "scenario_fields": 1,
    "sim": 2,
    "studies": 3,
    "bag": 3,
    "cli": 4,
}
#: Parts that may import lazily inside functions (start-up time: matplotlib, the sim).
LAZY_OK = {"studies", "cli", "bag"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in CORE.rglob("*.py"):
        rel = path.relative_to(CORE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imports(path: Path) -> tuple[set[str], set[str]]:
    """(module-level, function-local) imports of ``uav_coop`` modules in one file. Imports
    under ``if TYPE_CHECKING:`` count as module-level: they are edges of the design too."""
    tree = ast.parse(path.read_text())
    top, local = set(), set()

    def names(node: ast.AST) -> list[str]:
        if isinstance(node, ast.Import):
            return [a.name for a in node.names]
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            return [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        return []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            for name in names(child):
                if name.split(".")[0] == "uav_coop":
                    (local if inside else top).add(name)
            visit(child, inside)

    visit(tree, False)
    return top, local


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The core module an imported name lives in (``uav_coop.sim.radio.Threat`` → its module)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _part(module: str) -> str:
    return module.split(".")[1] if module.count(".") >= 1 else "uav_coop"


def _graph() -> dict[str, set[str]]:
    graph = {}
    for module, path in MODULES.items():
        top, _ = _imports(path)
        graph[module] = {m for m in map(_resolve, top) if m and m != module and m != "uav_coop"}
    return graph


def test_every_part_of_the_core_has_a_layer():
    parts = {_part(m) for m in MODULES} - {"uav_coop", "scenarios"}
    assert parts <= set(LAYER), f"give {sorted(parts - set(LAYER))} a layer in LAYER"


def test_no_layer_imports_a_higher_one():
    offenders = []
    for module, deps in _graph().items():
        here = LAYER.get(_part(module))
        for dep in deps:
            there = LAYER.get(_part(dep))
            if here is not None and there is not None and there > here:
                offenders.append(f"{module} -> {dep}")
    assert offenders == []


def test_the_module_graph_has_no_cycle():
    graph = _graph()
    state: dict[str, int] = {}  # 1: on the stack, 2: done
    cycle: list[str] = []

    def visit(m: str, stack: list[str]) -> bool:
        state[m] = 1
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                cycle.extend([*stack[stack.index(d) :], d] if d in stack else [m, d])
                return True
            if state.get(d) is None and visit(d, [*stack, d]):
                return True
        state[m] = 2
        return False

    for m in sorted(graph):
        if state.get(m) is None and visit(m, [m]):
            break
    assert cycle == [], " -> ".join(cycle)


def test_no_function_local_import_hides_an_edge_below_the_studies():
    offenders = []
    for module, path in MODULES.items():
        if _part(module) in LAZY_OK:
            continue
        _, local = _imports(path)
        offenders += [f"{module}: {name}" for name in sorted(local)]
    assert offenders == []


@pytest.mark.parametrize(
    "source, found",
    [
        ("import uav_coop.sim.mission\n", ({"uav_coop.sim.mission"}, set())),
        ("def f():\n    from uav_coop.studies import plots\n", (set(), {"uav_coop.studies", "uav_coop.studies.plots"})),
        (
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from uav_coop.cli import main\n",
            ({"uav_coop.cli", "uav_coop.cli.main"}, set()),
        ),
    ],
)
def test_the_checker_sees_module_level_type_checking_and_local_imports(tmp_path, source, found):
    path = tmp_path / "m.py"
    path.write_text(source)
    assert _imports(path) == found
