"""A LAMMPS subset of the campaign, against the linear engine on the same packings.

    .venv/bin/python scripts/studies/waves_lammps_subset.py
    .venv/bin/python scripts/studies/waves_lammps_subset.py --config config/thesis_2d_lammps.yaml \
        --sweep results/thesis_2d_lammps --out results/waves_lammps_subset/thesis_2d_lammps.csv

With ``--sweep`` the LAMMPS runs are those a Snakemake sweep of ``--config`` already made (its run
files are read, nothing is run here; every point and seed of the config unless ``--points``/``--seed``
narrow it), so the comparison and the measured cost are the workflow's own.

For each pressure of ``--config`` (seed ``--seed``) and each (ω̂, γ̂) of ``--points``: one LAMMPS run
through the real jobs (render → run → extract, :func:`grainsound.waves.jobs.run_point`) on the
campaign's packing, with the config's drive and absorber; then the same run's linear solutions,
continuous time (what ``engine: linear`` reports) and time-discrete at the run's Δt̂ (the exact model
of the deck), fitted by the pipeline's :func:`analysis.waves.fit_field` with the same window rules.
The LAMMPS runs go to ``results/waves_lammps_subset/<config name>/runs/``; writes ``--out`` (default
``results/waves_lammps_subset/lammps_subset.csv``) and prints the table of docs/waves.md.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np
import yaml

from analysis.linear_response import LinearSystem, driven_response
from analysis.results import load_packing, load_waves_run
from analysis.waves import fit_field, fit_slabs
from grainsound.common.config import validate_config
from grainsound.waves.plan import WALL_SKIP, absorber_damping, expand, packing_bounds, resolve_run
from grainsound.waves.crop import packing_for_run
from grainsound.waves.jobs import run_point

ROOT = Path(__file__).resolve().parents[2]


def _linear_fit(run, packing, plan=None):
    """The linear steady state of ``run`` fitted like a run: continuous time, or with ``plan`` (a LAMMPS
    run's plan) the time-discrete one at its Δt̂ with the coefficients its deck integrated (κ̂', γ̂' of the
    corrected dashpot, ``grainsound.common.timestep``): the exact model of that run."""
    g = packing.grains
    walls, rattler = np.asarray(g["walls"]), np.asarray(g["rattler"], bool)
    x0 = np.asarray(g["positions"], float)[:, 0]
    dt_hat = None if plan is None else float(plan["dt_hat"])
    kappa = 1.0 if plan is None else float(plan.get("kappa_deck", 1.0))
    gamma = run.gamma_hat if plan is None else float(plan.get("gamma_deck", run.gamma_hat))
    system = LinearSystem.from_packing(packing, kappa=kappa)
    b = packing_bounds(packing)
    resp = driven_response(system, run.omega_hat, gamma, dt_hat=dt_hat, eta=absorber_damping(run, x0, walls))
    z = 1j * run.amplitude * resp.x_amplitude
    return fit_field(z, x0, walls == 0, rattler, run.omega_hat, x_left=b.x_left, x_right=b.x_right, d_max=b.d_max,
                     slab_width=run.slab_width, wall_skip=WALL_SKIP, absorber_length=run.absorber_length,
                     snr=np.abs(z) / (1e-13 * np.abs(z).max()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "thesis_2d_subset.yaml")
    parser.add_argument("--seed", type=int, default=None, help="one seed (default 1; with --sweep every seed)")
    parser.add_argument("--points", type=str, nargs="+", default=None,
                        help="omega:gamma (default 0.5:1 1:0.3; with --sweep every point of the config)")
    parser.add_argument("--sweep", type=Path, default=None,
                        help="a Snakemake sweep folder of --config whose LAMMPS runs are read instead of run")
    parser.add_argument("--start", choices=("rest", "linear"), default=None,
                        help="override the config's drive.start (rest: ramped from rest; linear: on the linear steady state)")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "waves_lammps_subset" / "lammps_subset.csv")
    args = parser.parse_args()
    raw = yaml.safe_load(args.config.read_text())
    raw["engine"] = "lammps"
    if args.start is not None:
        raw.setdefault("drive", {})["start"] = args.start
    # the packings are read from the sweep that built them; whether all of them exist is not this
    # script's question (it compares what has run), so the config is validated without the reuse check
    packings_source = raw.pop("packings_from", None) or raw["name"]
    if args.seed is not None or args.sweep is None:
        raw["sweep"]["seed"] = [1 if args.seed is None else args.seed]
    config = validate_config(raw)
    point_list = args.points if args.points is not None else (None if args.sweep is not None else ["0.5:1", "1:0.3"])
    points = None if point_list is None else {tuple(float(v) for v in p.split(":")) for p in point_list}
    # the campaign's packings (read only)
    base = ROOT / "results" / packings_source
    runs = ROOT / "results" / "waves_lammps_subset" / config["name"] / "runs"
    rows = []
    for run in expand(config):
        if points is not None and (run.omega_hat, run.gamma_hat) not in points:
            continue
        folder = base / "packings" / run.packing_id
        start = time.perf_counter()
        done = (args.sweep / "waves" / run.run_id if args.sweep is not None else runs / run.run_id) / "result.h5"
        if args.sweep is not None and not done.exists():
            print(f"{run.run_id}: not in {args.sweep} (not run yet), left out", flush=True)
            continue
        if done.exists():  # rerun the comparison only
            result = load_waves_run(done)
        else:
            result = load_waves_run(run_point(run, runs / run.run_id,
                                              ROOT / "lammps_inputs" / "waves.lmp", folder / "packing.h5",
                                              folder / "packing.data"))
        wall = float(result.run.get("wall_seconds", time.perf_counter() - start))
        packing = load_packing(folder / "packing.h5")
        run = resolve_run(run, packing_bounds(packing))  # the auto values as the run resolved them
        lin = _linear_fit(run, packing).fit
        # the deck's model: the channel the run simulated (cropped where its plan says)
        disc_field = _linear_fit(run, packing_for_run(packing, result.plan), plan=result.plan)
        disc = disc_field.fit
        f = result.fit
        # the time-discrete solve fitted over the LAMMPS run's own window (the engines' like-for-like test)
        g = result.grains()
        z_disc = disc_field.grains["amplitude_real"] + 1j * disc_field.grains["amplitude_imag"]
        if not (np.isfinite(f["fit_x_min"]) and np.isfinite(f["fit_x_max"])):
            # no steady window (e.g. the start-up transient still in the first slabs): nothing to compare
            print(f"P̂={run.pressure:g} ω̂={run.omega_hat:g} γ̂={run.gamma_hat:g}: LAMMPS run has no fit window "
                  f"({f['reliability']}); health: {result.health['reason']} (departure from the linear field "
                  f"{result.health.get('linear_departure', float('nan')):.2g})", flush=True)
            continue
        same = fit_slabs(g["x0"], z_disc, (g["walls"] == 0) & ~g["rattler"].astype(bool), run.slab_width,
                         f["fit_x_min"], f["fit_x_max"], omega_hat=run.omega_hat, average=run.slab_average)
        row = {"pressure": run.pressure, "seed": run.seed, "omega_hat": run.omega_hat, "gamma_hat": run.gamma_hat,
               "dt_hat": result.plan["dt_hat"], "n_steps": result.run["n_steps"], "wall_seconds": wall,
               "n_atoms": result.run.get("n_atoms", len(g["x0"])), "cropped_at": result.plan.get("crop_x_cut", float("nan")),
               "reliable": f["reliable"] and result.health["valid"], "contacts_changed_backbone":
               result.health["contacts_changed_backbone"],
               "linear_departure": result.health.get("linear_departure", float("nan")), "fit_x_min": f["fit_x_min"],
               "fit_x_max": f["fit_x_max"],
               "window_wavelengths": (f["fit_x_max"] - f["fit_x_min"]) * f["k_hat"] / (2 * np.pi),
               "k_lammps": f["k_hat"], "k_lammps_err": f["k_hat_err"], "alpha_lammps": f["alpha_hat"],
               "alpha_lammps_err": f["alpha_hat_err"], "k_linear": lin.k_hat, "alpha_linear": lin.alpha_hat,
               "k_discrete": disc.k_hat, "alpha_discrete": disc.alpha_hat, "linear_fit_x_max": lin.fit_x_max,
               "k_discrete_same_window": same.k_hat, "alpha_discrete_same_window": same.alpha_hat,
               "k_rel_diff_same_window": f["k_hat"] / same.k_hat - 1,
               "alpha_rel_diff_same_window": f["alpha_hat"] / same.alpha_hat - 1}
        rows.append(row)
        print(f"P̂={run.pressure:g} ω̂={run.omega_hat:g} γ̂={run.gamma_hat:g}: LAMMPS k̂={f['k_hat']:.5g}±{f['k_hat_err']:.2g} "
              f"α̂={f['alpha_hat']:.5g}±{f['alpha_hat_err']:.2g} window {f['fit_x_min']:.4g}–{f['fit_x_max']:.4g} "
              f"({row['window_wavelengths']:.2f} wavelengths; reliable "
              f"{row['reliable']}); linear k̂={lin.k_hat:.5g} α̂={lin.alpha_hat:.5g} (to {lin.fit_x_max:.4g}); "
              f"time-discrete k̂={disc.k_hat:.5g} α̂={disc.alpha_hat:.5g}; same window: k̂ {row['k_rel_diff_same_window']:+.2e}, "
              f"α̂ {row['alpha_rel_diff_same_window']:+.2e}; {wall:.0f} s, {row['n_steps']} steps",
              flush=True)
    if not rows:
        print(f"no run had a fit window: nothing written to {args.out}")
        return
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main()
