"""The pre-stress deviation from the complex-frequency identity against pressure (docs/linear_response.md,
'The complex-frequency identity and the attenuation budget').

    PYTHONPATH=. .venv/bin/python scripts/studies/prestress_deviation.py \
        --packings results/lr_packings/packings --pressures 1e-3 1e-2 1e-1 --seeds 1 2 3

For each packing (2000 discs of ``config/lr_packings.yaml``) and (ω̂, γ̂): the contact network against
the bonded network of the same packing (:func:`analysis.budget.prestress_deviation`): the relative L2
difference of the complex x-amplitude fields over the first copy, the contact network's own distance
from the identity, and the coherent slab fits α̂, k̂ of both.  The channel is the attenuation split's
(periodic copies holding a 3 λ designed absorbing layer; window 3 d after the wall to 6 d before the
first copy ends).  Writes ``prestress_deviation.csv`` and the per-pressure medians
``prestress_deviation_summary.csv`` under ``--out`` (default ``results/prestress_deviation``).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.atomic import atomic_write_csv
from analysis.budget import prestress_deviation
from analysis.linear_response import AbsorbingLayer, LinearSystem
from analysis.lr_physics import copies_for_length
from analysis.results import load_packing

ROOT = Path(__file__).resolve().parents[2]
#: Rough longitudinal speed used only to size the layer and the copies (as the attenuation split).
C_GUESS = 0.65


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "lr_packings" / "packings")
    parser.add_argument("--pressures", type=float, nargs="+", default=[1e-3, 1e-2, 1e-1])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--omegas", type=float, nargs="+", default=[0.065, 0.21, 0.46, 1.0])
    parser.add_argument("--gammas", type=float, nargs="+", default=[0.1, 1.0])
    parser.add_argument("--slab", type=float, default=2.0)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "prestress_deviation")
    args = parser.parse_args()
    rows = []
    start = time.perf_counter()
    for pressure in args.pressures:
        for seed in args.seeds:
            packing = load_packing(args.packings / f"d2_p{pressure:g}_s{seed}" / "packing.h5")
            length = float(packing.box_lengths[0])
            for omega in args.omegas:
                n = copies_for_length(length, length + 3 * 2 * math.pi * C_GUESS / omega + 10.0)
                contacts = LinearSystem.from_packing(packing, copies=n)
                bonds = LinearSystem.from_packing(packing, copies=n, network="bonds")
                x0 = float(contacts.positions[contacts.walls == -1, 0].max())
                layer = AbsorbingLayer.designed(contacts, omega, omega / C_GUESS, 3.0)
                for gamma in args.gammas:
                    dev = prestress_deviation(contacts, bonds, omega, gamma, x0 + 3.0, x0 + length - 6.0, layer,
                                              args.slab)
                    rows.append(dict(pressure=pressure, seed=seed, omega_hat=omega, gamma_hat=gamma,
                                     field_difference=dev.field_difference,
                                     identity_residual=dev.identity_residual,
                                     k_contacts=dev.k_contacts, k_bonds=dev.k_bonds, k_relative=dev.k_relative,
                                     alpha_contacts=dev.alpha_contacts, alpha_bonds=dev.alpha_bonds,
                                     alpha_relative=dev.alpha_relative, n_grains=dev.n_grains,
                                     extra_bonds=dev.extra_bonds))
        print(f"P̂={pressure:g}: done at {time.perf_counter() - start:.1f} s", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_csv(pd.DataFrame(rows), args.out / "prestress_deviation.csv")
    summary = []
    for pressure in args.pressures:
        for gamma in args.gammas:
            for omega in args.omegas:
                sel = [r for r in rows if r["pressure"] == pressure and r["gamma_hat"] == gamma
                       and r["omega_hat"] == omega]
                summary.append(dict(pressure=pressure, gamma_hat=gamma, omega_hat=omega, n_seeds=len(sel),
                                    **{f"median_{key}": float(np.median([r[key] for r in sel]))
                                       for key in ("field_difference", "identity_residual", "k_relative",
                                                   "alpha_relative")}))
    with open(args.out / "prestress_deviation_summary.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(summary[0]))
        writer.writeheader()
        writer.writerows(summary)
    for row in summary:
        print(" ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
    print(f"total {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
