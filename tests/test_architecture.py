"""The layout of the package (docs/architecture.md): one subpackage per family,
imports that only run from a family to the ones before it, no import cycle.

The import graph is read from the source with :mod:`ast`, imports inside
functions included (only ``if TYPE_CHECKING:`` blocks are left out, since
they never run), and checked with networkx.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "flexnet"

#: The families in the order data flows: a module may import its own family
#: and the ones before it, never one after it.  The errors and the forwarding
#: of old paths sit under every family; ``python -m flexnet`` is the command line.
LAYERS = ["format", "model", "analysis", "studies", "checks", "paper", "viz", "cli"]
BASE = {"flexnet.errors", "flexnet._compat"}
#: ``import flexnet``: the facade, which loads the model on first use and, in
#: Jupyter, the notebook display; it is under every family (``from flexnet
#: import __version__``) and may load any of them, lazily.
FACADE = "flexnet"
#: What ``flexnet/`` may hold at its top besides the family subpackages.
TOP_LEVEL = {"__init__.py", "__main__.py", "errors.py", "_compat.py"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skipped: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped |= {id(n) for n in ast.walk(node)}
    return skipped


def _imported(node: ast.AST, package: str, modules: dict[str, Path]) -> list[str]:
    """The flexnet modules an import statement loads (its target, or the
    submodules it names)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name in modules]
    if not isinstance(node, ast.ImportFrom):
        return []
    if node.level:
        base = package.split(".")[: len(package.split(".")) - node.level + 1]
        source = ".".join(base + ([node.module] if node.module else []))
    else:
        source = node.module or ""
    out = []
    for alias in node.names:
        sub = f"{source}.{alias.name}"
        out.append(sub if sub in modules else source)
    return [m for m in out if m in modules]


def import_graph() -> nx.DiGraph:
    """Module → the flexnet modules it imports, anywhere in its source."""
    modules = _modules()
    graph = nx.DiGraph()
    for name, path in modules.items():
        graph.add_node(name)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        skipped = _type_checking_nodes(tree)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(tree):
            if id(node) in skipped:
                continue
            for target in _imported(node, package, modules):
                if target != name:
                    graph.add_edge(name, target, line=node.lineno)
    return graph


def layer(module: str) -> int:
    """Index of a module's family in :data:`LAYERS` (-1 for the base and the facade)."""
    if module in BASE or module == FACADE:
        return -1
    if module == "flexnet.__main__":
        return LAYERS.index("cli")
    return LAYERS.index(module.split(".")[1])


GRAPH = import_graph()


def test_the_top_of_the_package_holds_only_the_families():
    plain = {p.name for p in PACKAGE.glob("*.py")}
    assert plain <= TOP_LEVEL, plain - TOP_LEVEL
    families = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").exists()}
    assert families == set(LAYERS)


def test_every_module_belongs_to_a_family():
    for module in GRAPH:
        assert module in BASE | {FACADE, "flexnet.__main__"} or module.split(".")[1] in LAYERS, module


def test_there_is_no_import_cycle():
    cycles = list(nx.simple_cycles(GRAPH))
    assert not cycles, "\n".join(" -> ".join(c + [c[0]]) for c in cycles[:10])


def test_imports_run_only_toward_earlier_families():
    wrong = [
        f"{a} -> {b} (line {GRAPH.edges[a, b]['line']})"
        for a, b in GRAPH.edges
        if a != FACADE and layer(b) > layer(a)
    ]
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("family", ["model", "analysis"])
def test_the_physics_never_imports_presentation_paper_or_cli(family):
    # the rule of the layers, stated for the two families it matters most for
    for a, b in GRAPH.edges:
        if a.startswith(f"flexnet.{family}"):
            assert b.split(".")[1:2] not in (["viz"], ["paper"], ["cli"]), (a, b)


def test_the_checker_sees_imports_inside_functions_and_skips_type_checking(tmp_path):
    # the graph builder on a tiny package of its own: a cycle through a
    # function-level import is an edge; a TYPE_CHECKING import is not
    modules = {"flexnet.a": tmp_path / "a.py", "flexnet.b": tmp_path / "b.py"}
    source = "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from flexnet.b import x\ndef f():\n    from flexnet import b\n"
    tree = ast.parse(source)
    skipped = _type_checking_nodes(tree)
    found = [t for n in ast.walk(tree) if id(n) not in skipped for t in _imported(n, "flexnet", modules)]
    assert found == ["flexnet.b"]
