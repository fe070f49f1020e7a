"""Does the linear engine's low-frequency phase speed reach c_L?  (docs/waves.md, 'Independent speed c_L')

    .venv/bin/python scripts/studies/waves_low_frequency.py \
        --packings results/thesis_2d_subset/packings --pressures 0.1 0.01 0.001 --seeds 1 2 3

For every packing: c_L = √(M/ρ) from the relaxed uniaxial strain (:func:`analysis.elastic.longitudinal_modulus`,
in the waves geometry), and, independently, the longitudinal speed of the fully periodic packing's
longest plane wave along x from its normal modes (:func:`analysis.linear_response.plane_wave_speeds`).
Then the wall-driven steady state at low ω̂ and small γ̂ (continuous time, the linear engine's solve)
in the packing replicated ``copies`` times along x (``LinearSystem.from_packing(copies=…)``, force-balanced
because the packing was jammed periodic in x), so that the window holds ≥ ``--window-wavelengths``
wavelengths and a designed absorbing layer of ``--layer-wavelengths`` wavelengths sits in front of the
right wall; α̂ and k̂ from the pipeline's window/slab fit (:func:`analysis.waves.fit_field`), ĉ = ω̂/k̂.
Writes ``--out`` (CSV) and prints a table.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

from analysis.elastic import longitudinal_modulus
from analysis.linear_response import AbsorbingLayer, LinearSystem, driven_response, normal_modes, plane_wave_speeds
from analysis.results import load_packing
from analysis.waves import fit_field

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "thesis_2d_subset" / "packings")
    parser.add_argument("--pressures", type=float, nargs="+", default=[0.1, 0.01, 0.001])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--omega", type=float, nargs="+", default=[0.02, 0.05, 0.1])
    parser.add_argument("--gamma", type=float, default=0.1)
    parser.add_argument("--dimension", type=int, default=2, choices=[2, 3], help="the packings' D (their id prefix)")
    parser.add_argument("--window-wavelengths", type=float, default=4.0)
    parser.add_argument("--layer-wavelengths", type=float, default=3.0)
    parser.add_argument("--modes", type=int, default=40, help="lowest modes for the plane-wave c_L (0: skip)")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "waves_low_frequency" / "low_frequency.csv")
    args = parser.parse_args()
    rows = []
    start_all = time.perf_counter()
    for pressure in args.pressures:
        for seed in args.seeds:
            packing = load_packing(args.packings / f"d{args.dimension}_p{pressure:g}_s{seed}" / "packing.h5")
            base = LinearSystem.from_packing(packing)
            el = longitudinal_modulus(base)
            c_modes = math.nan
            if args.modes:
                periodic = LinearSystem.from_packing(packing, periodic=[True] * packing.dimension)
                modes = normal_modes(periodic, n_modes=args.modes)
                c_modes = plane_wave_speeds(periodic, modes, axis=0)[0]
            length = float(packing.box_lengths[0])
            for omega in args.omega:
                wavelength = 2 * math.pi * el.c_longitudinal / omega
                need = (args.window_wavelengths + args.layer_wavelengths) * wavelength + 10.0
                copies = max(1, math.ceil(need / length))
                system = LinearSystem.from_packing(packing, copies=copies)
                layer = AbsorbingLayer.designed(system, omega, 2 * math.pi / wavelength, args.layer_wavelengths)
                t0 = time.perf_counter()
                resp = driven_response(system, omega, args.gamma, layer=layer)
                x0 = system.positions[:, 0]
                walls = system.walls
                d_max = float(system.diameters.max())
                x_right = float(x0[walls == 1].min())
                fit = fit_field(resp.x_amplitude, x0, walls == 0, system.rattler, omega,
                                x_left=float(x0[walls == -1].max()), x_right=x_right, d_max=d_max,
                                slab_width=1.0, absorber_length=x_right - layer.start_x)
                f = fit.fit
                row = {"pressure": pressure, "seed": seed, "omega_hat": omega, "gamma_hat": args.gamma,
                       "omega_gamma": omega * args.gamma, "copies": copies, "n_grains": system.n_grains,
                       "c_L_hat": el.c_longitudinal, "c_L_all_hat": el.c_all, "c_L_modes": c_modes,
                       "modulus_M": el.modulus, "strain_residual": el.strain_residual,
                       "c_hat": f.c_hat, "c_hat_err": f.c_hat_err, "k_hat": f.k_hat, "alpha_hat": f.alpha_hat,
                       "c_over_cL": f.c_hat / el.c_longitudinal, "fit_x_min": f.fit_x_min, "fit_x_max": f.fit_x_max,
                       "window_wavelengths": (f.fit_x_max - f.fit_x_min) / wavelength,
                       "reliable": fit.reliable, "reliability": fit.reason,
                       "solve_seconds": time.perf_counter() - t0}
                rows.append(row)
                print(f"P̂={pressure:g} s{seed} ω̂={omega:g}: c_L={el.c_longitudinal:.4f} (modes {c_modes:.4f}, "
                      f"all-mass {el.c_all:.4f}) ĉ={f.c_hat:.4f}±{f.c_hat_err:.1g} ĉ/c_L={row['c_over_cL']:.4f} "
                      f"window {row['window_wavelengths']:.1f} λ, {copies} copies, reliable={fit.reliable} "
                      f"({resp.solve_seconds:.2f} s)", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    table = {}
    for r in rows:
        table.setdefault((r["pressure"], r["omega_hat"]), []).append(r)
    # only reliable fits are data: flagged seeds are counted, never averaged
    print("\n| P̂ | ω̂ | reliable | c_L (mean ± std) | ĉ (mean ± std) | ĉ/c_L (mean, min–max) | c_L plane-wave modes |")
    print("|---|---|---|---|---|---|---|")
    for (p, w), all_rs in sorted(table.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        rs = [r for r in all_rs if r["reliable"]]
        if not rs:
            print(f"| {p:g} | {w:g} | 0/{len(all_rs)} | – | – | – | – |")
            continue
        cl = np.array([r["c_L_hat"] for r in rs])
        c = np.array([r["c_hat"] for r in rs])
        ratio = c / cl
        cm = np.array([r["c_L_modes"] for r in rs])
        print(f"| {p:g} | {w:g} | {len(rs)}/{len(all_rs)} | {cl.mean():.4f} ± {cl.std(ddof=1) if len(cl) > 1 else 0:.4f} | "
              f"{c.mean():.4f} ± {c.std(ddof=1) if len(c) > 1 else 0:.4f} | {ratio.mean():.4f} "
              f"({ratio.min():.4f}–{ratio.max():.4f}) | {np.nanmean(cm):.4f} |")
    print(f"total {time.perf_counter() - start_all:.1f} s")


if __name__ == "__main__":
    main()
