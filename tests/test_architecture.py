"""The layers of the code (docs/architecture.md), read from the source: no import circle, every
project import at the top of its file, analysis independent of grainsound, specs a leaf, and a
system registry whose modules provide the system interface."""

from __future__ import annotations

from pathlib import Path

import pytest

from grainsound.common.architecture import find_cycle, import_graph, module_imports, nested_project_imports

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def graph():
    return import_graph(ROOT)


def test_no_import_circle(graph):
    assert find_cycle(graph) is None, find_cycle(graph)


def test_the_cycle_finder_finds_a_cycle():
    """Negative control: the checker is not vacuous."""
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_every_project_import_sits_at_the_top_of_its_file():
    assert nested_project_imports(ROOT) == {}


def test_analysis_needs_nothing_of_grainsound(graph):
    """A notebook reads results on a laptop without the simulation side (or LAMMPS)."""
    offenders = {name: sorted(t for t in deps if t.startswith("grainsound"))
                 for name, deps in graph.items() if name.startswith("analysis")}
    assert {k: v for k, v in offenders.items() if v} == {}


def test_specs_is_a_leaf(graph):
    assert graph["grainsound.common.specs"] == set()


def test_only_the_shim_imports_lammps():
    import ast

    for path in list((ROOT / "grainsound").rglob("*.py")) + list((ROOT / "analysis").rglob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(n == "lammps" or n.startswith("lammps.") for n in names):
                assert path.name == "lammps_shim.py", path


def test_every_registered_system_provides_the_interface():
    from grainsound.common.registry import SYSTEMS

    assert set(SYSTEMS) == {"chain", "fit", "packing", "waves"}
    for name, module in SYSTEMS.items():
        assert module.SYSTEM == name
        for attribute in ("check_config", "expand", "targets", "result_files"):
            assert callable(getattr(module, attribute)), (name, attribute)
        assert (ROOT / "workflow" / "rules" / f"{name}.smk").exists(), name


def test_the_schema_offers_exactly_the_registered_systems():
    from grainsound.common.config import load_schema
    from grainsound.common.registry import SYSTEMS

    assert set(load_schema()["properties"]["system"]["enum"]) == set(SYSTEMS)


def test_module_imports_sees_from_imports_of_modules():
    """`from grainsound import chain` is an edge to grainsound.chain (what the registry does)."""
    top, _ = module_imports(ROOT)["grainsound.common.registry"]
    assert {"grainsound.chain", "grainsound.packing", "grainsound.fit", "grainsound.common.specs"} <= top


def test_the_documented_graph_is_the_current_one(graph):
    from grainsound.common.architecture import mermaid

    text = (ROOT / "docs" / "architecture.md").read_text()
    block = text.split("```mermaid\n", 1)[1].split("\n```", 1)[0]
    assert block == mermaid(graph), "regenerate: .venv/bin/python scripts/tools/import_graph.py"
