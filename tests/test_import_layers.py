"""Dependencies run one way and modules stay small: no import cycle between the modules of
``fwmg``, ``envs`` and ``experiments`` (imports inside functions included: they used to hide
cycles), no module importing its own top-level package, the generic simulation (``envs/sim/``)
and situations never importing a task module, the expert, teleoperation or the wrappers, and no
module over 400 lines. Read from the source (``ast``, and the light list of task names that the
registry imports by name): no MuJoCo, no display needed."""

from __future__ import annotations

import ast
from pathlib import Path

from envs.task_list import TASK_NAMES

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("fwmg", "envs", "experiments")
GENERIC = ("envs.sim", "envs.situation", "envs.sampling", "envs.target_motion", "envs.validation")
"""The task-generic simulation layer."""
TASK_SIDE = ("envs.tasks", "envs.expert", "envs.teleop", "envs.wrappers")
"""What the generic layer must not import (it reaches the tasks through ``envs.registry``)."""


def _modules() -> dict[str, Path]:
    found = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


MODULES = _modules()


def _runtime_imports(path: Path, typing: bool = False) -> list[tuple[int, str]]:
    """(line, imported name) of every import outside ``if TYPE_CHECKING:`` blocks (inside them
    too with ``typing``); ``from a import b`` gives ``a.b`` (a module or a name in ``a``)."""
    tree = ast.parse(path.read_text())
    typing_only = (
        set()
        if typing
        else {
            id(node)
            for block in ast.walk(tree)
            if isinstance(block, ast.If) and "TYPE_CHECKING" in ast.unparse(block.test)
            for stmt in block.body
            for node in ast.walk(stmt)
        }
    )
    found = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found += [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
    return found


def _module_of(name: str) -> str | None:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for module, path in MODULES.items():
        for _, name in _runtime_imports(path):
            target = _module_of(name)
            # importing a module runs its packages' __init__ first: not an edge of its own
            if target and target != module and not module.startswith(f"{target}."):
                graph[module].add(target)
    # The registry imports the task modules by name (importlib): its edges all the same.
    graph["envs.registry"] |= {f"envs.tasks.{name}" for name in TASK_NAMES}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_registry_imports_the_listed_task_modules() -> None:
    assert {"envs.tasks.flower_in_vase", "envs.tasks.roller_on_holder"} <= _graph()["envs.registry"]


def test_no_import_cycles() -> None:
    assert _cycles(_graph()) == []


def test_no_module_imports_its_own_top_level_package() -> None:
    found = [
        f"{module}:{line} imports {name}"
        for module, path in MODULES.items()
        if "." in module
        for line, name in _runtime_imports(path)
        if name == module.split(".")[0]
    ]
    assert found == []


def test_the_generic_simulation_imports_no_task_module() -> None:
    found = [
        f"{module}:{line} imports {name}"
        for module, path in MODULES.items()
        if module.startswith(GENERIC)
        for line, name in _runtime_imports(path, typing=True)
        if name.startswith(TASK_SIDE)
    ]
    assert found == []


MAX_LINES = 400
"""The project's rule: one concept per module, no module over 400 lines."""


def test_no_module_is_over_400_lines() -> None:
    long = {
        name: n
        for name, path in MODULES.items()
        if (n := len(path.read_text().splitlines())) > MAX_LINES
    }
    assert long == {}, f"split by concept: {long}"
