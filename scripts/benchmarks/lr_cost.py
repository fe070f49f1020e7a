"""Cost of the exact linear response: against LAMMPS for the same curve, and against channel length.

    PYTHONPATH=. .venv/bin/python scripts/benchmarks/lr_cost.py curve --split results/lr_attenuation_split/attenuation_split.csv
    PYTHONPATH=. .venv/bin/python scripts/benchmarks/lr_cost.py length --copies 1 5 50 500

``curve``: for the ω̂ of the attenuation-split curve (P̂, γ̂ chosen) on the same packing and the same
replicated channels, the measured assembly + solve time against the *estimated* LAMMPS cost
(:func:`analysis.lr_physics.lammps_cost_estimate`: timestep of ``grainsound.common.timestep.plan_timestep``,
the run lasting the front's transit plus ramp, settling and lock-in periods, at the chain deck's
throughput ``--atom-steps-per-second``, measured by ``scripts/benchmarks/chain.py``).
``length``: one fresh subprocess per channel (the packing × ``copies``), reporting the wall time of
the assembly and of one solve and the peak resident memory (``resource.getrusage``), under an 8 GB
address-space limit.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from analysis.linear_response import AbsorbingLayer, LinearSystem, driven_response
from analysis.lr_physics import copies_for_length, lammps_cost_estimate
from grainsound.common.timestep import plan_timestep
from analysis.results import load_packing

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_PACKING = ROOT / "results" / "lr_packings" / "packings" / "d2_p0.01_s1" / "packing.h5"
C_GUESS = 0.65


def curve(args) -> None:
    import csv

    with open(args.split) as fh:
        rows = [r for r in csv.DictReader(fh) if float(r["pressure"]) == args.pressure
                and float(r["gamma_hat"]) == args.gamma]
    packing = load_packing(args.packing)
    base = float(packing.box_lengths[0])
    total_lr, total_lammps = 0.0, 0.0
    print("| ω̂ | copies | grains | linear: assembly + solve (s) | LAMMPS Δt̂ (limit) | steps | atom-steps | LAMMPS est. (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        omega = float(r["omega_hat"])
        wavelength = 2 * math.pi * C_GUESS / omega
        n = copies_for_length(base, base + 3 * wavelength + 10.0)
        start = time.perf_counter()
        system = LinearSystem.from_packing(packing, copies=n)
        layer = AbsorbingLayer.designed(system, omega, omega / C_GUESS, 3.0)
        driven_response(system, omega, args.gamma, layer)
        seconds = time.perf_counter() - start
        c_hat = omega / float(r["k_hat"]) if float(r["k_hat"]) > 0 else C_GUESS
        step = plan_timestep(omega, args.gamma, 1e-3)
        cost = lammps_cost_estimate(omega, step.dt_hat, system.n_grains, float(np.ptp(system.positions[:, 0])),
                                    c_hat, args.atom_steps_per_second, limited_by=step.limited_by)
        total_lr += seconds
        total_lammps += cost.seconds
        print(f"| {omega:.3g} | {n} | {system.n_grains} | {seconds:.3f} | {cost.dt_hat:.3g} ({cost.limited_by}) | "
              f"{cost.n_steps:.3g} | {cost.atom_steps:.2g} | {cost.seconds:.3g} |")
    print(f"total: linear {total_lr:.2f} s, LAMMPS estimate {total_lammps:.3g} s "
          f"(ratio {total_lammps / total_lr:.2g}) at {args.atom_steps_per_second:.3g} atom-steps/s")


def one_length(args) -> None:
    limit = int(args.memory_gb * 2**30)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    packing = load_packing(args.packing)
    start = time.perf_counter()
    system = LinearSystem.from_packing(packing, copies=args.single)
    assembly = time.perf_counter() - start
    omega, gamma = 0.1, 0.1
    layer = AbsorbingLayer.designed(system, omega, omega / C_GUESS, 3.0)
    response = driven_response(system, omega, gamma, layer)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps(dict(copies=args.single, n_grains=system.n_grains, length_d=float(np.ptp(system.positions[:, 0])),
                          unknowns=response.n_unknowns, assembly_s=assembly, solve_s=response.solve_seconds,
                          peak_rss_mb=peak_mb, residual=response.residual)))


def length(args) -> None:
    print("| copies | grains | length (d) | unknowns | assembly (s) | solve (s) | µs/grain (solve) | peak RSS (MB) |")
    print("|---|---|---|---|---|---|---|---|")
    for n in args.copies:
        cmd = [sys.executable, __file__, "length", "--single", str(n), "--packing", str(args.packing),
               "--memory-gb", str(args.memory_gb)]
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
        except subprocess.TimeoutExpired:
            print(f"| {n} | – | – | – | – | > {args.timeout} s (stopped) | – | – |")
            break
        if out.returncode != 0:
            print(f"| {n} | failed: {out.stderr.strip().splitlines()[-1] if out.stderr else out.returncode} |")
            break
        r = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"| {n} | {r['n_grains']} | {r['length_d']:.0f} | {r['unknowns']} | {r['assembly_s']:.2f} | "
              f"{r['solve_s']:.2f} | {1e6 * r['solve_s'] / r['n_grains']:.1f} | {r['peak_rss_mb']:.0f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=["curve", "length"])
    parser.add_argument("--packing", type=Path, default=DEFAULT_PACKING)
    parser.add_argument("--split", type=Path, default=ROOT / "results" / "lr_attenuation_split" / "attenuation_split.csv")
    parser.add_argument("--pressure", type=float, default=1e-2)
    parser.add_argument("--gamma", type=float, default=0.1)
    parser.add_argument("--atom-steps-per-second", type=float, default=8.6e6,
                        help="chain-deck throughput (docs/timestep.md: 8.6e6 for N = 2000, one rank)")
    parser.add_argument("--copies", type=int, nargs="+", default=[1, 5, 50, 500])
    parser.add_argument("--single", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--memory-gb", type=float, default=8.0)
    parser.add_argument("--timeout", type=float, default=300.0)
    args = parser.parse_args()
    if args.mode == "curve":
        curve(args)
    elif args.single is not None:
        one_length(args)
    else:
        length(args)


if __name__ == "__main__":
    main()
