"""Rule contracts: every rule's script uses exactly the inputs, outputs, logs and params the rule
declares, by name, and is named after its rule.

The rules are loaded through the Snakemake API (one subprocess per config, so each sees its own
system's rules, e.g. the aggregate rule's outputs), the scripts' ``snakemake.input.X`` /
``snakemake.output.X`` / ``snakemake.log.X`` / ``snakemake.params.X`` accesses are read with
``ast``.  A script that hands a whole section on (``**snakemake.output``, ``.items()``) is checked
against the job it hands it to: rule ``aggregate``'s outputs are the parameters of the active
system's ``aggregate``.  A synthetic rule/script pair that breaks the contract is caught (negative
control).
"""

from __future__ import annotations

import ast
import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from grainsound.common.registry import get_system

PROJECT = Path(__file__).resolve().parent.parent
SECTIONS = ("input", "output", "log", "params")
#: The configs whose workflows ``snakemake --lint`` checks (one per system and the 3D campaign).
CONFIGS = ("config.yaml", "packing_demo.yaml", "fit_demo.yaml", "waves_demo.yaml", "thesis_3d.yaml")
#: Marks a section the script hands on whole rather than by name.
WHOLE = "<whole section>"

#: Loads a workflow through the Snakemake API and prints every rule's named sections as JSON.
_LOADER = r"""
import json, sys
from pathlib import Path
from snakemake.api import SnakemakeApi
from snakemake.settings.types import ConfigSettings, OutputSettings, ResourceSettings, Quietness

snakefile, workdir, configfiles = Path(sys.argv[1]), Path(sys.argv[2]), [Path(p) for p in sys.argv[3:]]
with SnakemakeApi(OutputSettings(quiet={Quietness.ALL})) as api:
    wf = api.workflow(resource_settings=ResourceSettings(cores=1), snakefile=snakefile, workdir=workdir,
                      config_settings=ConfigSettings(configfiles=configfiles))._workflow
    rules = {}
    for rule in wf.rules:
        script = Path(rule.basedir.get_path_or_uri(secret_free=True)) / rule.script if rule.script else None
        entry = {"script": str(script.resolve()) if script else None}
        for section in ("input", "output", "log", "params"):
            items = getattr(rule, section)
            spans = items._names
            covered = set()
            for start, end in spans.values():
                covered |= set(range(start, end if end is not None else start + 1))
            entry[section] = sorted(spans)
            entry[section + "_unnamed"] = len(items) - len(covered & set(range(len(items))))
        rules[rule.name] = entry
print("RULES-JSON " + json.dumps(rules))
"""


def load_rules(snakefile: Path, workdir: Path, configfiles: list[Path]) -> dict[str, dict]:
    """``{rule: {"script", "input", "output", "log", "params", "<section>_unnamed"}}`` of a workflow."""
    proc = subprocess.run([sys.executable, "-c", _LOADER, str(snakefile), str(workdir), *map(str, configfiles)],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(PROJECT)})
    line = next((line for line in proc.stdout.splitlines() if line.startswith("RULES-JSON ")), None)
    assert proc.returncode == 0 and line, proc.stderr[-3000:]
    return json.loads(line[len("RULES-JSON "):])


def _snakemake_section(node: ast.AST, aliases: dict[str, str]) -> str | None:
    """The section ``node`` denotes: ``snakemake.input`` or a name bound to it."""
    if (isinstance(node, ast.Attribute) and node.attr in SECTIONS and isinstance(node.value, ast.Name)
            and node.value.id == "snakemake"):
        return node.attr
    if isinstance(node, ast.Name):
        return aliases.get(node.id)
    return None


def script_accesses(source: str) -> dict[str, set[str]]:
    """The names a rule script reads from each section (``WHOLE`` if it hands the section on),
    plus ``"positional"``: the sections it indexes (``snakemake.input[0]``)."""
    tree = ast.parse(source)
    aliases = {}
    for node in ast.walk(tree):  # out = snakemake.output
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            section = _snakemake_section(node.value, {})
            if section:
                aliases[node.targets[0].id] = section
    used: dict[str, set[str]] = {section: set() for section in (*SECTIONS, "positional")}
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            section = _snakemake_section(node.value, aliases)
            if section:
                used[section].add(WHOLE if node.attr in ("items", "keys", "values", "get") else node.attr)
        elif isinstance(node, ast.Subscript) and _snakemake_section(node.value, aliases):
            used["positional"].add(_snakemake_section(node.value, aliases))
        elif isinstance(node, ast.keyword) and node.arg is None and _snakemake_section(node.value, aliases):
            used[_snakemake_section(node.value, aliases)].add(WHOLE)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "setup"
              and isinstance(node.func.value, ast.Name) and node.func.value.id == "_snakelog"):
            used["log"].add("script")  # scripts/_snakelog.py writes the rule's log.script
    return used


def contract_violations(rules: dict[str, dict], handed_on: dict[tuple[str, str], set[str]] | None = None) -> list[str]:
    """Every way a rule and its script disagree: names declared but unused or used but undeclared,
    unnamed entries, positional access, a script not named after its rule.  ``handed_on`` gives
    the names a job takes for a section its script hands on whole: ``{(rule, section): names}``."""
    problems = []
    for name, rule in rules.items():
        if not rule["script"]:
            continue
        script = Path(rule["script"])
        if script.stem != name:
            problems.append(f"rule {name}: its script is {script.name}, not {name}.py")
        used = script_accesses(script.read_text())
        for section in SECTIONS:
            declared = set(rule[section])
            if rule[section + "_unnamed"]:
                problems.append(f"rule {name}: {rule[section + '_unnamed']} unnamed {section} entries")
            got = used[section]
            if WHOLE in got:
                if (name, section) not in (handed_on or {}):
                    problems.append(f"rule {name}: the script hands {section} on whole; no job names it")
                    continue
                got = (got - {WHOLE}) | handed_on[(name, section)]
            if declared - got:
                problems.append(f"rule {name}: {section} {sorted(declared - got)} declared, never used")
            if got - declared:
                problems.append(f"rule {name}: {section} {sorted(got - declared)} used, not declared")
        if used["positional"]:
            problems.append(f"rule {name}: positional access to {sorted(used['positional'])}")
    return problems


def _aggregate_parameters(config_file: Path) -> set[str]:
    """The file parameters of the active system's ``aggregate`` (its summary outputs)."""
    import yaml

    system = yaml.safe_load(config_file.read_text()).get("system", "chain")
    return set(inspect.signature(get_system(system).aggregate).parameters) - {"results"}


@pytest.mark.parametrize("config", CONFIGS)
def test_every_rule_uses_exactly_what_it_declares(config, tmp_path):
    config_file = PROJECT / "config" / config
    rules = load_rules(PROJECT / "Snakefile", tmp_path, [config_file])
    assert {"estimate", "all"} <= set(rules)
    handed_on = {}
    if "aggregate" in rules:
        handed_on[("aggregate", "output")] = _aggregate_parameters(config_file)
    assert contract_violations(rules, handed_on) == []


def test_each_system_has_one_aggregate_rule_and_no_ruleorder(tmp_path):
    """One aggregation path: rule aggregate writes the active system's summary; nothing else does."""
    for path in [PROJECT / "Snakefile", *(PROJECT / "workflow" / "rules").glob("*.smk")]:
        assert "ruleorder" not in path.read_text(), path
    chain = load_rules(PROJECT / "Snakefile", tmp_path, [PROJECT / "config" / "config.yaml"])
    assert not {"aggregate_sweep", "aggregate_waves", "aggregate_packings"} & set(chain)
    assert chain["aggregate"]["output"] == sorted(get_system("chain").SUMMARY_OUTPUTS)
    waves = load_rules(PROJECT / "Snakefile", tmp_path, [PROJECT / "config" / "waves_demo.yaml"])
    assert waves["aggregate"]["output"] == sorted(get_system("waves").SUMMARY_OUTPUTS)
    assert "by_pressure" in waves["aggregate"]["output"]


def test_a_rule_that_breaks_its_contract_is_caught(tmp_path):
    """Negative control: a declared-but-unused input, an undeclared output, an unnamed log, a
    positional access and a script named after another rule are each reported."""
    (tmp_path / "scripts").mkdir()
    (tmp_path / "scripts" / "other_name.py").write_text(
        "from pathlib import Path\n"
        "Path(snakemake.output.table).write_text(Path(snakemake.input.used).read_text())\n"
        "Path(snakemake.output.missing).write_text('')\n"
        "print(snakemake.input[0])\n")
    (tmp_path / "Snakefile").write_text(
        "rule broken:\n"
        "    input:\n        used='a.txt',\n        unused='b.txt',\n"
        "    output:\n        table='c.txt',\n"
        "    log:\n        'broken.log',\n"
        "    script:\n        'scripts/other_name.py'\n")
    rules = load_rules(tmp_path / "Snakefile", tmp_path, [])
    problems = contract_violations(rules)
    assert any("input ['unused'] declared, never used" in p for p in problems), problems
    assert any("output ['missing'] used, not declared" in p for p in problems), problems
    assert any("1 unnamed log entries" in p for p in problems), problems
    assert any("positional access to ['input']" in p for p in problems), problems
    assert any("its script is other_name.py" in p for p in problems), problems
    # and a script that hands a section on whole is not trusted unless a job names it
    (tmp_path / "scripts" / "other_name.py").write_text("f(**snakemake.output)\n")
    assert any("hands output on whole" in p for p in contract_violations(rules))


def test_script_accesses_follow_aliases():
    used = script_accesses("out = snakemake.output\nf(out.a, snakemake.input.b)\np = snakemake.params\np.c\n"
                           "import _snakelog\n_snakelog.setup(snakemake)\n")
    assert used["output"] == {"a"} and used["input"] == {"b"} and used["params"] == {"c"}
    assert used["log"] == {"script"}
