"""What an ensemble-coherent waves campaign shows: reliability, honest errors, the crossover ω̂γ̂*.

    .venv/bin/python scripts/studies/coherent_campaign.py results/thesis_2d_subset_coherent

Reads every run file of the waves sweep in the folder (the per-seed fields), rebuilds its
ensemble-coherent table with the summary's own code (``analysis.coherent.coherent_table``; checked
against the folder's ``waves_coherent.csv`` when the summary exists, used instead of it while a
campaign is still running), and writes under ``results/coherent_campaign/<sweep>/``:

* ``must_show.md``: reliable points of the (P̂, ω̂, γ̂) grid and why the others fail, the seeds the
  errors ask for, the halves agreement, the crossover per pressure ± its jackknife error beside the
  chain's, ξ̂, and ℓ̂, k̂ℓ̂ at the smallest γ̂ (``analysis.coherent_campaign.must_show``);
* ``halves.csv`` (each half its own window), ``halves_common.csv`` (both over the shorter),
  ``crossover.csv``, ``extinction.csv``, ``waves_coherent.csv`` (the table used);
* ``coherent_attenuation.png`` (Fig. 4.8: α̂(ω̂) per P̂, the three γ̂, ω̂² and ω̂^½ guides, the
  crossover), ``coherent_speed.png`` (Fig. 4.9: ĉ/c_L), ``coherent_fraction.png`` (|⟨Z⟩|²/⟨|Z|²⟩ along
  x at one point, ``--point``), each also as PDF.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from analysis import layout
from analysis.atomic import atomic_write_csv
from analysis.coherent import POINT_KEYS, WAVES_COHERENT_COLUMNS, coherent_table
from analysis.coherent_campaign import (crossover_table, extinction_at_smallest_damping, halves_agreement,
                                        must_show, point_ensembles)
from analysis.figures import coherent_campaign_figure, plot_coherent_fraction, save_figure
from analysis.results import load_waves_run
from grainsound.waves.summary import realisation

ROOT = Path(__file__).resolve().parents[2]


def load_realisations(folder: Path, packings: set[str] | None = None):
    """Every finished run of the sweep (of ``packings`` only, if given): its realisation and its packing's c_L."""
    realisations, c_l = [], {}
    for path in sorted((folder / "waves").glob(f"*/{layout.LINEAR_H5}")) + \
            sorted((folder / "waves").glob(f"*/{layout.RESULT_H5}")):
        # a run folder is named after its packing first (grainsound.waves.spec): skip others unread
        if packings is not None and not any(path.parent.name.startswith(f"{p}_") for p in packings):
            continue
        result = load_waves_run(path)
        if packings is not None and result.parameters["packing_id"] not in packings:
            continue
        realisations.append(realisation(result))
        c_l.setdefault(float(result.parameters["pressure"]), []).append(float(result.packing.get("c_L_hat", math.nan)))
    return realisations, {p: float(np.nanmean(v)) for p, v in c_l.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a waves sweep's results folder")
    parser.add_argument("--out", type=Path, default=None, help="default results/coherent_campaign/<sweep>")
    parser.add_argument("--point", type=float, nargs=3, metavar=("P", "OMEGA", "GAMMA"), default=None,
                        help="the point of the coherent-fraction figure (default: lowest P̂, smallest γ̂, ω̂ = 0.5)")
    parser.add_argument("--packings", nargs="+", default=None, metavar="PACKING_ID",
                        help="only the runs of these packings (e.g. the ones a running campaign has finished)")
    args = parser.parse_args(argv)
    out = args.out or ROOT / "results" / "coherent_campaign" / args.folder.resolve().name
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    realisations, c_l = load_realisations(args.folder, set(args.packings) if args.packings else None)
    print(f"{len(realisations)} runs loaded in {time.perf_counter() - start:.0f} s", flush=True)
    ensembles = point_ensembles(realisations)
    written = args.folder / "waves_coherent.csv"
    if written.exists() and not args.packings:
        table = pd.read_csv(written)
        profiles = pd.read_csv(args.folder / "waves_coherent_profiles.csv")
        rows = {tuple(r[k] for k in POINT_KEYS): r for _, r in table.iterrows()}
        missing = [e.point for e in ensembles if e.point not in rows]
        if missing:
            print(f"waves_coherent.csv lacks {len(missing)} points of the run files, e.g. {missing[0]}",
                  file=sys.stderr)
            return 1
        difference = max(abs(e.wave().alpha_hat - rows[e.point]["alpha_hat"]) / abs(rows[e.point]["alpha_hat"])
                         for e in ensembles if math.isfinite(e.wave().alpha_hat))
        print(f"the run files reproduce waves_coherent.csv: max relative α̂ difference {difference:.1e}", flush=True)
        if not difference < 1e-9:
            return 1
    else:
        print("the table is rebuilt from the run files used (no waves_coherent.csv yet, or a subset of packings)")
        table, profiles = coherent_table(realisations)
    atomic_write_csv(pd.DataFrame(table, columns=WAVES_COHERENT_COLUMNS), out / "waves_coherent.csv")
    halves = halves_agreement(ensembles)
    atomic_write_csv(halves, out / "halves.csv")
    halves_common = halves_agreement(ensembles, window="common")
    atomic_write_csv(halves_common, out / "halves_common.csv")
    crossover = crossover_table(ensembles)
    atomic_write_csv(crossover, out / "crossover.csv")
    atomic_write_csv(extinction_at_smallest_damping(table), out / "extinction.csv")
    text = must_show(table, halves, crossover, halves_common=halves_common)
    (out / "must_show.md").write_text(f"# {args.folder.resolve().name}: {len(realisations)} runs, "
                                      f"{int(table['n_seeds'].max())} seeds per point\n\n" + text)
    print(text)
    save_figure(coherent_campaign_figure(table, crossover), out / "coherent_attenuation")
    save_figure(coherent_campaign_figure(table, c_l=c_l, quantity="speed"), out / "coherent_speed")
    if args.point:
        point = dict(zip(("pressure", "omega_hat", "gamma_hat"), args.point))
    else:
        omegas = np.sort(table["omega_hat"].unique())
        point = {"pressure": float(table["pressure"].min()), "gamma_hat": float(table["gamma_hat"].min()),
                 "omega_hat": float(omegas[np.argmin(np.abs(omegas - 0.5))])}
    ax = plot_coherent_fraction(profiles, point)
    save_figure(ax.figure, out / "coherent_fraction")
    print(f"c_L per P̂: {c_l}; written to {out} in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
