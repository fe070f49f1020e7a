"""Decompressed against compressed-from-random packings, seed by seed (docs/packings.md, 'Decompressed packings').

For each seed: the square periodic packing at ``--from`` built from random, the packing at ``--to`` built from
random, and the packing at ``--to`` decompressed from the first (``packing.decompress_from``), all through the
production job; prints φ, Z_nr and the FIRE iterations of the two ``--to`` packings side by side.

    PYTHONPATH=$PWD .venv/bin/python scripts/studies/decompression_ensemble.py [--n-grains 400] [--seeds 1 2 3]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from analysis.results import load_packing
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import fire_iterations, templates
from grainsound.packing.spec import PackingRun

ROOT = Path(__file__).resolve().parents[2]


def build(run: PackingRun, folder: Path, start: Path | None = None):
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    templates(ROOT / "lammps_inputs"), progress=lambda message: None, start_h5=start)
    return load_packing(folder / "packing.h5")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n-grains", type=int, default=400)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--from", dest="source", type=float, default=1e-2, help="P̂ of the start packing")
    parser.add_argument("--to", dest="target", type=float, default=1e-3, help="P̂ of the compared packings")
    args = parser.parse_args()
    print("seed | φ from random / decompressed | Z_nr from random / decompressed | FIRE iterations")
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            spec = dict(name="decompression", dimension=2, n_grains=args.n_grains, seed=seed, geometry="periodic")
            start = build(PackingRun(pressure_target=args.source, **spec), Path(tmp) / f"s{seed}_start")
            plain = build(PackingRun(pressure_target=args.target, **spec), Path(tmp) / f"s{seed}_random")
            decompressed = build(PackingRun(pressure_target=args.target, start_pressure=args.source, **spec),
                                 Path(tmp) / f"s{seed}_decompressed", start=start.path)
            print(f"{seed} | {plain.stats['phi']:.5f} / {decompressed.stats['phi']:.5f} | "
                  f"{plain.stats['z_no_rattlers']:.3f} / {decompressed.stats['z_no_rattlers']:.3f} | "
                  f"{sum(fire_iterations((plain.path.parent / 'log.lammps').read_text()))} / "
                  f"{sum(fire_iterations((decompressed.path.parent / 'log.lammps').read_text()))}", flush=True)


if __name__ == "__main__":
    main()
