"""The layers of the code (docs/architecture.md), read from the source: no import circle, every
project import at the top of its file, each module's layer from its path (shared, a system,
analysis) and the imports each layer may make, analysis independent of grainsound, specs a leaf,
and a system registry whose modules provide the system interface."""

from __future__ import annotations

from pathlib import Path

import pytest

from grainsound.common.architecture import (REGISTRY, REGISTRY_USERS, find_cycle, import_graph, layer_of,
                                            layer_violations, module_imports, nested_project_imports, system_of)
from grainsound.common.registry import SYSTEMS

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


@pytest.fixture(scope="module")
def consumes():
    return {name: tuple(module.CONSUMES) for name, module in SYSTEMS.items()}


def test_every_module_has_a_layer_from_its_path(graph):
    assert layer_of("grainsound.common.config") == "shared" and layer_of("grainsound") == "shared"
    assert layer_of("grainsound.waves.plan") == "system" and system_of("grainsound.waves.plan") == "waves"
    assert layer_of("analysis.layout") == "analysis" and system_of("analysis.layout") is None
    layers = {name: layer_of(name) for name in graph}
    assert set(layers.values()) == {"shared", "system", "analysis"}
    # every system folder is a registered system, and every registered system has its folder
    assert {system_of(name) for name in graph} - {None} == set(SYSTEMS)


def test_every_import_respects_the_layers(graph, consumes):
    """Systems import shared code, analysis, themselves and what they consume; shared code no system
    (the registry aside) and the registry only where documented; analysis nothing of grainsound."""
    assert layer_violations(graph, consumes) == []


def test_the_registry_users_are_the_documented_ones(graph):
    users = sorted(name for name, deps in graph.items() if REGISTRY in deps and layer_of(name) == "shared")
    assert users == sorted(REGISTRY_USERS)
    text = (ROOT / "docs" / "architecture.md").read_text()
    for name in (REGISTRY, *REGISTRY_USERS):
        assert f"`{name.rsplit('.', 1)[1]}.py`" in text, name


def test_only_the_registry_names_the_systems(graph):
    assert sorted(name for name, deps in graph.items() if layer_of(name) == "shared"
                  and any(layer_of(t) == "system" for t in deps)) == [REGISTRY]


def test_what_a_system_consumes_is_registered_and_never_consumes_it_back(consumes):
    for name, consumed in consumes.items():
        assert set(consumed) <= set(SYSTEMS) - {name}, name
        for other in consumed:
            assert name not in consumes[other], (name, other)
        if consumed:
            assert callable(SYSTEMS[name].consumed_runs), name
    assert consumes["waves"] == ("packing",) and consumes["packing"] == ()


def test_the_layer_check_catches_each_kind_of_violation():
    """Negative controls: a synthetic graph breaking each rule once, and the same graph legal."""
    legal = {
        "grainsound.common.specs": set(),
        "grainsound.common.registry": {"grainsound.alpha", "grainsound.beta", "grainsound.common.specs"},
        "grainsound.common.config": {"grainsound.common.registry"},
        "grainsound.common.cost": {"grainsound.common.registry"},
        "grainsound.alpha": {"grainsound.alpha.plan"},
        "grainsound.alpha.plan": {"grainsound.common.specs", "analysis.layout"},
        "grainsound.beta": {"grainsound.beta.plan"},
        "grainsound.beta.plan": {"grainsound.alpha.plan", "grainsound.common.specs"},
        "analysis.layout": set(),
    }
    consumes = {"alpha": (), "beta": ("alpha",)}
    assert layer_violations(legal, consumes) == []
    breaches = {
        # a system imports one it does not consume (alpha names its consumer beta)
        ("grainsound.alpha.plan", "grainsound.beta.plan"): "system alpha imports only",
        # a system reaches for the registry
        ("grainsound.beta.plan", "grainsound.common.registry"): "never imports the registry",
        ("grainsound.beta.plan", "grainsound.common.config"): "never imports the registry",
        # shared code other than the registry imports a system
        ("grainsound.common.config", "grainsound.alpha.plan"): "shared code imports no system",
        # a shared module not documented as a registry user
        ("grainsound.common.specs", "grainsound.common.registry"): "use the registry",
        # analysis imports grainsound
        ("analysis.layout", "grainsound.common.specs"): "analysis imports nothing of grainsound",
    }
    for (module, target), rule in breaches.items():
        broken = {name: set(deps) for name, deps in legal.items()}
        broken[module].add(target)
        found = layer_violations(broken, consumes)
        assert len(found) == 1 and found[0].startswith(f"{module} -> {target}: ") and rule in found[0], found
    # consuming is what permits the import: without the declaration beta's import is caught
    assert layer_violations(legal, {"alpha": (), "beta": ()}) == [
        "grainsound.beta.plan -> grainsound.alpha.plan: system beta imports only shared code, analysis, itself "
        "and what it consumes (CONSUMES = ())"]


def test_every_registered_system_has_its_rules_and_consumption_interface():
    for name, module in SYSTEMS.items():
        rules = (ROOT / "workflow" / "rules" / f"{name}.smk").read_text()
        assert "\nrule " in rules, name
        assert isinstance(module.CONSUMES, tuple), name
        assert (ROOT / "grainsound" / name / "__init__.py").exists(), name


def test_the_registry_is_one_import_line_per_system():
    import ast

    tree = ast.parse((ROOT / "grainsound" / "common" / "registry.py").read_text())
    lines = [node for node in tree.body if isinstance(node, ast.ImportFrom) and node.module == "grainsound"]
    assert all(len(node.names) == 1 for node in lines)
    assert sorted(node.names[0].name for node in lines) == sorted(SYSTEMS)
