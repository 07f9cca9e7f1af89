"""The import graph of the project's own modules, read from the source with ``ast``: every import statement that
runs, at module level or inside a function (where a lazy import would hide), resolved to the file it loads. Imports
under ``if TYPE_CHECKING:`` are left out: they never run, they name types for annotations."""
from __future__ import annotations

import ast
from pathlib import Path
from typing import Iterator

import networkx as nx

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("evalapp", "groot")


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def project_modules(root: Path = ROOT) -> dict[str, Path]:
    return {module_name(p, root): p for pkg in PACKAGES for p in sorted((root / pkg).rglob("*.py"))}


def imported_names(name: str, path: Path, known: dict[str, Path]) -> Iterator[tuple[int, str]]:
    """(line, module) of each import in the module ``name``; ``from a import b`` names ``a.b`` when that is a
    module of ours, else ``a``."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    for node in _run_time_nodes(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            for alias in node.names:
                full = f"{mod}.{alias.name}"
                yield node.lineno, full if full in known else mod


def _type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING"
                                         or isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _run_time_nodes(tree: ast.AST) -> Iterator[ast.AST]:
    """Every node of ``tree`` but those in the body of an ``if TYPE_CHECKING:`` (its ``else`` runs)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        if _type_checking(node):
            todo.extend(node.orelse)
            continue
        todo.extend(ast.iter_child_nodes(node))


def _own(mod: str, known: dict[str, Path]) -> str | None:
    """The module of ours that importing ``mod`` loads (``a.b.name`` -> ``a.b``), or None for a foreign one."""
    while mod and mod not in known:
        mod = mod.rpartition(".")[0]
    return mod or None


def file_graph(root: Path = ROOT) -> nx.DiGraph:
    """One node per module of ours, an edge ``a -> b`` (with the line) when ``a`` imports ``b``."""
    known = project_modules(root)
    graph = nx.DiGraph()
    for name, path in known.items():
        graph.add_node(name)
        for line, mod in imported_names(name, path, known):
            target = _own(mod, known)
            if target and target != name:
                graph.add_edge(name, target, line=line)
    return graph


def room(module: str, root: Path = ROOT) -> str:
    """A room is a sub-package (``evalapp.store``, ``groot.experiments``); a top-level module is a room of its own
    (``evalapp.config``), and so is a package's ``__init__`` (``evalapp``: the app factory)."""
    parts = module.split(".")
    if len(parts) > 1 and (root.joinpath(*parts[:2])).is_dir():
        return ".".join(parts[:2])
    return module


def room_graph(files: nx.DiGraph, root: Path = ROOT) -> nx.DiGraph:
    rooms = nx.DiGraph()
    for a, b, data in files.edges(data=True):
        ra, rb = room(a, root), room(b, root)
        rooms.add_node(ra)
        rooms.add_node(rb)
        if ra != rb:
            rooms.add_edge(ra, rb)
            rooms.edges[ra, rb].setdefault("via", []).append(f"{a}:{data['line']} -> {b}")
    return rooms


def circles(graph: nx.DiGraph) -> list[list[str]]:
    """The strongly connected groups of more than one node, largest first."""
    return sorted((sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1), key=len, reverse=True)
