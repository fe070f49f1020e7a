"""Jamming statistics of grainsound packings against the literature (docs/packings.md).

Builds 2D and 3D packings (N grains, several seeds, P̂ from 1e-4 to 1e-1) through the real
protocol and writes, under ``--out`` (default ``results/packing_statistics``),

    packing_statistics.csv          one row per packing (packings.csv columns)
    packing_statistics_summary.csv  per dimension and pressure: means and spreads
    packing_statistics.png/.pdf     φ, Z_nr − 2D and P̂ vs target

and prints the fitted jamming scalings (analysis.packing.jamming_scaling) and the mapping of
the thesis's rms-overlap "pressure" to P̂.

    python scripts/studies/packing_statistics.py [--n-grains 1024] [--seeds 4] [--workers 1]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.figures import plot_packing_sweep, save_figure
from analysis.packing import jamming_scaling
from analysis.results import PACKING_COLUMNS, load_packing, packing_row, provenance
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun

ROOT = Path(__file__).resolve().parents[2]
TEMPLATES = templates(ROOT / "lammps_inputs")

PRESSURES = [1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 1e-1]


def build(args) -> tuple[dict, float]:
    dim, n, pressure, seed, folder = args
    run = PackingRun(name="stats", dimension=dim, n_grains=n, pressure_target=pressure, seed=seed,
                     width_factor=10.0 if dim == 2 else 4.0)
    folder = Path(folder)
    start = time.perf_counter()
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    TEMPLATES, progress=lambda m: None)
    elapsed = time.perf_counter() - start
    print(f"  {run.run_id}: {elapsed:.1f} s", flush=True)
    return packing_row(load_packing(folder / "packing.h5")), elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n-grains", type=int, default=1024)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "packing_statistics")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        jobs = [(dim, args.n_grains, p, s, f"{tmp}/d{dim}_p{p:g}_s{s}")
                for dim in (2, 3) for p in PRESSURES for s in range(1, args.seeds + 1)]
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            results = list(pool.map(build, jobs))
    table = pd.DataFrame([r for r, _ in results], columns=PACKING_COLUMNS)
    table["wall_seconds"] = [t for _, t in results]
    table.to_csv(args.out / "packing_statistics.csv", index=False, float_format="%.10g")
    table["pressure_error"] = table["pressure"] / table["pressure_target"] - 1
    table["after_error"] = table["pressure_after_check"] / table["pressure_target"] - 1
    summary = table.groupby(["dimension", "pressure_target"]).agg(
        phi=("phi", "mean"), phi_sd=("phi", "std"), z=("z", "mean"), z_nr=("z_no_rattlers", "mean"),
        z_nr_sd=("z_no_rattlers", "std"), rattlers=("rattler_fraction", "mean"),
        max_abs_pressure_error=("pressure_error", lambda x: np.abs(x).max()),
        max_abs_after_error=("after_error", lambda x: np.abs(x).max()),
        max_force_residual=("max_force_residual", "max"), ke_max=("ke_max_per_grain", "max"),
        rms_overlap=("pressure_rms_overlap", "mean"), seconds=("wall_seconds", "mean")).reset_index()
    summary.to_csv(args.out / "packing_statistics_summary.csv", index=False, float_format="%.6g")
    save_figure(plot_packing_sweep(table, title=f"packing statistics, N = {args.n_grains}, {args.seeds} seeds"),
                args.out / "packing_statistics", provenance=provenance())
    print(summary.to_string(index=False))
    fits = {}
    for dim in (2, 3):
        fits[dim] = jamming_scaling(table, dim, args.n_grains)
        sub = summary[summary["dimension"] == dim]
        # the thesis's "pressure" sqrt(2 E_p / κ) (an rms overlap) against P̂: power law, inverted
        b, a = np.polyfit(np.log(sub["pressure_target"]), np.log(sub["rms_overlap"]), 1)
        fits[dim]["rms_overlap_law"] = {"prefactor": float(np.exp(a)), "exponent": float(b)}
        fits[dim]["thesis_pressure_to_p_hat"] = {str(x): float(np.exp((np.log(x) - a) / b)) for x in (0.1, 0.01)}
    print(json.dumps(fits, indent=2))
    (args.out / "packing_statistics_fits.json").write_text(json.dumps(fits, indent=2) + "\n")


if __name__ == "__main__":
    main()
