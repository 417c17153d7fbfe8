"""The package's layers: each imports only the layers below it, and no module imports itself
back through others, not even from inside a function (where cycles used to hide)."""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx

PACKAGE = Path(__file__).resolve().parents[1] / "kgoal"

# Each layer and the layers it may import directly (what they may import comes along).
BELOW = {
    "model": set(),
    "variations": {"model"},
    "rdf": {"variations"},
    "world": {"variations"},
    "check": {"rdf", "world"},
    "planning": {"check", "world"},
    "simulation": {"planning", "perception"},
    "perception": {"planning"},
    "learning": {"check"},
    "sweep": {"simulation"},
    "cli": {"sweep", "simulation", "perception", "learning"},
}


def allowed(layer: str) -> set[str]:
    reach, todo = {layer}, [layer]
    while todo:
        for lower in BELOW[todo.pop()]:
            if lower not in reach:
                reach.add(lower)
                todo.append(lower)
    return reach


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def kgoal_imports(path: Path) -> set[str]:
    """Every kgoal module `path` imports, wherever the import statement stands."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.startswith("kgoal"):
                found.add(node.module)
                found.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("kgoal"))
    return found


def import_graph() -> nx.DiGraph:
    modules = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)
    for name, path in modules.items():
        for imported in kgoal_imports(path):
            if imported in modules and imported != name and not name.startswith(imported + "."):
                graph.add_edge(name, imported)
    return graph


def layer_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in BELOW else None


def test_every_subpackage_is_a_declared_layer():
    packages = {p.parent.name for p in PACKAGE.glob("*/__init__.py")}
    assert packages <= set(BELOW), f"undeclared layers: {sorted(packages - set(BELOW))}"
    loose = sorted(p.name for p in PACKAGE.glob("*.py") if p.name != "__init__.py")
    assert not loose, f"modules outside every layer: {loose}"


def test_no_layer_imports_upward():
    upward = []
    for importer, imported in import_graph().edges:
        low, high = layer_of(imported), layer_of(importer)
        if low and high and low not in allowed(high):
            upward.append(f"{importer} -> {imported}")
    assert not upward, "imports against the layers:\n" + "\n".join(sorted(upward))


def test_no_import_cycles():
    cycles = sorted(" -> ".join(c) for c in nx.simple_cycles(import_graph()))
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_checker_sees_imports_inside_functions(tmp_path):
    module = tmp_path / "m.py"
    module.write_text("def f():\n    from kgoal.simulation import scene\n")
    assert "kgoal.simulation.scene" in kgoal_imports(module)
