"""Build the 2D packings used by the linear-response physics scripts (sequentially, one core).

    .venv/bin/python scripts/studies/build_lr_packings.py --pressures 1e-3 1e-2 1e-1 --seeds 1 2 3

Each packing goes to ``<out>/d2_p<P>_s<seed>/packing.h5`` (skipped if it exists), with the project's
protocol (:func:`grainsound.packing.jobs.run_packing_job`, width factor 10).  Prints the wall time of each.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun

ROOT = Path(__file__).resolve().parents[2]
TEMPLATES = templates(ROOT / "lammps_inputs")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pressures", type=float, nargs="+", default=[1e-3, 1e-2, 1e-1])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--n-grains", type=int, default=2000)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "lrphys" / "packings")
    args = parser.parse_args()
    for seed in args.seeds:
        for pressure in args.pressures:
            folder = args.out / f"d2_n{args.n_grains}_p{pressure:g}_s{seed}"
            if (folder / "packing.h5").exists():
                continue
            folder.mkdir(parents=True, exist_ok=True)
            run = PackingRun(name="lrphys", dimension=2, n_grains=args.n_grains, pressure_target=pressure, seed=seed)
            start = time.perf_counter()
            run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                            TEMPLATES, progress=lambda message: None)
            print(f"{folder.name}: {time.perf_counter() - start:.1f} s", flush=True)


if __name__ == "__main__":
    main()
