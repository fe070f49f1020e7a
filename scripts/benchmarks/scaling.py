"""Strong scaling of a wave run: the same 2D run on 1 and 2 MPI ranks, timed in one invocation.

    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/scaling.py            # 10,000 grains, W = 10
    PYTHONPATH=$PWD .venv/bin/python scripts/benchmarks/scaling.py --small    # 1000 grains: a quick check

Builds the packing once under ``--packings`` (default ``results/benchmark_scaling/packings``) and
reuses it afterwards; then runs the production job (render → LAMMPS → extract,
``grainsound.waves.jobs.run_point``) on each rank count, started as every run is
(``lammps_shim.mpi_argv``: ``mpiexec`` here, ``srun`` inside a SLURM allocation).  Prints
atom-steps/s from LAMMPS's loop time, the wall time, the speedup over the first rank count and the
fits' relative difference (target ≤ 1e-6).  Run it on an idle machine: ranks that share cores
with other work measure the load, not the scaling.  The target is ≥ 1.7× on 2 ranks at
10,000 grains (docs/cluster.md, docs/performance.md).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from analysis.results import load_waves_run
from grainsound.packing.jobs import cached_packing
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun
from grainsound.waves.spec import WavesRun
from grainsound.waves.jobs import run_point

ROOT = Path(__file__).resolve().parents[2]
TEMPLATES = templates(ROOT / "lammps_inputs")
WAVES_TEMPLATE = ROOT / "lammps_inputs" / "waves.lmp"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", action="store_true", help="1000 grains instead of 10,000 (a quick check)")
    parser.add_argument("--n-grains", type=int, default=None, help="grains (default 10,000; 1000 with --small)")
    parser.add_argument("--width", type=float, default=10.0, help="channel width factor W (d_small)")
    parser.add_argument("--pressure", type=float, default=1e-2)
    parser.add_argument("--omega", type=float, default=1.0)
    parser.add_argument("--gamma", type=float, default=1.0)
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--packing-ranks", type=int, default=1, help="MPI ranks to build the packing with")
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "benchmark_scaling" / "packings")
    args = parser.parse_args()
    n_grains = args.n_grains or (1000 if args.small else 10_000)
    packing = PackingRun(name="benchmark_scaling", dimension=2, n_grains=n_grains, pressure_target=args.pressure,
                         seed=1, width_factor=args.width)
    folder = args.packings / f"n{n_grains}_w{args.width:g}" / packing.run_id
    cached_packing(packing, folder, TEMPLATES, mpi_ranks=args.packing_ranks)
    run = WavesRun(name="benchmark_scaling", packing_id=packing.run_id, dimension=2, pressure=args.pressure, seed=1,
                   omega_hat=args.omega, gamma_hat=args.gamma, amplitude=1e-6, tolerance=1e-2, ramp_periods=2,
                   absorber_length=15.0, absorber_strength=1.0, crop="none")  # the whole channel: a fixed atom count
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    print("| ranks | atoms | steps | loop (s) | wall (s) | atom-steps/s | speedup | k̂ | α̂ |")
    print("|---|---|---|---|---|---|---|---|---|")
    first = None
    with tempfile.TemporaryDirectory() as tmp:
        for ranks in args.ranks:
            out = Path(tmp) / f"r{ranks}"
            start = time.perf_counter()
            result = load_waves_run(run_point(run, out, WAVES_TEMPLATE, folder / "packing.h5",
                                              folder / "packing.data", mpi_ranks=ranks))
            wall = time.perf_counter() - start
            info = json.loads((out / "run.json").read_text())
            first = first or (info, result.fit)
            speedup = first[0]["loop_seconds"] / info["loop_seconds"]
            print(f"| {ranks} | {info['n_atoms']} | {info['n_steps']} | {info['loop_seconds']:.1f} | {wall:.1f} | "
                  f"{info['atom_steps_per_second']:.3g} | {speedup:.2f} | {result.fit['k_hat']:.8f} | "
                  f"{result.fit['alpha_hat']:.8f} |")
    fit0 = first[1]
    worst = max(abs(result.fit[key] / fit0[key] - 1) for key in ("k_hat", "alpha_hat"))
    print(f"speedup on {args.ranks[-1]} ranks over {args.ranks[0]}: {speedup:.2f}x (LAMMPS loop time); "
          f"k̂, α̂ relative difference {worst:.1e} (target ≤ 1e-6)")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
