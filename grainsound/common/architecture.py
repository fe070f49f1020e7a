"""The project's architecture as code: the import graph of its packages, read from the source.

Used by ``tests/test_architecture.py`` (no circle, layers respected) and by
``scripts/tools/import_graph.py``, which draws the graph in ``docs/architecture.md``.
"""

from __future__ import annotations

import ast
from pathlib import Path

__all__ = ["module_imports", "import_graph", "find_cycle", "nested_project_imports", "mermaid"]

PACKAGES = ("grainsound", "analysis")


def _module_name(root: Path, path: Path) -> str:
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _targets(node: ast.AST, known: set[str]) -> set[str]:
    out = set()
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
        # `from grainsound import chain` imports the module grainsound.chain
        names = [f"{node.module}.{alias.name}" for alias in node.names] + [node.module]
    else:
        return out
    for name in names:
        while name and name not in known:
            name = name.rpartition(".")[0]
        if name:
            out.add(name)
    return out


def module_imports(root: Path) -> dict[str, tuple[set[str], set[str]]]:
    """``{module: (top-level project imports, project imports inside functions or classes)}``."""
    root = Path(root)
    files = {_module_name(root, path): path for pkg in PACKAGES for path in (root / pkg).rglob("*.py")}
    known = set(files)
    result = {}
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        top, nested = set(), set()
        for node in tree.body:
            top |= _targets(node, known)
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                for inner in ast.walk(node):
                    nested |= _targets(inner, known)
        top.discard(name)
        # a package's own __init__ is not an edge worth drawing (grainsound.x -> grainsound)
        result[name] = ({t for t in top if t not in PACKAGES}, nested - {name})
    return result


def import_graph(root: Path) -> dict[str, set[str]]:
    """``{module: modules it imports}`` over both packages, top-level and nested imports together."""
    return {name: top | nested for name, (top, nested) in module_imports(root).items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle as a list of modules, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def nested_project_imports(root: Path) -> dict[str, set[str]]:
    """Project modules imported inside a function or class (they should sit at the top)."""
    return {name: nested for name, (_, nested) in module_imports(root).items() if nested}


def mermaid(graph: dict[str, set[str]]) -> str:
    """The graph as a Mermaid flowchart (``docs/architecture.md``)."""
    lines = ["flowchart BT"]
    for pkg in PACKAGES:
        lines.append(f"  subgraph {pkg}")
        for name in sorted(n for n in graph if n.split(".")[0] == pkg and n not in PACKAGES):
            lines.append(f"    {name.replace('.', '_')}[{name.split('.', 1)[1]}]")
        lines.append("  end")
    for name in sorted(graph):
        for target in sorted(graph[name]):
            if name not in PACKAGES and target not in PACKAGES:
                lines.append(f"  {name.replace('.', '_')} --> {target.replace('.', '_')}")
    return "\n".join(lines)
