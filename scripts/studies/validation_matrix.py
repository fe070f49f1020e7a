"""Run the validation matrix and draw the continuum-vs-lattice comparison for README, 'What is validated (1D chain)'.

    .venv/bin/python scripts/studies/validation_matrix.py [--out DIR] [--workdir DIR]

Writes under ``--out`` (default ``results/validation_matrix``; the runs under ``--workdir``, default
``results/validation_matrix/runs``) ``validation_matrix.csv`` (one row per run: measured, lattice, continuum,
time-discrete values, timings) and ``continuum_vs_lattice.{png,pdf}``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.figures import plt, save_figure
from analysis.results import load_run, summary_row, timing_row
from analysis.theory import q_hat_continuum, q_hat_lattice
from grainsound.chain.jobs import run_points
from grainsound.chain.validation import CONTINUOUS_MATRIX, PULSE_MATRIX, validation_run

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "lammps_inputs" / "chain.lmp"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=ROOT / "results" / "validation_matrix")
    parser.add_argument("--workdir", default=ROOT / "results" / "validation_matrix" / "runs")
    args = parser.parse_args()
    out, work = Path(args.out), Path(args.workdir)
    out.mkdir(parents=True, exist_ok=True)
    runs = [validation_run(w, g, "continuous") for w, g in CONTINUOUS_MATRIX]
    runs += [validation_run(w, g, "pulse") for w, g in PULSE_MATRIX]
    paths = run_points(runs, work, TEMPLATE)
    rows = []
    for path in paths.values():
        result = load_run(path)
        row = {**summary_row(result), **timing_row(result)}
        row["k_hat_verlet"] = result.theory["k_hat_verlet"]
        row["alpha_hat_verlet"] = result.theory["alpha_hat_verlet"]
        rows.append(row)
    table = pd.DataFrame(rows)
    table.to_csv(out / "validation_matrix.csv", index=False, float_format="%.8g")
    print(table[["run_id", "n_grains", "k_rel_err", "alpha_rel_err", "n_fit", "energy_residual", "valid",
                 "wall_seconds", "atom_steps_per_second"]].to_string(index=False))

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3), constrained_layout=True)
    w = np.logspace(-2, np.log10(1.6), 200)
    for gamma, colour in zip((0.01, 0.3, 1.0, 10.0, 100.0), plt.cm.viridis(np.linspace(0, 0.9, 5))):
        lat, cont = q_hat_lattice(w, gamma), q_hat_continuum(w, gamma)
        axes[0].semilogx(w, 100 * (cont.real / lat.real - 1), color=colour, label=f"γ̂={gamma:g}")
        axes[1].semilogx(w, 100 * (cont.imag / lat.imag - 1), color=colour)
    for mode, marker in (("continuous", "o"), ("pulse", "s")):
        sub = table[table["mode"] == mode]
        axes[0].scatter(sub["omega_hat"], 100 * (sub["k_hat_continuum"] / sub["k_hat"] - 1), marker=marker,
                        facecolor="none", edgecolor="k", zorder=3, label=f"continuum / LAMMPS ({mode})")
        axes[1].scatter(sub["omega_hat"], 100 * (sub["alpha_hat_continuum"] / sub["alpha_hat"] - 1),
                        marker=marker, facecolor="none", edgecolor="k", zorder=3)
    axes[0].set(xlabel=r"$\hat\omega$", ylabel=r"$\hat k_{\rm continuum}/\hat k - 1$ (%)",
                title="wavenumber: long-wavelength formula vs exact lattice")
    axes[1].set(xlabel=r"$\hat\omega$", ylabel=r"$\hat\alpha_{\rm continuum}/\hat\alpha - 1$ (%)",
                title="attenuation")
    axes[0].legend(fontsize=7)
    save_figure(fig, out / "continuum_vs_lattice")


if __name__ == "__main__":
    main()
