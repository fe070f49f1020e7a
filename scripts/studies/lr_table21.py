"""The thesis's Table 2.1 cases at their real γ̂ and ω̂ on 2D packings, in SI units (docs/linear_response.md).

    PYTHONPATH=. .venv/bin/python scripts/studies/lr_table21.py --seed 1 --ratios 0.1 0.3 1 3 10

For each case (γ̂ = γ/√(κm) ≈ 39 and ≈ 552), pressure and f/f* the drive is ω̂ = (f/f*)/γ̂ (since
ω̂γ̂ = f/f*).  The channel is the packing replicated along x (``copies=``) until it holds the fit
window, min(λ, 3 decay lengths), and an absorbing layer of min(2λ, 5 decay lengths), with λ and the
decay length from the 1D continuum estimate q = (ω̂/ĉ)/√(1 − iω̂γ̂), ĉ = 0.65.  The slab fit
(:func:`analysis.waves.fit_slabs`, coherent, slabs of λ/200) gives k̂, α̂ per d_small; these are
mapped to SI with :func:`analysis.lr_physics.physical_case` (c, c/c_w, dB/m).  The wall time of every
assembly and solve is recorded.  Writes ``table21.csv`` and ``lr_table21.png`` under ``--out`` (default
``results/lr_table21``).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

from analysis.linear_response import AbsorbingLayer, LinearSystem, driven_response
from analysis.waves import fit_slabs
from analysis.lr_physics import TABLE_2_1, copies_for_length, physical_case
from analysis.physical import PhysicalChain
from analysis.results import load_packing

ROOT = Path(__file__).resolve().parents[2]
C_GUESS = 0.65


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "lr_packings" / "packings")
    parser.add_argument("--pressures", type=float, nargs="+", default=[1e-3, 1e-2, 1e-1])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--ratios", type=float, nargs="+", default=[0.1, 0.3, 1.0, 3.0, 10.0], help="f/f*")
    parser.add_argument("--cases", nargs="+", default=["case 1", "case 2"])
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "lr_table21")
    parser.add_argument("--figure", type=Path, default=None, help="default: OUT/lr_table21.png")
    args = parser.parse_args()
    args.figure = args.figure or args.out / "lr_table21.png"
    rows = []
    for case in args.cases:
        chain = PhysicalChain(**TABLE_2_1[case])
        gamma = chain.gamma_hat
        for pressure in args.pressures:
            packing = load_packing(args.packings / f"d2_p{pressure:g}_s{args.seed}" / "packing.h5")
            base = float(packing.box_lengths[0])
            for ratio in args.ratios:
                omega = ratio / gamma
                q = complex(omega / C_GUESS / np.sqrt(1 - 1j * omega * gamma))
                wavelength, decay = 2 * math.pi / q.real, 1.0 / q.imag
                window = min(wavelength, 3 * decay)
                layer_length = min(2 * wavelength, 5 * decay)
                n = copies_for_length(base, 6.0 + window + layer_length)
                start = time.perf_counter()
                system = LinearSystem.from_packing(packing, copies=n)
                assembly = time.perf_counter() - start
                x = system.positions[:, 0]
                x = x - x[system.walls == -1].max()
                layer = AbsorbingLayer.designed(system, omega, q.real, layer_length / wavelength)
                response = driven_response(system, omega, gamma, layer)
                mask = (system.walls == 0) & ~system.rattler
                fit = fit_slabs(x, response.x_amplitude, mask, slab_width=wavelength / 200, x_min=3.0,
                                x_max=min(3.0 + window, layer.start_x - x[system.walls == -1].max()),
                                omega_hat=omega, clip=0.0, average="coherent")
                _, si = physical_case(case, [omega], [fit.k_hat], [fit.alpha_hat])
                rows.append(dict(case=case, gamma_hat=gamma, pressure=pressure, f_over_fstar=ratio,
                                 f_khz=float(si.frequency_hz[0]) / 1e3, omega_hat=omega, copies=n,
                                 n_grains=system.n_grains, channel_d=float(np.ptp(x)), window_d=window,
                                 wavelength_d=2 * math.pi / fit.k_hat, k_hat=fit.k_hat, k_err=fit.k_hat_err,
                                 alpha_hat=fit.alpha_hat, alpha_err=fit.alpha_hat_err,
                                 alpha_over_k=fit.alpha_hat / fit.k_hat, c_hat=fit.c_hat,
                                 c_m_s=float(si.speed_m_s[0]), c_over_cw=float(si.speed_ratio[0]),
                                 db_per_m=float(si.attenuation_db_per_m[0]),
                                 db_per_wavelength=float(si.attenuation_db_per_wavelength[0]),
                                 assembly_s=assembly, solve_s=response.solve_seconds,
                                 unknowns=response.n_unknowns, residual=response.residual))
                r = rows[-1]
                print(f"{case} P̂={pressure:g} f/f*={ratio:g} ω̂={omega:.3g}: {n} copies ({system.n_grains} grains), "
                      f"k̂={fit.k_hat:.4g} α̂={fit.alpha_hat:.4g} (α/k={r['alpha_over_k']:.3f}) c={r['c_m_s']:.1f} m/s "
                      f"c/c_w={r['c_over_cw']:.3f} {r['db_per_m']:.3g} dB/m; assembly {assembly:.2f} s, "
                      f"solve {response.solve_seconds:.2f} s", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "table21.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    plot(rows, args)


def plot(rows, args) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3))
    markers = {"case 1": "o", "case 2": "s"}
    colours = dict(zip(args.pressures, ["tab:blue", "tab:orange", "tab:green"]))
    for case in args.cases:
        chain = PhysicalChain(**TABLE_2_1[case])
        f = np.geomspace(0.05, 20, 200) * chain.f_star_hz
        for pressure in args.pressures:
            sel = [r for r in rows if r["case"] == case and r["pressure"] == pressure]
            fk = [r["f_khz"] for r in sel]
            lab = f"{case}, P̂={pressure:g}"
            axes[0].plot(fk, [r["c_over_cw"] for r in sel], markers[case] + "-", color=colours[pressure], label=lab)
            axes[1].plot(fk, [r["db_per_m"] for r in sel], markers[case] + "-", color=colours[pressure], label=lab)
        theory = chain.curves(f)
        axes[0].plot(f / 1e3, theory.speed_ratio, ":", color="grey", lw=1)
        axes[1].plot(f / 1e3, theory.attenuation_db_per_m, ":", color="grey", lw=1)
    axes[0].set_ylabel(r"$c/c_w$ ($c_w$ = 1500 m/s)")
    axes[1].set_ylabel("attenuation (dB/m)")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("f (kHz)")
        ax.grid(alpha=0.3, which="both")
    axes[1].set_yscale("log")
    axes[0].legend(fontsize=7)
    fig.suptitle("Table 2.1 cases on 2D packings at their real γ̂, ω̂ (exact linear response, seed "
                 f"{args.seed}); dotted: 1D chain continuum theory of the same case", fontsize=10)
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.figure, dpi=150, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()
