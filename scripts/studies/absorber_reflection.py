"""How much the waves runs' absorbing layer reflects on a packing: the auto design against the
campaigns' former fixed layers (docs/waves.md, 'The absorber and the drive amplitude').

    .venv/bin/python scripts/studies/absorber_reflection.py --build 2400 --pressure 0.1 --width-factor 5
    .venv/bin/python scripts/studies/absorber_reflection.py --packing results/<sweep>/packings/<id>/packing.h5

``--build N`` builds a 2D packing of N discs (the packing protocol, LAMMPS; seed 1) into
``results/absorber_reflection/``; ``--packing`` reads one.  For each (ω̂, γ̂) of ``--points`` and each
layer (the auto design of :func:`analysis.absorber.design_absorber`, and fixed layers of ``--old``
lengths with strength 1 and 8 slabs) it prints the layer's own exact reflection in the effective medium
and the reflection measured on the packing against a long reference solve
(:func:`analysis.absorber.absorber_reflection`).  Linear engine only: a few seconds per point in 2D.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from analysis.absorber import absorber_reflection, design_absorber
from analysis.linear_response import LinearSystem
from analysis.results import load_packing
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun
from grainsound.waves.plan import WALL_SKIP, absorber_damping, packing_bounds
from grainsound.waves.spec import WavesRun

ROOT = Path(__file__).resolve().parents[2]


def _packing(args) -> Path:
    if args.packing:
        return Path(args.packing)
    spec = PackingRun(name="absorber_reflection", dimension=2, n_grains=args.build, pressure_target=args.pressure,
                      seed=1, width_factor=args.width_factor)
    folder = ROOT / "results" / "absorber_reflection" / f"{spec.run_id}_n{args.build}_w{args.width_factor:g}"
    h5 = folder / "packing.h5"
    if not h5.exists():
        folder.mkdir(parents=True, exist_ok=True)
        run_packing_job(spec.as_dict(), h5, folder / "packing.data", folder / "log.lammps",
                        templates(ROOT / "lammps_inputs"), progress=print)
    return h5


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--packing", help="packing.h5 to use")
    parser.add_argument("--build", type=int, help="build a 2D packing of this many discs")
    parser.add_argument("--pressure", type=float, default=0.1)
    parser.add_argument("--width-factor", type=float, default=5.0)
    parser.add_argument("--points", nargs="+", default=["0.05:0.1", "0.05:1", "0.1:0.1", "0.1:1", "0.2:0.3"],
                        help="ω̂:γ̂ pairs")
    parser.add_argument("--old", nargs="*", type=float, default=[40.0, 60.0], help="fixed layer lengths (d)")
    args = parser.parse_args()
    if not (args.packing or args.build):
        parser.error("give --packing or --build")
    packing = load_packing(_packing(args))
    bounds = packing_bounds(packing)
    system = LinearSystem.from_packing(packing)
    x0, walls = system.positions[:, 0], system.walls
    print(f"packing: {len(x0)} grains, {bounds.length:.4g} d between the walls, c_L = {bounds.c_longitudinal:.4g}")
    print("omega_hat gamma_hat layer length_d strength slabs limited_by R_layer R_measured")
    run = WavesRun(name="absorber_reflection", packing_id="p", dimension=packing.dimension, pressure=args.pressure,
                   seed=1, omega_hat=1.0, gamma_hat=1.0)
    for point in args.points:
        omega, gamma = (float(v) for v in point.split(":"))
        auto = design_absorber(omega, gamma, bounds.c_longitudinal, bounds.mean_mass, 0.5 * bounds.length)
        layers = [("auto", auto)] + [(f"fixed {length:g} d", design_absorber(
            omega, gamma, bounds.c_longitudinal, bounds.mean_mass, 1e9, length=length, strength=1.0, slabs=8))
            for length in args.old]
        q = complex(auto.q_estimate_real, auto.q_estimate_imag)
        for label, layer in layers:
            eta = absorber_damping(replace(run, omega_hat=omega, gamma_hat=gamma, absorber_length=layer.length,
                                           absorber_strength=layer.strength, absorber_slabs=layer.slabs), x0, walls)
            estimate = absorber_reflection(packing, omega, gamma, eta, bounds.x_right - layer.length, q,
                                           bounds.c_longitudinal, bounds.mean_mass,
                                           bounds.x_left + WALL_SKIP * bounds.d_max)
            print(f"{omega:g} {gamma:g} '{label}' {layer.length:.4g} {layer.strength:.3g} {layer.slabs} "
                  f"{layer.limited_by} {layer.reflection:.3g} {estimate.reflection:.3g}"
                  + ("" if estimate.status == "ok" else f" ({estimate.status})"))


if __name__ == "__main__":
    main()
