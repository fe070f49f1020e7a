"""Channel width: the ensemble-coherent α̂ against the channel's width L_y at one pressure.

    PYTHONPATH=$PWD .venv/bin/python scripts/studies/channel_width.py [--widths 10 20 40] [--seeds 10]

A waves channel of width factor W is about 1.4 W d wide (L_y, the box's y length) and N d/W long; the
thesis's is W = 10 (14 d).  Below its transverse cut-on 2πc_T/L_y only the y-uniform mode propagates and
the channel is quasi-1D: what is scattered stays in the channel's one longitudinal mode.  Per W of
``--widths`` (N = ``--length`` × W, the same channel length): ``--seeds`` packings at P̂ = ``--pressure``
(the project's packing job, :func:`grainsound.packing.jobs.cached_packing`), every (ω̂, γ̂) of
``--omegas`` × ``--gammas`` solved by the linear engine exactly as ``engine: linear`` sweeps do
(:func:`grainsound.waves.jobs.solve_linear_batch`: auto absorber and amplitude, coherent 1 d slabs), and
the ensemble-coherent wave of each point (:func:`analysis.coherent.coherent_table`, jackknife errors over
the seeds).  Beside each point: L_y/λ_T, the transverse wavelengths across the channel at that ω̂
(λ_T = 2πc_T/ω̂, c_T of ``--c-transverse``: the periodic boxes' at this pressure, docs/plane_waves.md), and
whether ω̂ is below the cut-on.  Writes ``channel_width.csv`` and ``channel_width.png`` under ``--work``
(``results/channel_width``); the packings and run files stay there, so a second call only re-reads.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from analysis.coherent import coherent_table
from analysis.figures import save_figure
from analysis.results import is_complete, load_packing, load_waves_run
from grainsound.common.config import validate_config
from grainsound.packing.jobs import cached_packing
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun
from grainsound.waves.jobs import solve_linear_batch
from grainsound.waves.plan import linear_batches
from grainsound.waves.summary import realisation

ROOT = Path(__file__).resolve().parents[2]


def _config(n_grains: int, width: float, args) -> dict:
    """The waves sweep of one width, with the thesis-scale campaign's settings (config/thesis_2d.yaml)."""
    return validate_config({
        "name": "channel_width", "system": "waves", "engine": "linear", "dimension": 2, "n_grains": n_grains,
        "packing": {"width_factor": width},
        "drive": {"mode": "continuous", "amplitude": "auto", "ramp_periods": 2, "lockin_periods": 4,
                  "samples_per_period": 32},
        "timestep": {"tolerance": 1e-2},
        "waves": {"absorber_length": "auto", "slab_width": 1.0, "slab_average": "coherent"},
        "sweep": {"pressure": [args.pressure], "seed": list(range(1, args.seeds + 1)), "omega_hat": args.omegas,
                  "gamma_hat": args.gammas}})


def _width_runs(width: float, args) -> tuple[list, float]:
    """Build (or reuse) the packings of one width, solve its runs; (realisations, mean L_y)."""
    n_grains = int(round(args.length * width))
    config = _config(n_grains, width, args)
    folder = args.work / f"w{width:g}"
    loaded, widths = [], []
    for batch in linear_batches(config):
        seed = batch.runs[0].seed
        spec = PackingRun(name="channel_width", dimension=2, n_grains=n_grains, pressure_target=args.pressure,
                          seed=seed, width_factor=width)
        h5 = cached_packing(spec, folder / "packings" / batch.packing_id, templates(ROOT / "lammps_inputs"))
        widths.append(float(np.asarray(load_packing(h5).box_lengths, float)[1]))
        results = [folder / "waves" / run.run_id / "linear.h5" for run in batch.runs]
        if not all(is_complete(r) for r in results):
            for r in results:
                r.parent.mkdir(parents=True, exist_ok=True)
            start = time.perf_counter()
            solve_linear_batch(batch.as_dict(), h5, results)
            print(f"W = {width:g}, seed {seed}: {len(results)} solves of {n_grains} discs in "
                  f"{time.perf_counter() - start:.1f} s", flush=True)
        loaded += [realisation(load_waves_run(r)) for r in results]
    return loaded, float(np.mean(widths))


def _figure(table, args) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gammas = sorted(table["gamma_hat"].unique())
    fig, axes = plt.subplots(1, len(gammas), figsize=(5.2 * len(gammas), 4.2), squeeze=False, sharey=True)
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(args.omegas)))
    for ax, gamma in zip(axes[0], gammas):
        for colour, omega in zip(colours, sorted(table["omega_hat"].unique())):
            rows = table[(table["gamma_hat"] == gamma) & (table["omega_hat"] == omega)].sort_values("L_y")
            ref = rows["alpha_hat"].iloc[-1]
            ok = rows["reliable"].astype(bool)
            ax.errorbar(rows["L_y"], rows["alpha_hat"] / ref, yerr=rows["alpha_hat_err"] / ref, color=colour,
                        marker="o", mfc="none", ls="-", lw=1, capsize=2, label=f"ω̂ = {omega:g}")
            ax.plot(rows["L_y"][ok], (rows["alpha_hat"] / ref)[ok], "o", color=colour)
        ax.axhline(1.0, color="0.6", lw=0.8)
        ax.set_xscale("log")
        ax.set_xticks(sorted(table["L_y"].unique()), [f"{v:.0f}" for v in sorted(table["L_y"].unique())])
        ax.minorticks_off()
        ax.set_xlabel("channel width $L_y$ ($d_{small}$)")
        ax.set_title(f"γ̂ = {gamma:g}")
    axes[0][0].set_ylabel("coherent α̂ / α̂ of the widest channel")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"channel width at P̂ = {args.pressure:g}: {args.seeds} seeds per width, jackknife errors; "
                 "filled: reliable", fontsize=9)
    fig.tight_layout()
    save_figure(fig, args.work / "channel_width")
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--work", type=Path, default=ROOT / "results" / "channel_width")
    parser.add_argument("--widths", type=float, nargs="+", default=[10.0, 20.0, 40.0])
    parser.add_argument("--length", type=float, default=300.0, help="channel length N/W (d_small)")
    parser.add_argument("--pressure", type=float, default=0.0058)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--omegas", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.3, 0.5, 1.0])
    parser.add_argument("--gammas", type=float, nargs="+", default=[0.1, 1.0])
    parser.add_argument("--c-transverse", type=float, default=0.204,
                        help="c_T at --pressure: 0.238 at P̂ = 1e-2 and 0.124 at 1e-3 in the periodic boxes "
                             "(docs/linear_response.md), log-interpolated to 0.0058")
    args = parser.parse_args()
    start = time.perf_counter()
    import pandas as pd

    tables = []
    for width in args.widths:
        runs, l_y = _width_runs(width, args)
        table, _ = coherent_table(runs)
        table.insert(0, "width_factor", width)
        table.insert(1, "L_y", l_y)
        table["cut_on"] = 2.0 * math.pi * args.c_transverse / l_y
        table["L_y_over_lambda_T"] = l_y * table["omega_hat"] / (2.0 * math.pi * args.c_transverse)
        tables.append(table)
    table = pd.concat(tables, ignore_index=True)
    args.work.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.work / "channel_width.csv", index=False)
    print(f"\n| γ̂ | ω̂ | " + " | ".join(f"W = {w:g} (L_y = {t['L_y'].iloc[0]:.1f} d, cut-on {t['cut_on'].iloc[0]:.3f})"
                                          for w, t in zip(args.widths, tables)) + " |")
    print("|---|---|" + "---|" * len(tables))
    for gamma in args.gammas:
        for omega in args.omegas:
            cells = []
            for t in tables:
                r = t[(t["gamma_hat"] == gamma) & (t["omega_hat"] == omega)].iloc[0]
                cells.append(f"{r['alpha_hat']:.4g} ± {r['alpha_hat_err']:.2g}{'' if r['reliable'] else ' (u)'}, "
                             f"L_y/λ_T {r['L_y_over_lambda_T']:.2g}")
            print(f"| {gamma:g} | {omega:g} | " + " | ".join(cells) + " |")
    _figure(table, args)
    print(f"(u): not reliable.  Written to {args.work} in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
