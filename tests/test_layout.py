"""One results layout: the LAMMPS templates write and read exactly the file names of
``analysis/layout.py``, the run scripts hand each of them to its declared output, and the jobs
and readers name no file themselves."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from analysis import layout
from grainsound.chain import jobs as chain_jobs
from grainsound.waves import jobs as waves_jobs

PROJECT = Path(__file__).resolve().parent.parent
TEMPLATES = PROJECT / "lammps_inputs"
#: A bare file name as a string constant (what a job must not spell out).
FILE_NAME = re.compile(r"[\w.-]+\.(dump|txt|json|h5|data|lmp|csv|log|lammps|tsv)")


def _commands(text: str) -> str:
    """The deck's commands: full-line comments dropped, ``&`` continuations joined."""
    lines = [line for line in text.splitlines() if not line.lstrip().startswith("#")]
    return re.sub(r"&\s*\n", " ", "\n".join(lines))


def files_written(text: str) -> set[str]:
    """What a deck writes into its folder: ``dump``/``write_dump``/``write_data`` targets and the
    ``file``/``append`` targets of ``print``, ``fix print`` and ``fix ave/time``."""
    deck = _commands(text)
    out = set(re.findall(r"^\s*dump\s+\S+\s+\S+\s+\S+\s+\S+\s+(\S+)", deck, re.M))
    out |= set(re.findall(r"\bwrite_dump\s+\S+\s+\S+\s+(\S+)", deck))
    out |= set(re.findall(r"\bwrite_data\s+([^\s\"']+)", deck))
    out |= set(re.findall(r"\b(?:file|append)\s+([^\s\"']+)", deck))
    return out


def files_read(text: str) -> set[str]:
    """What a deck reads from its folder (``read_data``, ``read_dump``, also inside ``if ... then "..."``)."""
    return set(re.findall(r"\bread_(?:data|dump)\s+([^\s\"']+)", _commands(text)))


def test_every_template_is_in_the_layout():
    assert {p.name for p in TEMPLATES.glob("*.lmp")} == set(layout.DECK_WRITES) == set(layout.DECK_READS)


@pytest.mark.parametrize("template", sorted(layout.DECK_WRITES))
def test_each_template_writes_and_reads_exactly_the_layout_names(template):
    text = (TEMPLATES / template).read_text()
    assert files_written(text) == set(layout.DECK_WRITES[template])
    assert files_read(text) == set(layout.DECK_READS[template])


def test_the_deck_parser_sees_every_kind_of_output():
    """Negative control: each command form is found, comments and continuations handled."""
    deck = ("# dump d all custom 1 commented.dump id\n"
            "dump            d all custom 10 a.dump id x\n"
            "write_dump      all custom b.dump id &\n    x\n"
            "fix             p all print 5 \"$(step)\" &\n    file c.txt screen no\n"
            "fix             f all ave/time 1 1 1 c_x file d.txt\n"
            "print           \"\"\"x\ny\"\"\" append e.txt screen no\n"
            "write_data      f.data\n"
            "if \"${a} == b\" then \"read_data g.data\" else \"read_data h.data\"\n")
    assert files_written(deck) == {"a.dump", "b.dump", "c.txt", "d.txt", "e.txt", "f.data"}
    assert files_read(deck) == {"g.data", "h.data"}


def test_the_run_jobs_move_what_their_deck_writes():
    assert chain_jobs.DECK_WRITES == layout.DECK_WRITES[layout.template_name("chain")]
    assert waves_jobs.DECK_WRITES == layout.DECK_WRITES[layout.template_name("waves")]


@pytest.mark.parametrize("script, system", [("run_chain.py", "chain"), ("run_waves.py", "waves")])
def test_each_run_script_maps_every_deck_output_to_a_declared_output(script, system):
    """The mapping {layout name: snakemake.output.X} a run script hands its job covers the deck's
    files exactly (the rule-contract test checks the X against the rule)."""
    tree = ast.parse((PROJECT / "scripts" / script).read_text())
    mapping = next(node.value for node in ast.walk(tree) if isinstance(node, ast.Assign)
                   and getattr(node.targets[0], "id", None) == "deck_outputs")
    names = [getattr(layout, key.attr) for key in mapping.keys]
    assert sorted(names) == sorted(layout.DECK_WRITES[layout.template_name(system)])
    assert len(set(names)) == len(names)


def _literal_file_names(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                  if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef))
                  and node.body and isinstance(node.body[0], ast.Expr)}
    return [node.value for node in ast.walk(tree) if isinstance(node, ast.Constant) and isinstance(node.value, str)
            and id(node) not in docstrings and FILE_NAME.fullmatch(node.value)]


@pytest.mark.parametrize("path", sorted(
    [*PROJECT.glob("grainsound/*/jobs.py"), *PROJECT.glob("grainsound/*/summary.py"),
     PROJECT / "analysis/signals.py", PROJECT / "analysis/health.py"]), ids=lambda p: str(p.relative_to(PROJECT)))
def test_jobs_and_readers_spell_out_no_file_name(path):
    assert _literal_file_names(path) == []


def test_the_literal_finder_finds_one(tmp_path):
    """Negative control for the check above (docstrings mentioning names are fine)."""
    source = tmp_path / "x.py"
    source.write_text('"""Reads signal.dump."""\nf = folder / "signal.dump"\nmsg = "not a name.dump here"\n')
    assert _literal_file_names(source) == ["signal.dump"]


def test_run_folders_make_each_systems_patterns():
    assert layout.CHAIN_RUN.file(layout.RESULT_H5) == "results/{name}/runs/{run_id}/result.h5"
    assert layout.WAVES_RUN.deck == "results/{name}/waves/{waves_id}/in.waves.lmp"
    assert layout.PACKING_RUN.path(layout.PACKING_H5, "demo", "d2_p0.01_s1") == \
        "results/demo/packings/d2_p0.01_s1/packing.h5"
    assert layout.WAVES_RUN.log("run_waves") == "results/{name}/logs/run_waves/{waves_id}.log"
    # each system its own wildcard: one system's constraint never applies to another's paths
    wildcards = [folder.wildcard for folder in (layout.CHAIN_RUN, layout.WAVES_RUN, layout.PACKING_RUN)]
    assert len(set(wildcards)) == len(wildcards)


def test_every_file_name_is_defined_once():
    names = {key: value for key, value in vars(layout).items()
             if key.isupper() and isinstance(value, str) and FILE_NAME.fullmatch(value)}
    assert len(set(names.values())) == len(names), names
