"""Projected cost of config/thesis_2d.yaml from its plan (no LAMMPS run).

    .venv/bin/python scripts/benchmarks/waves_campaign_cost.py \
        --packings results/thesis_2d_subset/packings --rate 3e6

Each run's schedule is planned exactly as the render job does (:func:`grainsound.waves.plan.plan_waves_run`)
on a measured packing of each pressure whose channel is stretched to the campaign's length
(the bounds' x_right moved; the speeds and the stiffest mode are intensive), and costed at
``--rate`` atom-steps per second per core (the 2D waves deck's measured rate, timings.csv).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import yaml

from analysis.results import load_packing
from grainsound.common.config import validate_config
from grainsound.waves.plan import expand, packing_bounds, plan_waves_run

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "thesis_2d.yaml")
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "thesis_2d_subset" / "packings")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--rate", type=float, default=3.0e6, help="atom-steps per second per core")
    args = parser.parse_args()
    config = validate_config(yaml.safe_load(args.config.read_text()))
    bounds = {}
    total_steps = 0.0
    per_pressure = {}
    for run in expand(config):
        if run.pressure not in bounds:
            packing = load_packing(args.packings / f"d2_p{run.pressure:g}_s{args.seed}" / "packing.h5")
            b = packing_bounds(packing)
            scale = config["n_grains"] / len(packing.grains["diameters"])
            bounds[run.pressure] = dataclasses.replace(b, x_right=b.x_left + b.length * scale)
        plan = plan_waves_run(run, bounds[run.pressure])
        atom_steps = plan.n_steps * config["n_grains"]
        total_steps += atom_steps
        per_pressure[run.pressure] = per_pressure.get(run.pressure, 0.0) + atom_steps
    hours = total_steps / args.rate / 3600
    print(f"{len(expand(config))} runs, {total_steps:.3g} atom-steps, {hours:.1f} core-hours at {args.rate:.2g}/s")
    for p, steps in per_pressure.items():
        print(f"  P̂ = {p:g}: {steps:.3g} atom-steps, {steps / args.rate / 3600:.1f} core-hours")


if __name__ == "__main__":
    main()
