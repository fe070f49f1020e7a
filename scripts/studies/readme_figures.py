"""Regenerate the figures (and the tables) that README.md and docs/*.md show from docs/figures/.

    .venv/bin/python scripts/studies/readme_figures.py --list            # which study makes which figure
    .venv/bin/python scripts/studies/readme_figures.py --fast            # only the figures with cheap inputs
    .venv/bin/python scripts/studies/readme_figures.py                   # all of them (hours: the campaigns)
    .venv/bin/python scripts/studies/readme_figures.py --only lr_table21.png --no-run   # copy what results/ holds

Every file in docs/figures that the documentation shows is made by one *producer*: a Snakemake sweep
(``snakemake --cores 2 --configfile config/<name>.yaml``) or a study script under scripts/studies/,
each writing under ``results/``.  This script runs the producers the chosen figures need (each once, in
dependency order: a study that reads a sweep's results runs after it; Snakemake skips what is up to
date) and then copies each figure from ``results/`` to its name in docs/figures.  Nothing in
docs/figures is written by any producer itself.  ``--no-run`` only copies (the producers ran before).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Producer:
    """One command that writes some of the figures' sources under ``results/``.

    Attributes
    ----------
    name : str
        Its id (the study script's or the sweep's name).
    command : tuple of str
        argv from the project root; ``python`` is this interpreter, ``snakemake`` is
        ``python -m snakemake --cores 2``.
    cost : str
        What it costs, with where the number comes from.
    cheap : bool
        True if ``--fast`` runs it (minutes on 2 cores, or seconds with no LAMMPS).
    needs : tuple of str
        Producers whose results it reads (run first).
    """

    name: str
    command: tuple[str, ...]
    cost: str
    cheap: bool = False
    needs: tuple[str, ...] = ()

    def argv(self) -> list[str]:
        head, *rest = self.command
        if head == "python":
            return [sys.executable, *rest]
        if head == "snakemake":
            return [sys.executable, "-m", "snakemake", "--cores", "2", *rest]
        raise ValueError(f"{self.name}: a command starts with python or snakemake, not {head!r}")


def _sweep(config: str, cost: str, cheap: bool = False, extra: tuple[str, ...] = (), name: str | None = None,
           needs: tuple[str, ...] = ()) -> Producer:
    stem = Path(config).stem
    return Producer(name or stem, ("snakemake", "--configfile", config, *extra), cost, cheap, needs)


def _study(script: str, *args: str, cost: str, cheap: bool = False, needs: tuple[str, ...] = ()) -> Producer:
    return Producer(script, ("python", f"scripts/studies/{script}.py", *args), cost, cheap, needs)


PRODUCERS = {p.name: p for p in [
    _study("validation_matrix", cost="19 chain runs through LAMMPS, a few minutes on 2 cores (README table)",
           cheap=True),
    _study("compare_models", cost="seconds, no LAMMPS", cheap=True),
    _sweep("config/thesis_packing.yaml", "one 10,000-disc packing, ~4 min on 1 core (README)", cheap=True),
    _study("packing_statistics", "--n-grains", "1024", "--seeds", "4", "--workers", "2",
           cost="48 packings of 1024 grains, 2D and 3D (docs/packings.md)"),
    _sweep("config/lr_packings.yaml", "216 packings of 2000 discs, 2-28 s each (docs/linear_response.md)"),
    _study("lr_attenuation_split", cost="70 s, 960 solves (docs/linear_response.md)", needs=("lr_packings",)),
    _study("lr_table21", cost="90 s (docs/linear_response.md)", needs=("lr_packings",)),
    _study("attenuation_budget", cost="38 min on one core: 3 solves × 90 points × 72 packings (docs/linear_response.md)",
           needs=("lr_packings",)),
    _study("lr_boson_peak", "--seeds", "1", "--split", "results/lr_attenuation_split/attenuation_split.csv",
           cost="140 s (docs/linear_response.md)", needs=("lr_packings", "lr_attenuation_split")),
    _sweep("config/thesis_2d_subset.yaml", "14.5 min wall, 0.43 core-hours (docs/waves.md)"),
    _sweep("config/thesis_2d_subset_coherent.yaml", "60 packings of 3000 discs + 1620 linear solves (docs/waves.md, "
           "'The ensemble-coherent campaign')"),
    _study("coherent_campaign", "results/thesis_2d_subset_coherent",
           cost="minutes: reads the 1620 run files, refits every point and its halves (docs/waves.md)",
           needs=("thesis_2d_subset_coherent",)),
    _study("waves_effective_medium", "results/thesis_2d_subset/waves_by_pressure.csv",
           cost="< 5 s (docs/waves.md)", needs=("thesis_2d_subset",)),
    Producer("waves_effective_medium_coherent",
             ("python", "scripts/studies/waves_effective_medium.py",
              "results/thesis_2d_subset_coherent/waves_by_pressure.csv"),
             "< 5 s (docs/waves.md)", needs=("thesis_2d_subset_coherent",)),
    _sweep("config/waves_fig51.yaml", "two 400-disc packings + 2 LAMMPS runs, 7 min at load 10 on 1 core "
           "(docs/waves.md)", cheap=True),
    _study("waves_envelope", cost="about 21 min wall on 2 shared cores (docs/waves.md)"),
    _study("fig52_modulation", cost="about 20 s wall, no LAMMPS beyond one 2000-disc packing (docs/waves.md)",
           cheap=True),
    _sweep("config/thesis_3d.yaml", "about 15 min wall on 2 cores: 30 packings of 3200 spheres + 720 solves "
           "(docs/waves.md, '3D campaign')"),
    Producer("coherent_campaign_thesis_3d", ("python", "scripts/studies/coherent_campaign.py", "results/thesis_3d"),
             "under a minute: reads the 720 run files (docs/waves.md, '3D campaign')", needs=("thesis_3d",)),
    _study("channel_width", cost="24 min wall: 30 packings of 3000–12,000 discs + 360 solves (docs/waves.md, "
           "'Channel width')"),
    _sweep("config/thesis_2d.yaml", "90 packings of 10,000 discs + 2430 linear solves (docs/waves.md, "
           "'The thesis-scale ensemble')"),
    Producer("coherent_campaign_thesis_2d", ("python", "scripts/studies/coherent_campaign.py", "results/thesis_2d"),
             "minutes: reads the 2430 run files, refits every point and its halves (docs/waves.md)",
             needs=("thesis_2d",)),
    _sweep("config/periodic_packings.yaml", "three 10⁵-disc periodic boxes, ≈ 14 min of one core each "
           "(docs/performance.md, 'Fully periodic square boxes')"),
    Producer("periodic_dos",
             ("python", "scripts/studies/plane_wave_damping.py", "--packings", "results/periodic_packings/packings",
              "--large", "none", "--out", "results/periodic_dos", "--speed-modes", "160"),
             "5–10 min per 10⁵-disc box: its lowest 160 modes and ≈ 13 mode counts (docs/plane_waves.md)",
             needs=("periodic_packings",)),
]}

#: docs/figures/<name> ← (producer, the file it writes under the project root)
FIGURES = {
    "continuum_vs_lattice.png": ("validation_matrix", "results/validation_matrix/continuum_vs_lattice.png"),
    "validation_matrix.csv": ("validation_matrix", "results/validation_matrix/validation_matrix.csv"),
    "models_vs_data.png": ("compare_models", "results/compare_models/models_vs_data.png"),
    "thesis_packing_force_network.png": ("thesis_packing", "results/thesis_packing/figures/packing_d2_p0.001_s1.png"),
    "packing_statistics.png": ("packing_statistics", "results/packing_statistics/packing_statistics.png"),
    "packing_statistics.csv": ("packing_statistics", "results/packing_statistics/packing_statistics.csv"),
    "packing_statistics_summary.csv": ("packing_statistics",
                                       "results/packing_statistics/packing_statistics_summary.csv"),
    "lr_attenuation_split.png": ("lr_attenuation_split", "results/lr_attenuation_split/lr_attenuation_split.png"),
    "lr_table21.png": ("lr_table21", "results/lr_table21/lr_table21.png"),
    "attenuation_budget.png": ("attenuation_budget", "results/attenuation_budget/attenuation_budget.png"),
    "lr_boson_peak.png": ("lr_boson_peak", "results/lr_boson_peak/lr_boson_peak.png"),
    "thesis_2d_subset_waves_dispersion.png": ("thesis_2d_subset",
                                              "results/thesis_2d_subset/figures/waves_dispersion.png"),
    "thesis_2d_subset_waves_displacement.png": ("thesis_2d_subset",
                                                "results/thesis_2d_subset/figures/waves_displacement.png"),
    "thesis_2d_subset_waves_amplitude.png": ("thesis_2d_subset",
                                             "results/thesis_2d_subset/figures/waves_amplitude.png"),
    "thesis_2d_subset_coherent_waves_dispersion.png": (
        "thesis_2d_subset_coherent", "results/thesis_2d_subset_coherent/figures/waves_dispersion.png"),
    "periodic_reduced_dos.png": ("periodic_dos", "results/periodic_dos/reduced_dos.png"),
    "coherent_campaign_attenuation.png": (
        "coherent_campaign", "results/coherent_campaign/thesis_2d_subset_coherent/coherent_attenuation.png"),
    "coherent_campaign_speed.png": (
        "coherent_campaign", "results/coherent_campaign/thesis_2d_subset_coherent/coherent_speed.png"),
    "coherent_campaign_fraction.png": (
        "coherent_campaign", "results/coherent_campaign/thesis_2d_subset_coherent/coherent_fraction.png"),
    "coherent_campaign_must_show.md": (
        "coherent_campaign", "results/coherent_campaign/thesis_2d_subset_coherent/must_show.md"),
    "waves_effective_medium.png": ("waves_effective_medium",
                                   "results/waves_effective_medium/thesis_2d_subset/waves_effective_medium.png"),
    "waves_effective_medium_coherent.png": (
        "waves_effective_medium_coherent",
        "results/waves_effective_medium/thesis_2d_subset_coherent/waves_effective_medium.png"),
    "waves_fig51_grain_motion.png": ("waves_fig51", "results/waves_fig51/figures/waves_grain_motion.png"),
    "waves_envelope_fig51.png": ("waves_envelope", "results/waves_envelope/waves_envelope_fig51.png"),
    "waves_envelope_spectrum.png": ("waves_envelope", "results/waves_envelope/waves_envelope_spectrum.png"),
    "waves_envelope.csv": ("waves_envelope", "results/waves_envelope/waves_envelope.csv"),
    "fig52_modulation.png": ("fig52_modulation", "results/fig52_modulation/fig52_modulation.png"),
    "thesis_3d_waves_dispersion.png": ("thesis_3d", "results/thesis_3d/figures/waves_dispersion.png"),
    "thesis_3d_waves_displacement.png": ("thesis_3d", "results/thesis_3d/figures/waves_displacement.png"),
    "thesis_2d_coherent_attenuation.png": (
        "coherent_campaign_thesis_2d", "results/coherent_campaign/thesis_2d/coherent_attenuation.png"),
    "thesis_2d_coherent_speed.png": (
        "coherent_campaign_thesis_2d", "results/coherent_campaign/thesis_2d/coherent_speed.png"),
    "thesis_2d_coherent_fraction.png": (
        "coherent_campaign_thesis_2d", "results/coherent_campaign/thesis_2d/coherent_fraction.png"),
    "thesis_2d_coherent_must_show.md": (
        "coherent_campaign_thesis_2d", "results/coherent_campaign/thesis_2d/must_show.md"),
    "thesis_3d_coherent_attenuation.png": (
        "coherent_campaign_thesis_3d", "results/coherent_campaign/thesis_3d/coherent_attenuation.png"),
    "thesis_3d_coherent_must_show.md": (
        "coherent_campaign_thesis_3d", "results/coherent_campaign/thesis_3d/must_show.md"),
    "channel_width.png": ("channel_width", "results/channel_width/channel_width.png"),
}


def producers_for(figures: list[str]) -> list[Producer]:
    """The producers the figures need, each once, every producer after those it reads."""
    order: list[str] = []

    def visit(name: str) -> None:
        for need in PRODUCERS[name].needs:
            visit(need)
        if name not in order:
            order.append(name)

    for figure in figures:
        visit(FIGURES[figure][0])
    return [PRODUCERS[name] for name in order]


def listing() -> str:
    """The table ``--list`` prints: figure, producer, its command, cost, and whether ``--fast`` makes it."""
    lines = ["figure (docs/figures/) | made by | command | cost | fast", "---|---|---|---|---"]
    for figure, (name, source) in FIGURES.items():
        p = PRODUCERS[name]
        lines.append(f"{figure} | {name} → {source} | {' '.join(p.command)} | {p.cost} | "
                     f"{'yes' if p.cheap else 'no'}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--list", action="store_true", help="print which study makes which figure and exit")
    parser.add_argument("--fast", action="store_true", help="only the figures whose producers are cheap")
    parser.add_argument("--only", nargs="+", metavar="FIGURE", choices=sorted(FIGURES), help="these figures")
    parser.add_argument("--no-run", action="store_true", help="copy from results/ without running any producer")
    parser.add_argument("--dry-run", action="store_true", help="print the commands and copies, do nothing")
    parser.add_argument("--results-root", type=Path, default=ROOT,
                        help="the folder whose results/ the figures are copied from (with --no-run)")
    parser.add_argument("--docs", type=Path, default=ROOT / "docs" / "figures", help="where the figures go")
    args = parser.parse_args(argv)
    if args.list:
        print(listing())
        return 0
    if args.results_root != ROOT and not args.no_run:
        parser.error("--results-root needs --no-run: the producers write under the project's results/")
    figures = args.only or list(FIGURES)
    if args.fast:
        figures = [f for f in figures if PRODUCERS[FIGURES[f][0]].cheap]
    if not args.no_run:
        for producer in producers_for(figures):
            print(f"[{producer.name}] {' '.join(producer.command)}   ({producer.cost})", flush=True)
            if not args.dry_run:
                subprocess.run(producer.argv(), cwd=ROOT, check=True)
    missing = [f for f in figures if not (args.results_root / FIGURES[f][1]).exists()]
    if missing and not args.dry_run:
        for f in missing:
            print(f"missing: {args.results_root / FIGURES[f][1]} (for {f}; run {FIGURES[f][0]})", file=sys.stderr)
        return 1
    for figure in figures:
        source = args.results_root / FIGURES[figure][1]
        print(f"{FIGURES[figure][1]} -> {args.docs.name}/{figure}")
        if not args.dry_run:
            args.docs.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, args.docs / figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
