"""The recipe for adding a system (docs/architecture.md, "Adding a system"), carried out and run.

A copy of the checkout's workflow and packages gets a toy system from ``tests/fixtures/toy_system``
in exactly four steps: its folder ``grainsound/toy/``, its rules file ``workflow/rules/toy.smk``, its
schema block (and ``system`` enum value) merged into ``workflow/schemas/config.schema.yaml``, and one
import line in ``grainsound/common/registry.py``.  Snakemake then runs it end to end, lints it
clean, and refuses bad toy input before any job; nothing else in the copy differs from the checkout.

The toy consumes packings (``CONSUMES = ("packing",)``), so the run also proves consumption: the
registry hands the toy's packings to ``packing.smk`` (``runs_to_build``), which builds the one
50-disc packing with LAMMPS, and the toy's rule reads it.
"""

from __future__ import annotations

import copy
import csv
import difflib
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from tests.conftest import SNAKEMAKE
from tests.test_execution import WORKFLOW_PARTS

pytestmark = pytest.mark.lammps

PROJECT = Path(__file__).resolve().parent.parent
FIXTURE = Path(__file__).resolve().parent / "fixtures" / "toy_system"
#: The copy: what a workflow run needs, plus both packages (the toy joins grainsound/).
PARTS = (*WORKFLOW_PARTS, "grainsound", "analysis")
#: Where the recipe's four additions go in a checkout.
FOLDER = Path("grainsound/toy")
RULES = Path("workflow/rules/toy.smk")
SCHEMA = Path("workflow/schemas/config.schema.yaml")
REGISTRY = Path("grainsound/common/registry.py")
#: The toy sweep: one packing (P̂ = 0.01, seed 1, 50 discs), factors 1 and 3.
CONFIG = FIXTURE / "toy.yaml"
NAME, PACKING, N_GRAINS, FACTORS = "toydemo", "d2_p0.01_s1", 50, (1.0, 3.0)
#: Files a run or an import leaves in a tree that are not part of it.
NOT_SOURCE = ("__pycache__", ".snakemake")


def _ignore(folder, names):
    return [name for name in names if name in NOT_SOURCE or name.endswith(".pyc")]


def add_toy_system(checkout: Path) -> None:
    """The recipe, on the checkout at ``checkout``: folder, rules file, schema block, registry line."""
    shutil.copytree(FIXTURE / "toy", checkout / FOLDER, ignore=_ignore)
    shutil.copy(FIXTURE / "toy.smk", checkout / RULES)
    block = yaml.safe_load((FIXTURE / "toy.schema.yaml").read_text(encoding="utf-8"))
    schema = yaml.safe_load((checkout / SCHEMA).read_text(encoding="utf-8"))
    schema["properties"]["system"]["enum"].append(block["system"])
    schema["properties"].update(block["properties"])
    (checkout / SCHEMA).write_text(yaml.safe_dump(schema, sort_keys=False, allow_unicode=True), encoding="utf-8")
    lines = (checkout / REGISTRY).read_text(encoding="utf-8").splitlines(keepends=True)
    last = max(i for i, line in enumerate(lines) if line.startswith("from grainsound import "))
    lines.insert(last + 1, "from grainsound import toy\n")
    (checkout / REGISTRY).write_text("".join(lines), encoding="utf-8")


def snakemake(checkout: Path, workdir: Path, *args: str, config: Path = CONFIG) -> subprocess.CompletedProcess:
    """Snakemake of the copy's Snakefile in ``workdir``, importing the copy's packages only (started in
    ``workdir``: ``python -m`` puts its working directory first on the import path)."""
    workdir.mkdir(exist_ok=True)
    return subprocess.run(SNAKEMAKE + ["--snakefile", str(checkout / "Snakefile"), "--directory", str(workdir),
                                       "--cores", "2", "--configfile", str(config), *args], cwd=workdir,
                          capture_output=True, text=True, timeout=600, env={**os.environ, "PYTHONPATH": str(checkout)})


def source_files(root: Path) -> dict[Path, bytes]:
    """Every file of ``PARTS`` under ``root``, by relative path (caches left out)."""
    out = {}
    for part in PARTS:
        path = root / part
        files = [path] if path.is_file() else [p for p in path.rglob("*") if p.is_file()]
        for file in files:
            relative = file.relative_to(root)
            if not any(piece in NOT_SOURCE for piece in relative.parts) and file.suffix != ".pyc":
                out[relative] = file.read_bytes()
    return out


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    """``(checkout, workdir, snakemake's output)``: the copy with the toy added, after its sweep ran."""
    root = tmp_path_factory.mktemp("toy")
    checkout = root / "checkout"
    checkout.mkdir()
    for part in PARTS:
        source = PROJECT / part
        if source.is_dir():
            shutil.copytree(source, checkout / part, ignore=_ignore)
        else:
            shutil.copy(source, checkout / part)
    add_toy_system(checkout)
    proc = snakemake(checkout, root / "run")
    assert proc.returncode == 0, proc.stderr[-3000:]
    return checkout, root / "run", proc.stdout + proc.stderr


def test_the_recipe_is_four_additions_and_nothing_else(toy):
    checkout, _, _ = toy
    before, after = source_files(PROJECT), source_files(checkout)
    assert sorted(set(before) - set(after)) == []
    toy_files = sorted(FOLDER / p.relative_to(FIXTURE / "toy") for p in (FIXTURE / "toy").rglob("*")
                       if p.is_file() and not any(piece in NOT_SOURCE for piece in p.parts))
    assert sorted(set(after) - set(before)) == sorted([*toy_files, RULES])
    assert sorted(p for p in set(before) & set(after) if before[p] != after[p]) == sorted([REGISTRY, SCHEMA])
    # the registry: exactly one added line
    diff = [line for line in difflib.unified_diff(before[REGISTRY].decode().splitlines(),
                                                  after[REGISTRY].decode().splitlines(), lineterm="", n=0)
            if line[:1] in "+-" and not line.startswith(("+++", "---"))]
    assert diff == ["+from grainsound import toy"]
    # the schema: the checkout's, with the toy's block and its enum value, nothing else
    old, new = yaml.safe_load(before[SCHEMA]), copy.deepcopy(yaml.safe_load(after[SCHEMA]))
    block = yaml.safe_load((FIXTURE / "toy.schema.yaml").read_text(encoding="utf-8"))
    assert new["properties"].pop("toy") == block["properties"]["toy"]
    assert new["properties"]["system"].pop("enum") == [*old["properties"]["system"].pop("enum"), "toy"]
    assert new == old


def test_the_toy_sweep_ran_its_jobs_and_built_its_packing(toy):
    _, workdir, output = toy
    # Snakemake's job table: packing.smk built the toy's one packing, the toy's rules did the rest
    counts = {}
    for line in output.split("Job stats:", 1)[1].splitlines()[3:]:
        if not line.strip() or not line.split()[-1].isdigit():
            break
        counts[line.split()[0]] = int(line.split()[-1])
    assert counts == {"all": 1, "build_packing": 1, "toy_result": len(FACTORS), "toy_table": 1, "total": 4 + len(FACTORS) - 1}
    results = workdir / "results" / NAME
    assert (results / "packings" / PACKING / "packing.h5").stat().st_size > 0
    for factor in FACTORS:
        run_id = f"{PACKING}_f{factor:g}"
        result = json.loads((results / "toy" / run_id / "result.json").read_text())
        assert result == {"run_id": run_id, "packing_id": PACKING, "pressure_target": 0.01, "factor": factor,
                          "n_grains": N_GRAINS, "scaled": factor * N_GRAINS}
        # every rule has its log and its benchmark
        assert "toy run" in (results / "logs" / "toy_result" / f"{run_id}.log").read_text()
        assert (results / "benchmarks" / "toy_result" / f"{run_id}.tsv").exists()
    with open(results / "toy.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [(row["run_id"], float(row["scaled"])) for row in rows] == \
        [(f"{PACKING}_f{f:g}", f * N_GRAINS) for f in FACTORS]
    assert (results / "logs" / "toy_table.log").exists() and (results / "benchmarks" / "toy_table.tsv").exists()
    assert (results / "logs" / "build_packing" / f"{PACKING}.log").exists()


def test_the_toy_sweep_is_done_and_lints_clean(toy):
    checkout, workdir, _ = toy
    dry = snakemake(checkout, workdir, "-n")
    assert dry.returncode == 0 and "Nothing to be done" in dry.stdout + dry.stderr, dry.stderr[-2000:]
    lint = snakemake(checkout, workdir, "--lint")
    assert lint.returncode == 0, lint.stdout[-3000:] + lint.stderr[-3000:]
    assert "Congratulations, your workflow is in a good condition!" in lint.stdout + lint.stderr


@pytest.mark.parametrize("change,needle", [
    # the toy's check_config: two keys together
    ({"toy": {"factors": [1.0, 30.0]}}, "toy.factors[1] = 30.0 with n_grains = 50 scales to 1500 > 1000"),
    # the toy's schema block
    ({"toy": {"factors": [-1.0]}}, "toy.factors[0] = -1.0 is invalid"),
    # the consumed system's complete_config fills the toy's packing block (W = 10 in 2D), then its check runs
    ({"packing": {"width_factor": None}}, "packing.width_factor = 10.0"),
])
def test_bad_toy_input_fails_before_any_job(toy, tmp_path, change, needle):
    checkout, _, _ = toy
    config = yaml.safe_load(CONFIG.read_text())
    for key, value in change.items():
        config[key].update(value)
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(config))
    proc = snakemake(checkout, tmp_path / "run", "-n", config=tmp_path / "bad.yaml")
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert needle in text and "Traceback" not in text, text[-2000:]
    assert not (tmp_path / "run" / "results").exists()
