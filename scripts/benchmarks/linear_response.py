"""Time the exact linear response on a 2D channel and report its absorbing layer's reflection.

    PYTHONPATH=. .venv/bin/python scripts/benchmarks/linear_response.py            # builds 2000 discs, P̂ = 1e-2
    PYTHONPATH=. .venv/bin/python scripts/benchmarks/linear_response.py --packing results/x/packings/d2_p0.01_s1/packing.h5

Without ``--packing`` a 2000-grain 2D packing (width factor 10, seed 1) is built with the
project's protocol in a temporary folder (a few seconds of LAMMPS).  Prints, per (ω̂, γ̂): the
assembly and solve wall times (best of 5), the slab-fitted k̂, α̂, ĉ with standard errors, the
energy-balance residual and the reflection of a designed layer (3 wavelengths, at most 40 % of
the channel) against a smoother
reference (:func:`analysis.linear_response.layer_reflection`).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from analysis.waves import fit_slabs
from analysis.linear_response import (AbsorbingLayer, LinearSystem, driven_response, energy_balance,
                                      layer_reflection)
from analysis.results import load_packing
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun

ROOT = Path(__file__).resolve().parents[2]
TEMPLATES = templates(ROOT / "lammps_inputs")

POINTS = [(0.1, 0.1), (0.2, 0.1), (0.2, 1.0), (0.5, 1.0), (0.5, 0.1), (1.0, 0.1)]


def build(n_grains: int, pressure: float, folder: Path) -> Path:
    run = PackingRun(name="bench", dimension=2, n_grains=n_grains, pressure_target=pressure, seed=1)
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    TEMPLATES, progress=lambda message: None)
    return folder / "packing.h5"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packing", type=Path, help="packing.h5 (default: build one)")
    parser.add_argument("--n-grains", type=int, default=2000)
    parser.add_argument("--pressure", type=float, default=1e-2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = args.packing or build(args.n_grains, args.pressure, Path(tmp))
        packing = load_packing(path)
        start = time.perf_counter()
        system = LinearSystem.from_packing(packing)
        assembly = time.perf_counter() - start
    x = system.positions[:, 0]
    mask = (system.walls == 0) & ~system.rattler
    print(f"{system.n_grains} grains, box {packing.box_lengths.round(2).tolist()}, {system.network.n_contacts} "
          f"contacts; assembly of K and C {assembly:.3f} s")
    for omega, gamma in POINTS:
        k_guess = omega / 0.9
        for _ in range(2):  # the layer is designed for the fitted k̂
            # 3 wavelengths, but at most 40 % of the channel (low frequencies in short channels)
            n_wavelengths = min(3.0, 0.4 * np.ptp(x) * k_guess / (2 * np.pi))
            layer = AbsorbingLayer.designed(system, omega, k_guess, n_wavelengths=n_wavelengths)
            response = driven_response(system, omega, gamma, layer)
            fit = fit_slabs(x, response.x_amplitude, mask, slab_width=1.0, x_min=x.min() + 5.0,
                            x_max=layer.start_x, omega_hat=omega, clip=0.0, average="coherent")
            k_guess = fit.k_hat
        times = [driven_response(system, omega, gamma, layer).solve_seconds for _ in range(5)]
        times_verlet = [driven_response(system, omega, gamma, layer, dt_hat=0.05).solve_seconds for _ in range(5)]
        balance = energy_balance(system, response)
        reflection = layer_reflection(system, omega, gamma, layer, fit.k_hat)
        print(f"ω̂={omega:g} γ̂={gamma:g}: solve {min(times) * 1e3:.1f} ms (Verlet {min(times_verlet) * 1e3:.1f} ms), "
              f"{response.n_unknowns} unknowns; k̂={fit.k_hat:.4f}±{fit.k_hat_err:.1e} "
              f"α̂={fit.alpha_hat:.4f}±{fit.alpha_hat_err:.1e} ĉ={fit.c_hat:.4f}±{fit.c_hat_err:.1e} "
              f"({fit.n_slabs} slabs); energy residual {balance.relative_residual:.1e}; layer "
              f"L={layer.end_x - layer.start_x:.1f} ({n_wavelengths:.1f} λ) ν_max={layer.rate_max:.3f}: reflection "
              f"{reflection.reflection:.1e} ({reflection.n_grains} grains), layer absorbs "
              f"{balance.layer_loss / balance.power_in:.1%} of the input")
    print(f"numpy {np.__version__}")


if __name__ == "__main__":
    main()
