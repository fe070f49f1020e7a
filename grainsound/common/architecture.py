"""The project's architecture as code: the import graph of its packages and its layers, read from the source.

A module's layer is its path (:func:`layer_of`): ``grainsound/common/`` (and the ``grainsound``
package itself) is *shared*, every other folder ``grainsound/<system>/`` is one *system*, and
``analysis/`` is *analysis*.  The rules (:func:`layer_violations`):

* ``analysis`` imports nothing of ``grainsound``;
* a system imports shared code, ``analysis``, its own package and the systems it consumes (its
  ``CONSUMES``), never the registry nor a module that uses it (it would know every system);
* shared code imports no system, except the registry (the one place that names them all); of the
  shared modules only :data:`REGISTRY_USERS` import the registry.

Used by ``tests/test_architecture.py`` and by ``scripts/tools/import_graph.py``, which draws the
graph in ``docs/architecture.md``.
"""

from __future__ import annotations

import ast
from pathlib import Path

__all__ = ["module_imports", "import_graph", "find_cycle", "nested_project_imports", "mermaid", "layer_of",
           "system_of", "layer_violations", "SHARED", "REGISTRY", "REGISTRY_USERS"]

PACKAGES = ("grainsound", "analysis")
#: The package of the code every system shares.
SHARED = "grainsound.common"
#: The one module that names every system.
REGISTRY = "grainsound.common.registry"
#: The shared modules that look systems up in the registry: config validation (it completes and
#: checks the active system's config) and the cost model (it asks each system for its jobs).
REGISTRY_USERS = ("grainsound.common.config", "grainsound.common.cost")


def system_of(module: str) -> str | None:
    """The system whose folder holds ``module`` (``grainsound.waves.plan`` → ``waves``), else None."""
    parts = module.split(".")
    if parts[0] == "grainsound" and len(parts) > 1 and parts[1] != SHARED.split(".")[1]:
        return parts[1]
    return None


def layer_of(module: str) -> str:
    """``"analysis"``, ``"shared"`` or ``"system"``, from the module's path alone."""
    top = module.split(".")[0]
    if top == "analysis":
        return "analysis"
    if top != "grainsound":
        raise ValueError(f"{module} is in neither package ({', '.join(PACKAGES)})")
    return "system" if system_of(module) else "shared"


def layer_violations(graph: dict[str, set[str]], consumes: dict[str, tuple[str, ...]]) -> list[str]:
    """Every import of ``graph`` that breaks a layer rule (module docstring), as ``"a -> b: rule"``.

    Parameters
    ----------
    graph : dict
        ``{module: modules it imports}`` (:func:`import_graph`).
    consumes : dict
        ``{system: the systems it declares it consumes}`` (each system's ``CONSUMES``).
    """
    out = []
    for module in sorted(graph):
        layer, system = layer_of(module), system_of(module)
        for target in sorted(graph[module]):
            target_layer, target_system = layer_of(target), system_of(target)
            rule = None
            if layer == "analysis" and target_layer != "analysis":
                rule = "analysis imports nothing of grainsound"
            elif layer == "system" and target_system not in (None, system, *consumes.get(system, ())):
                rule = (f"system {system} imports only shared code, analysis, itself and what it consumes "
                        f"(CONSUMES = {tuple(consumes.get(system, ()))})")
            elif layer == "system" and target in (REGISTRY, *REGISTRY_USERS):
                rule = "a system never imports the registry or its users: it would know every system"
            elif layer == "shared" and target_layer == "system" and module != REGISTRY:
                rule = f"shared code imports no system: only {REGISTRY} names them"
            elif layer == "shared" and target == REGISTRY and module not in REGISTRY_USERS:
                rule = f"of the shared modules only {', '.join(REGISTRY_USERS)} use the registry"
            if rule:
                out.append(f"{module} -> {target}: {rule}")
    return out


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
    """The graph as a Mermaid flowchart (``docs/architecture.md``): one box per package, inside
    ``grainsound`` one per folder (the shared code, then each system)."""
    lines = ["flowchart BT"]

    def node(name: str, indent: str) -> str:
        return f"{indent}{name.replace('.', '_')}[{name.split('.', 1)[1]}]"

    for pkg in PACKAGES:
        lines.append(f"  subgraph {pkg}")
        members = sorted(n for n in graph if n.split(".")[0] == pkg and n not in PACKAGES)
        if pkg == "analysis":
            lines += [node(name, "    ") for name in members]
        else:
            folders: dict[str, list[str]] = {}
            for name in members:
                folders.setdefault(name.split(".")[1], []).append(name)
            for folder in sorted(folders, key=lambda f: (system_of(f"{pkg}.{f}") is not None, f)):
                kind = "system" if system_of(f"{pkg}.{folder}") else "shared"
                lines.append(f'    subgraph folder_{folder}["{folder} ({kind})"]')
                lines += [node(name, "      ") for name in folders[folder]]
                lines.append("    end")
        lines.append("  end")
    for name in sorted(graph):
        for target in sorted(graph[name]):
            if name not in PACKAGES and target not in PACKAGES:
                lines.append(f"  {name.replace('.', '_')} --> {target.replace('.', '_')}")
    return "\n".join(lines)
