"""The corrected dashpot against the uncorrected one, same points, same run (docs/performance.md, 'The corrected dashpot').

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/dashpot.py [--workers 2] [--json out.json]

For each of the 9 points of ``config/perf_sweep.yaml`` (N ≤ 2500 sized per point, the production
path render → LAMMPS → extract, ``grainsound.chain.jobs.run_point``) it runs the point twice,
``timestep.dashpot_correction`` on and off, and prints: steps per drive period and what limits Δt̂,
thesis eq. 3.1's steps per period (γ̂ < 2), the run's steps and atom-steps, the LAMMPS loop time,
k̂ and α̂ against the exact lattice, and the energy-balance residual.  Ratios are within this run
(same machine load; the load average is printed).  Then the plan alone (no run) for points near
the crossover ω̂γ̂ ≈ 1.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import tempfile
from pathlib import Path

import yaml

from analysis.results import load_run
from grainsound.chain.jobs import run_points
from grainsound.chain.validation import validation_run
from grainsound.common.timestep import plan_timestep

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config" / "perf_sweep.yaml"
TEMPLATE = ROOT / "lammps_inputs" / "chain.lmp"


def eq31_steps(omega_hat: float, gamma_hat: float) -> float:
    """Steps per drive period at thesis eq. 3.1, Δt = 0.002·2π/√(1 − γ̂²/4); NaN for γ̂ ≥ 2."""
    if gamma_hat >= 2:
        return math.nan
    return 2 * math.pi / omega_hat / (0.002 * 2 * math.pi / math.sqrt(1 - gamma_hat**2 / 4))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    config = yaml.safe_load(CONFIG.read_text())
    sweep = config["sweep"]
    points = [(w, g) for w in sweep["omega_hat"] for g in sweep["gamma_hat"]]
    print(f"load average before: {os.getloadavg()}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        results = {}
        for corrected in (True, False):
            runs = [dataclasses.replace(validation_run(w, g), n_grains=int(config["n_grains"]), name=config["name"],
                                        dashpot_correction=corrected) for w, g in points]
            paths = run_points(runs, Path(tmp) / ("on" if corrected else "off"), TEMPLATE, workers=args.workers)
            for run in runs:
                r = load_run(paths[run.run_id])
                results[(run.omega_hat, run.gamma_hat, corrected)] = r
        print(f"load average after: {os.getloadavg()}")
    head = (f"{'ω̂':>4} {'γ̂':>5} {'corr':>5} {'steps/T':>7} {'limit':>10} {'eq3.1':>6} {'N':>5} {'steps':>8} "
            f"{'atom-steps':>10} {'loop s':>7} {'k̂ err':>9} {'α̂ err':>9} {'E res':>8} valid")
    print(head)
    for w, g in points:
        for corrected in (True, False):
            r = results[(w, g, corrected)]
            p, f, th, h = r.plan, r.fit, r.theory, r.health
            row = {"omega_hat": w, "gamma_hat": g, "corrected": corrected, "steps_per_period": p["steps_per_period"],
                   "limited_by": p["limited_by"], "eq31_steps_per_period": eq31_steps(w, g),
                   "n_grains": p["n_grains"], "n_steps": p["n_steps"], "atom_steps": p["n_grains"] * p["n_steps"],
                   "loop_s": r.run.get("loop_seconds", math.nan),
                   "k_err": f["k_hat"] / th["k_hat_lattice"] - 1, "alpha_err": f["alpha_hat"] / th["alpha_hat_lattice"] - 1,
                   "energy_residual": h["energy_residual"], "valid": bool(h["valid"])}
            rows.append(row)
            print(f"{w:>4} {g:>5} {('on' if corrected else 'off'):>5} {row['steps_per_period']:>7} "
                  f"{row['limited_by']:>10} {row['eq31_steps_per_period']:>6.0f} {row['n_grains']:>5} "
                  f"{row['n_steps']:>8} {row['atom_steps']:>10.3g} {row['loop_s']:>7.2f} {row['k_err']:>+9.1e} "
                  f"{row['alpha_err']:>+9.1e} {row['energy_residual']:>8.1e} {row['valid']}")
    on = [r for r in rows if r["corrected"]]
    off = [r for r in rows if not r["corrected"]]
    total_on, total_off = sum(r["atom_steps"] for r in on), sum(r["atom_steps"] for r in off)
    loop_on, loop_off = sum(r["loop_s"] for r in on), sum(r["loop_s"] for r in off)
    print(f"atom-steps: corrected {total_on:.3g}, uncorrected {total_off:.3g} (×{total_off / total_on:.2f} fewer); "
          f"LAMMPS loop time {loop_on:.1f} s vs {loop_off:.1f} s (×{loop_off / loop_on:.2f})")
    print("worst |k̂ err|, |α̂ err| vs the exact lattice: corrected "
          f"{max(abs(r['k_err']) for r in on):.2e}, {max(abs(r['alpha_err']) for r in on):.2e}; uncorrected "
          f"{max(abs(r['k_err']) for r in off):.2e}, {max(abs(r['alpha_err']) for r in off):.2e}")
    print("plan only, tolerance 1e-3, 32 samples/period, near ω̂γ̂ ≈ 1:")
    cross = []
    for w, g in [(0.9, 0.7), (1.3, 0.7), (1.0, 1.0), (0.5, 2.0), (0.3, 3.0), (0.1, 10.0)]:
        new = plan_timestep(w, g, 1e-3, 32)
        old = plan_timestep(w, g, 1e-3, 32, corrected=False)
        cross.append({"omega_hat": w, "gamma_hat": g, "new": new.steps_per_period, "new_limit": new.limited_by,
                      "old": old.steps_per_period, "old_limit": old.limited_by, "eq31": eq31_steps(w, g)})
        print(f"  ω̂={w:<4} γ̂={g:<5} ω̂γ̂={w * g:<5.3g} steps/period {old.steps_per_period:>6} ({old.limited_by}) → "
              f"{new.steps_per_period:>5} ({new.limited_by}), ×{old.steps_per_period / new.steps_per_period:.1f}; "
              f"eq. 3.1: {eq31_steps(w, g):.0f}")
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "crossover": cross}, indent=2))


if __name__ == "__main__":
    main()
