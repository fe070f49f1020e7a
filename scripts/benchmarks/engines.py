"""The same curve from both engines, measured: LAMMPS wave runs against the linear solve.

    .venv/bin/python scripts/benchmarks/engines.py [--n-grains 1000] [--pressure 1e-2] [--gamma 1.0]

Builds one 2D packing, then for each ω̂ runs the production LAMMPS job (render → run → extract,
``grainsound.waves.jobs.run_point``) and the linear engine's job (``solve_linear_run``) on the same
packing, drive and absorber, and prints wall times, their ratio and both fits.  Speed numbers
belong here, not in the tests (docs/linear_response.md, "Cost").
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from analysis.results import load_waves_run
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun
from grainsound.waves.spec import WavesRun
from grainsound.waves.jobs import run_point, solve_linear_run

ROOT = Path(__file__).resolve().parents[2]
TEMPLATES = templates(ROOT / "lammps_inputs")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-grains", type=int, default=1000)
    parser.add_argument("--pressure", type=float, default=1e-2)
    parser.add_argument("--gamma", type=float, default=1.0)
    parser.add_argument("--omegas", type=float, nargs="+", default=[0.3, 0.5, 1.0])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        packing = PackingRun(name="bench", dimension=2, n_grains=args.n_grains, pressure_target=args.pressure, seed=1)
        folder = base / "packings" / packing.run_id
        start = time.perf_counter()
        run_packing_job(packing.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                        TEMPLATES, progress=lambda message: None)
        print(f"packing {packing.run_id}: {time.perf_counter() - start:.1f} s")
        print("| ω̂ | γ̂ | LAMMPS wall (s) | steps | linear wall (s) | ratio | k̂ LAMMPS | k̂ linear | α̂ LAMMPS | α̂ linear |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        totals = [0.0, 0.0]
        for omega in args.omegas:
            common = dict(name="bench", packing_id=packing.run_id, dimension=2, pressure=args.pressure, seed=1,
                          omega_hat=omega, gamma_hat=args.gamma, absorber_length=20.0, absorber_strength=1.0)
            lmp_run, lin_run = WavesRun(**common), WavesRun(**common, engine="linear")
            start = time.perf_counter()
            lmp = load_waves_run(run_point(lmp_run, base / "waves" / lmp_run.run_id, ROOT / "lammps_inputs" / "waves.lmp",
                                           folder / "packing.h5", folder / "packing.data"))
            t_lmp = time.perf_counter() - start
            out = base / "waves" / lin_run.run_id
            out.mkdir(parents=True)
            start = time.perf_counter()
            solve_linear_run(lin_run.as_dict(), folder / "packing.h5", out / "linear.h5")
            t_lin = time.perf_counter() - start
            lin = load_waves_run(out / "linear.h5")
            steps = json.loads((base / "waves" / lmp_run.run_id / "run.json").read_text())["n_steps"]
            totals[0] += t_lmp
            totals[1] += t_lin
            print(f"| {omega:g} | {args.gamma:g} | {t_lmp:.1f} | {steps} | {t_lin:.2f} | {t_lmp / t_lin:.0f} | "
                  f"{lmp.fit['k_hat']:.4f} | {lin.fit['k_hat']:.4f} | {lmp.fit['alpha_hat']:.4f} | {lin.fit['alpha_hat']:.4f} |")
        print(f"curve of {len(args.omegas)} points: LAMMPS {totals[0]:.1f} s, linear {totals[1]:.2f} s "
              f"(ratio {totals[0] / totals[1]:.0f}); each job includes reading its packing and writing its result")


if __name__ == "__main__":
    main()
