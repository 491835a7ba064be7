"""The layering of the package, checked on the source with ``ast`` so it stays true.

Layers only look down: checks (the number predicates every layer's validation shares) ->
data, features, boxes -> criteria -> recognizers -> models ->
protocol, online -> jobs -> entry points (``train.py``, ``evaluate.py``, benchmarks).
No import circle between files (imports under ``if TYPE_CHECKING:`` do not count), no
private name (``_x``, or a module ``_x``) imported from another package.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.conftest import REPO

PACKAGE = REPO / "ctxnet"
#: Rank of every top-level package of ctxnet: a module may import only lower ranks (or
#: its own package).
LAYERS = {"checks": -1, "conf": 0, "data": 0, "features": 0, "boxes": 0, "criteria": 1,
          "recognizers": 2, "models": 3, "protocol": 4, "online": 4, "jobs": 5}
ENTRY_POINTS = [REPO / "train.py", REPO / "evaluate.py",
                *sorted((REPO / "benchmarks").glob("*.py"))]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def imports(path: Path) -> list[tuple[str, list[str], int]]:
    """``(module, names, line)`` of every ctxnet import, TYPE_CHECKING blocks left out."""
    tree = ast.parse(path.read_text(), str(path))
    here = module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    found = []

    def visit(node):
        if isinstance(node, ast.If) and is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.extend((a.name, [], node.lineno) for a in node.names
                         if a.name.startswith("ctxnet"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            if target.startswith("ctxnet"):
                found.append((target, [a.name for a in node.names], node.lineno))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def top(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def edges(known: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the ctxnet modules (files) it imports, names resolved to submodules."""
    graph = {}
    for name, path in known.items():
        targets = set()
        for module, names, _ in imports(path):
            subs = [f"{module}.{n}" for n in names if f"{module}.{n}" in known]
            targets.update(subs or [module])
            if len(subs) < len(names) or not names:
                targets.add(module)
        graph[name] = {t for t in targets if t in known and t != name}
    return graph


def test_every_package_has_a_layer():
    packages = {top(m) for m in modules()} - {None}
    assert packages <= set(LAYERS), f"give these packages a layer: {packages - set(LAYERS)}"


def test_no_package_imports_a_higher_one():
    wrong = []
    for name, path in modules().items():
        own = top(name)
        if own is None:
            continue
        for module, _, line in imports(path):
            other = top(module)
            if other is not None and other != own and LAYERS[other] >= LAYERS[own]:
                wrong.append(f"{path.relative_to(REPO)}:{line} ({own}) imports {module}")
    assert not wrong, "\n".join(wrong)


def test_no_import_circle_between_files():
    graph = edges(modules())
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def walk(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join([*stack[stack.index(nxt):], nxt]))
            elif nxt not in state:
                walk(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            walk(node)
    assert not cycles, "\n".join(cycles)


@pytest.mark.parametrize("path", [*modules().values(), *ENTRY_POINTS],
                         ids=lambda p: str(p.relative_to(REPO)))
def test_no_private_name_crosses_a_package_border(path):
    own = top(module_name(path)) if path.is_relative_to(PACKAGE) else None
    wrong = []
    for module, names, line in imports(path):
        if top(module) == own:
            continue
        private = [p for p in module.split(".")[1:] if p.startswith("_") and p != "__init__"]
        private += [n for n in names if n.startswith("_")
                    and not (n.startswith("__") and n.endswith("__"))]  # __version__ is public
        if private:
            wrong.append(f"line {line}: {module} {private}")
    assert not wrong, f"{path.relative_to(REPO)}: " + "; ".join(wrong)


def test_entry_points_reach_the_package_through_public_layers():
    """train.py and evaluate.py are thin: they call the jobs layer only."""
    for path in (REPO / "train.py", REPO / "evaluate.py"):
        used = {top(module) for module, _, _ in imports(path)}
        assert used == {"jobs"}, f"{path.name} imports {used}"
