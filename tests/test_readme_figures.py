"""The documentation's figures have one documented producer each, studies write under results/, and
config/README.md describes every shipped config.

``scripts/studies/readme_figures.py`` knows which study or sweep makes every file that README.md and
docs/*.md show from docs/figures; these tests keep that table complete and its copying honest, without
running any producer.
"""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

PROJECT = Path(__file__).resolve().parent.parent
SCRIPT = PROJECT / "scripts" / "studies" / "readme_figures.py"
DOCS = [PROJECT / "README.md", *sorted((PROJECT / "docs").glob("*.md"))]


def _module():
    spec = importlib.util.spec_from_file_location("readme_figures", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module through sys.modules
    spec.loader.exec_module(module)
    return module


def _embedded_images() -> set[str]:
    """Every image the documentation embeds from docs/figures (Markdown ``![...](...figures/X)``)."""
    out = set()
    for doc in DOCS:
        out |= set(re.findall(r"!\[[^\]]*\]\((?:docs/)?figures/([^)\s]+)\)", doc.read_text()))
    return out


def test_every_embedded_figure_has_a_producer():
    figures = _module().FIGURES
    embedded = _embedded_images()
    assert len(embedded) >= 15  # the regex still finds the documentation's images
    assert embedded <= set(figures), f"no producer for {sorted(embedded - set(figures))}"


def test_every_producer_names_an_existing_script_or_config():
    module = _module()
    for name, producer in module.PRODUCERS.items():
        paths = [PROJECT / a for a in producer.command if a.startswith(("scripts/", "config/"))]
        assert paths and all(p.exists() for p in paths), (name, producer.command)
        assert set(producer.needs) <= set(module.PRODUCERS), name
    for figure, (producer, source) in module.FIGURES.items():
        assert producer in module.PRODUCERS, figure
        assert source.startswith("results/"), (figure, source)


def test_producers_run_once_each_after_what_they_read():
    module = _module()
    order = [p.name for p in module.producers_for(["lr_boson_peak.png", "lr_attenuation_split.png",
                                                   "waves_effective_medium.png"])]
    assert order == ["lr_packings", "lr_attenuation_split", "lr_boson_peak", "thesis_2d_subset",
                     "waves_effective_medium"]


def test_list_names_each_figure_its_study_and_config():
    proc = subprocess.run([sys.executable, str(SCRIPT), "--list"], capture_output=True, text=True, check=True)
    rows = {line.split(" | ")[0]: line for line in proc.stdout.splitlines()[2:]}
    assert set(rows) == set(_module().FIGURES)
    assert "config/thesis_2d_subset.yaml" in rows["thesis_2d_subset_waves_dispersion.png"]
    assert "scripts/studies/validation_matrix.py" in rows["continuum_vs_lattice.png"]
    assert rows["models_vs_data.png"].endswith("| yes") and rows["thesis_3d_waves_dispersion.png"].endswith("| no")


def test_copies_the_produced_files_and_refuses_missing_ones(tmp_path):
    module = _module()
    chosen = ["lr_table21.png", "thesis_2d_subset_waves_dispersion.png"]
    for i, figure in enumerate(chosen):
        source = tmp_path / module.FIGURES[figure][1]
        source.parent.mkdir(parents=True)
        source.write_bytes(bytes([i]) * 100)
    docs = tmp_path / "figures"
    run = [sys.executable, str(SCRIPT), "--no-run", "--results-root", str(tmp_path), "--docs", str(docs)]
    proc = subprocess.run(run + ["--only", *chosen], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in docs.iterdir()) == sorted(chosen)
    assert (docs / "lr_table21.png").read_bytes() == bytes([0]) * 100
    proc = subprocess.run(run + ["--only", "lr_boson_peak.png"], capture_output=True, text=True)
    assert proc.returncode == 1 and "results/lr_boson_peak/lr_boson_peak.png" in proc.stderr
    assert not (docs / "lr_boson_peak.png").exists()


def test_no_study_benchmark_or_tool_writes_into_docs_by_default():
    pattern = re.compile(r"""["']docs["']\s*/\s*["']figures|["']docs/figures""")
    offenders = [str(p.relative_to(PROJECT)) for folder in ("benchmarks", "studies", "tools")
                 for p in sorted((PROJECT / "scripts" / folder).glob("*.py"))
                 if p != SCRIPT and pattern.search(p.read_text())]
    assert not offenders, offenders


def test_config_readme_describes_every_shipped_config():
    text = (PROJECT / "config" / "README.md").read_text()
    rows = {m.group(1): m.group(2) for m in re.finditer(r"^\| `([a-z0-9_]+\.yaml)` \| ([a-z ]+) \|", text, re.M)}
    shipped = {p.name for p in (PROJECT / "config").glob("*.yaml")}
    assert set(rows) == shipped
    assert set(rows.values()) <= {"demo", "test case", "campaign", "input"}
