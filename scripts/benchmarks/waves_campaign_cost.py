"""Projected cost of config/thesis_2d.yaml from its plan and the cost model's calibration (no LAMMPS run).

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/waves_campaign_cost.py \
        --packings results/thesis_2d_subset/packings [--engine lammps|linear] [--rate 3e6]

Each run's schedule is planned exactly as the render job does (:func:`grainsound.waves.plan.plan_waves_run`)
on a measured packing of each pressure whose channel is stretched to the campaign's length
(the bounds' x_right moved; the speeds and the stiffest mode are intensive).  ``--engine lammps``
(default) costs the atom-steps at ``--rate`` atom-steps per second per core, or, without ``--rate``,
every job (render, run, extract) with the calibration ``workflow/cost_rates.json``
(:func:`grainsound.common.cost.job_cpu_seconds`, as ``snakemake ... estimate``); ``--engine linear``
costs one ``solve_waves_linear`` job per packing, the campaign's grains × its runs, with the calibration.
This is ``snakemake --configfile config/thesis_2d.yaml [--config engine=linear] estimate`` without
building the campaign's 10⁴-disc packings first, and without the crop (``waves.crop: auto`` cuts a run
where its wave has decayed, which needs the packing itself): an upper bound for LAMMPS; once the packings
exist, ``snakemake estimate`` plans every run as the render job does, cropped.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import yaml

from analysis.results import load_packing
from grainsound.common.config import validate_config
from grainsound.common.cost import RATES_FILE, job_cpu_seconds, load_rates
from grainsound.waves.plan import expand, linear_batches, packing_bounds, plan_waves_run

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "thesis_2d.yaml")
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "thesis_2d_subset" / "packings")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--engine", choices=["lammps", "linear"], default="lammps")
    parser.add_argument("--rate", type=float, default=None, help="atom-steps per second per core (lammps only)")
    parser.add_argument("--rates", type=Path, default=ROOT / RATES_FILE, help="the cost model's calibration")
    args = parser.parse_args()
    raw = yaml.safe_load(args.config.read_text())
    raw["engine"] = args.engine
    config = validate_config(raw)
    rates = load_rates(args.rates)
    n_grains = config["n_grains"]
    if args.engine == "linear":
        batches = linear_batches(config)
        cpu = sum(job_cpu_seconds(rates, "solve_waves_linear", n_grains * len(b.runs)) for b in batches)
        runs = sum(len(b.runs) for b in batches)
        print(f"{runs} linear runs in {len(batches)} solve_waves_linear jobs, {n_grains * runs:.3g} grain-solves: "
              f"{cpu / 3600:.3f} core-hours ({cpu:.0f} core-s; calibration "
              f"{rates['provenance'].get('linear', rates['provenance']).get('date', '?')})")
        return
    bounds = {}
    total_steps, total_cpu = 0.0, 0.0
    per_pressure = {}
    for run in expand(config):
        if run.pressure not in bounds:
            packing = load_packing(args.packings / f"d2_p{run.pressure:g}_s{args.seed}" / "packing.h5")
            b = packing_bounds(packing)
            scale = n_grains / len(packing.grains["diameters"])
            bounds[run.pressure] = dataclasses.replace(b, x_right=b.x_left + b.length * scale)
        plan = plan_waves_run(run, bounds[run.pressure])
        atom_steps = plan.n_steps * n_grains
        frames = (plan.n_steps - plan.sample_start) // plan.timestep.sample_every + 1
        total_steps += atom_steps
        per_pressure[run.pressure] = per_pressure.get(run.pressure, 0.0) + atom_steps
        total_cpu += (job_cpu_seconds(rates, "render_waves_deck", 0.0) + job_cpu_seconds(rates, "run_waves", atom_steps)
                      + job_cpu_seconds(rates, "extract_waves", n_grains * frames))
    n_runs = len(expand(config))
    if args.rate:
        hours = total_steps / args.rate / 3600
        print(f"{n_runs} runs, {total_steps:.3g} atom-steps, {hours:.1f} core-hours at {args.rate:.2g}/s")
        for p, steps in per_pressure.items():
            print(f"  P̂ = {p:g}: {steps:.3g} atom-steps, {steps / args.rate / 3600:.1f} core-hours")
    else:
        print(f"{n_runs} runs (whole channels, no crop), {total_steps:.3g} atom-steps: {total_cpu / 3600:.1f} core-hours (render, run, extract "
              f"with the calibration of {rates['provenance'].get('date', '?')}: run_waves at "
              f"{rates['jobs']['run_waves']['rate']:.3g} atom-steps/CPU s)")


if __name__ == "__main__":
    main()
