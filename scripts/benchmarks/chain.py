"""Chain throughput: seconds per run and atom-steps per second, serial and with MPI ranks.

    .venv/bin/python scripts/benchmarks/chain.py [--sizes 200 1000 4000] [--ranks 1 2]

Runs the production deck (continuous drive, ω̂ = 1, γ̂ = 0.1) through the pipeline steps and prints
one line per (size, ranks). Speed targets belong here, never in the test suite.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from grainsound.chain.jobs import run_point
from grainsound.chain.validation import validation_run

TEMPLATE = Path(__file__).resolve().parents[2] / "lammps_inputs" / "chain.lmp"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[200, 1000, 4000])
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    print(f"{'n_grains':>8} {'ranks':>5} {'steps':>8} {'wall_s':>8} {'atom_steps/s':>13}")
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sizes:
            for ranks in args.ranks:
                run = validation_run(1.0, 0.1, n_grains=n)
                folder = Path(tmp) / f"n{n}_r{ranks}"
                run_point(run, folder, TEMPLATE, mpi_ranks=ranks)
                info = json.loads((folder / "run.json").read_text())
                print(f"{n:>8} {ranks:>5} {info['n_steps']:>8} {info['wall_seconds']:>8.2f} "
                      f"{info['atom_steps_per_second']:>13.3g}")


if __name__ == "__main__":
    main()
