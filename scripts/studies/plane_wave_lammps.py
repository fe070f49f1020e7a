"""LAMMPS cross-check of the plane-wave damping Γ(k) of the linear engine (docs/plane_waves.md, "LAMMPS cross-check").

    PYTHONPATH=. .venv/bin/python scripts/studies/plane_wave_lammps.py \
        --packing results/plane_wave_packings/packings/d2_p0.01_s1

On the bonded backbone of one fully periodic packing (a bond at every contact, C = (γ/κ)K: modal damping
exact), for each polarisation, n in ``--modes`` (k = 2πn/L_x) and γ̂ in ``--gammas``
(:func:`grainsound.waves.plane_wave.cross_check`): the engine's line Ω, Γ (a), the damped-cosine Γ of the
linear equations' time series (b), and LAMMPS's Γ (damped cosine over 0 … 4/Γ, and the line of its
record's Fourier transform).  Prints the table and writes ``cross_check.csv`` under ``--out`` (default
``results/plane_wave_lammps``; LAMMPS folders below it).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict
from pathlib import Path

import pandas as pd

from analysis.atomic import atomic_write_csv
from analysis.linear_response import LinearSystem, normal_modes
from analysis.plane_wave_decay import stability_frequency
from analysis.plane_waves import ModalResolvent, periodic_backbone
from analysis.results import load_packing
from grainsound.waves.plane_wave import cross_check


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packing", type=Path, required=True, help="folder holding packing.h5 (fully periodic)")
    parser.add_argument("--gammas", type=float, nargs="+", default=[1.0, 3.0])
    parser.add_argument("--modes", type=int, nargs="+", default=[1, 2], help="mode numbers n")
    parser.add_argument("--record-widths", type=float, default=24.0, help="record length in units of 1/Γ_line")
    parser.add_argument("--polarisations", nargs="+", default=["longitudinal", "transverse"],
                        choices=["longitudinal", "transverse"])
    parser.add_argument("--dt", type=float, default=0.05)
    parser.add_argument("--sample-every", type=int, default=10)
    parser.add_argument("--out", type=Path, default=Path("results/plane_wave_lammps"))
    parser.add_argument("--table", default="cross_check.csv", help="file name of the table under --out")
    args = parser.parse_args()

    packing = load_packing(args.packing / "packing.h5")
    system = periodic_backbone(LinearSystem.from_packing(packing, periodic=[True] * packing.dimension, network="bonds"))
    print(f"{args.packing}: {system.n_grains} grains in the backbone, {len(system.network.pairs)} bonds, "
          f"box {packing.box_lengths}, ω̂_max Δt̂ ≤ {stability_frequency(system) * args.dt:.3f}", flush=True)
    start = time.perf_counter()
    modes = normal_modes(system, exclude_rattlers=False)
    print(f"dense modes: {time.perf_counter() - start:.1f} s", flush=True)
    rows = []
    for gamma in args.gammas:
        resolvent = ModalResolvent(system, modes, gamma)
        for polarisation in args.polarisations:
            for n in args.modes:
                folder = args.out / f"{polarisation[0]}{n}_g{gamma:g}_r{args.record_widths:g}"
                check = cross_check(system, packing.box_lo, polarisation, n, gamma, folder, dt=args.dt,
                                    sample_every=args.sample_every, record_widths=args.record_widths,
                                    resolvent=resolvent)
                rows.append(asdict(check))
                print(f"{polarisation[0].upper()} n={n} k̂={check.k_hat:.4f} γ̂={gamma:g} Ω={check.center:.4f} "
                      f"Γ(a)={check.width_line:.5f} Γ(b)={check.width_linear_fit:.5f} "
                      f"Γ_LAMMPS={check.width_lammps_fit:.5f} ({check.width_lammps_fit / check.width_line:.4f} of a, "
                      f"{check.width_lammps_fit / check.width_linear_fit:.7f} of b) "
                      f"Γ_LAMMPS,FT={check.width_lammps_ft:.5f} ({check.width_lammps_ft / check.width_line:.4f} of a) "
                      f"|ΔV|={check.series_difference:.1e} wall {check.wall_seconds:.1f} s", flush=True)
    table = pd.DataFrame(rows)
    table["lammps_over_line"] = table.width_lammps_fit / table.width_line
    table["lammps_over_linear_fit"] = table.width_lammps_fit / table.width_linear_fit
    table["lammps_ft_over_line"] = table.width_lammps_ft / table.width_line
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_csv(table, args.out / args.table)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.5g}"))


if __name__ == "__main__":
    main()
