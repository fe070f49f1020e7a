"""Attenuation of the coherent wave split into viscous and scattering parts (docs/linear_response.md, 'Physics and cost').

    PYTHONPATH=. .venv/bin/python scripts/studies/lr_attenuation_split.py \
        --packings results/lr_packings/packings --pressures 1e-3 1e-2 1e-1 --seeds 1 2 3 4 5 6 7 8

For every packing (2000 discs, one channel of length L0) and ω̂ the system is the packing followed
by enough periodic copies to hold an absorbing layer of 3 wavelengths (``copies=``); the field is
fitted only inside the first copy (the original, non-periodic disorder), from 3 d after the
driven wall to 6 d before the first copy ends.  Coherent field = mean of the complex x amplitude
over the slab cross-section *and* over the seeds (:func:`analysis.coherent.ensemble_fit`), with
jackknife errors over seeds.  α̂_scatt is the γ̂ → 0 limit of α̂_total(γ̂), linearly extrapolated
from the two smallest positive γ̂ (0.03, 0.1); the direct γ̂ = 0 fit is reported next to it (above
ω̂ ≈ 0.1 its coherent field sinks below the incoherent noise of 8 seeds).  α̂_visc = α̂(γ̂) − α̂_scatt,
checked against k̂ω̂γ̂/2 (ratio ``visc_over_kwg2``) and for linearity in γ̂ at γ̂ = 1.  Writes a CSV and a JSON of
the power-law fits and the figure ``lr_attenuation_split.png`` under ``--out`` (default
``results/lr_attenuation_split``).  The packings: ``config/lr_packings.yaml``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path

import numpy as np

from analysis.linear_response import AbsorbingLayer, LinearSystem, driven_response
from analysis.coherent import jackknife_ensemble_fit, slab_profile
from analysis.lr_physics import copies_for_length, power_law_fit
from analysis.results import load_packing

ROOT = Path(__file__).resolve().parents[2]
#: Rough longitudinal speed used only to size the layer and the copies (the layer is 3 λ of it).
C_GUESS = 0.65


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "lr_packings" / "packings")
    parser.add_argument("--pressures", type=float, nargs="+", default=[1e-3, 1e-2, 1e-1])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6, 7, 8])
    parser.add_argument("--omegas", type=float, nargs="+", default=list(np.geomspace(0.03, 1.0, 10)))
    parser.add_argument("--gammas", type=float, nargs="+", default=[0.0, 0.03, 0.1, 1.0])
    parser.add_argument("--slab", type=float, default=2.0)
    parser.add_argument("--fit-max", type=float, default=0.35, help="largest ω̂ of the power-law fits")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "lr_attenuation_split")
    parser.add_argument("--figure", type=Path, default=None, help="default: OUT/lr_attenuation_split.png")
    args = parser.parse_args()
    args.figure = args.figure or args.out / "lr_attenuation_split.png"
    rows, fits = [], {}
    start_all = time.perf_counter()
    for pressure in args.pressures:
        packings = [load_packing(args.packings / f"d2_p{pressure:g}_s{s}" / "packing.h5") for s in args.seeds]
        systems: dict[tuple[int, int], LinearSystem] = {}
        window = min(p.box_lengths[0] for p in packings) - 9.0
        edges = np.arange(3.0, 3.0 + window + 1e-9, args.slab)
        for omega in args.omegas:
            wavelength = 2 * math.pi * C_GUESS / omega
            profiles = {g: [] for g in args.gammas}
            for index, packing in enumerate(packings):
                n = copies_for_length(packing.box_lengths[0], packing.box_lengths[0] + 3 * wavelength + 10.0)
                if (index, n) not in systems:
                    systems[(index, n)] = LinearSystem.from_packing(packing, copies=n)
                system = systems[(index, n)]
                x = system.positions[:, 0]
                x -= x[system.walls == -1].max()
                layer = AbsorbingLayer.designed(system, omega, omega / C_GUESS, 3.0)
                mask = (system.walls == 0) & ~system.rattler
                for gamma in args.gammas:
                    response = driven_response(system, omega, gamma, layer)
                    profiles[gamma].append(slab_profile(x, response.x_amplitude, mask, edges))
            for gamma in args.gammas:
                fit, a_err, k_err = jackknife_ensemble_fit(profiles[gamma], omega, args.slab)
                rows.append(dict(pressure=pressure, omega_hat=omega, gamma_hat=gamma, k_hat=fit.k_hat,
                                 k_jack=k_err, alpha_hat=fit.alpha_hat, alpha_jack=a_err,
                                 alpha_fit_stderr=fit.alpha_hat_err, log_residual=fit.alpha_residual,
                                 wavelengths_in_window=window * fit.k_hat / (2 * math.pi),
                                 n_seeds=len(packings)))
        print(f"P̂={pressure:g}: done at {time.perf_counter() - start_all:.1f} s", flush=True)
    # split: α̂_scatt directly (γ̂ = 0) and as the γ̂ → 0 limit of the two smallest positive γ̂
    positive = sorted(g for g in args.gammas if g > 0)
    g1, g2 = positive[0], positive[1]
    lever = g1 / (g2 - g1)
    for row in rows:
        same = [r for r in rows if r["pressure"] == row["pressure"] and r["omega_hat"] == row["omega_hat"]]
        direct = next(r for r in same if r["gamma_hat"] == 0.0)
        r1 = next(r for r in same if r["gamma_hat"] == g1)
        r2 = next(r for r in same if r["gamma_hat"] == g2)
        row["alpha_scatt_direct"] = direct["alpha_hat"]
        row["alpha_scatt"] = r1["alpha_hat"] - lever * (r2["alpha_hat"] - r1["alpha_hat"])
        row["alpha_scatt_err"] = math.hypot((1 + lever) * r1["alpha_jack"], lever * r2["alpha_jack"])
        row["alpha_visc"] = row["alpha_hat"] - row["alpha_scatt"] if row["gamma_hat"] > 0 else 0.0
        row["alpha_visc_err"] = math.hypot(row["alpha_jack"], row["alpha_scatt_err"]) if row["gamma_hat"] > 0 else 0.0
        # first-order viscous attenuation of a plane wave with the drive's k̂: k̂ω̂γ̂/2 (1D continuum);
        # the ratio is the effective dashpot-to-spring factor, constant where the split holds
        row["visc_over_kwg2"] = (row["alpha_visc"] / (row["k_hat"] * row["omega_hat"] * row["gamma_hat"] / 2)
                                 if row["gamma_hat"] > 0 else math.nan)
    for pressure in args.pressures:
        for gamma in args.gammas:
            if gamma == g1 or gamma == g2:
                continue  # the extrapolation makes α̂_visc exactly ∝ γ̂ between g1 and g2: no information
            sel = [r for r in rows if r["pressure"] == pressure and r["gamma_hat"] == gamma
                   and r["omega_hat"] <= args.fit_max * (1 + 1e-9)]
            key, err_key = ("alpha_scatt", "alpha_scatt_err") if gamma == 0 else ("alpha_visc", "alpha_visc_err")
            sel = [r for r in sel if r[key] > 2 * r[err_key]]  # resolved points only
            w = np.array([r["omega_hat"] for r in sel])
            law = power_law_fit(w, np.array([r[key] for r in sel]), np.array([r[err_key] for r in sel]))
            fits[f"P={pressure:g} gamma={gamma:g} {key}"] = dict(
                exponent=law.exponent, stderr=law.exponent_stderr, prefactor=law.prefactor, n_points=law.n_points,
                omega_range=[float(w.min()), float(w.max())] if len(w) else None)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "attenuation_split.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (args.out / "attenuation_split_fits.json").write_text(json.dumps(fits, indent=1))
    for key, law in fits.items():
        print(f"{key}: n = {law['exponent']:.2f} ± {law['stderr']:.2f} ({law['n_points']} points)")
    print(f"total {time.perf_counter() - start_all:.1f} s")
    plot(rows, args, args.figure)


def plot(rows, args, figure: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(args.pressures), figsize=(5 * len(args.pressures), 4.3), sharey=True)
    for ax, pressure in zip(np.atleast_1d(axes), args.pressures):
        for gamma, colour in zip(args.gammas, ["k", "tab:blue", "tab:orange", "tab:red"]):
            sel = [r for r in rows if r["pressure"] == pressure and r["gamma_hat"] == gamma]
            w = np.array([r["omega_hat"] for r in sel])
            if gamma == 0:
                a, e = np.array([r["alpha_scatt"] for r in sel]), np.array([r["alpha_scatt_err"] for r in sel])
                ax.errorbar(w, np.where(a > 0, a, np.nan), e, fmt="o-", color=colour, ms=4, capsize=2,
                            label=r"$\hat\alpha_{scatt}$ ($\hat\gamma\to 0$ limit)")
                d, de = np.array([r["alpha_hat"] for r in sel]), np.array([r["alpha_jack"] for r in sel])
                ax.errorbar(w * 1.02, np.where(d > 0, d, np.nan), de, fmt="o", mfc="none", color="grey", ms=4,
                            capsize=2, label=r"$\hat\alpha(\hat\gamma=0)$ direct")
            else:
                a = np.array([r["alpha_hat"] for r in sel])
                v, e = np.array([r["alpha_visc"] for r in sel]), np.array([r["alpha_visc_err"] for r in sel])
                ax.plot(w, a, "-", color=colour, lw=1, label=rf"$\hat\alpha_{{total}}$, $\hat\gamma$={gamma:g}")
                if gamma > 0.05:
                    ax.errorbar(w, np.where(v > 0, v, np.nan), e, fmt="s--", color=colour, ms=3, capsize=2,
                                label=rf"$\hat\alpha_{{visc}}$, $\hat\gamma$={gamma:g}")
        ref = np.geomspace(0.03, 0.3, 5)
        ax.plot(ref, 0.3 * ref**3, ":", color="grey", label=r"$\propto\hat\omega^3$ (Rayleigh, 2D)")
        ax.plot(ref, 0.03 * ref**2, "-.", color="grey", label=r"$\propto\hat\omega^2$")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\hat\omega = \omega\sqrt{m/\kappa}$")
        ax.set_title(rf"$\hat P$ = {pressure:g}")
        ax.grid(alpha=0.3, which="both")
    np.atleast_1d(axes)[0].set_ylabel(r"$\hat\alpha$ (per $d_{small}$)")
    np.atleast_1d(axes)[0].legend(fontsize=7, loc="lower right")
    fig.suptitle("Coherent-wave attenuation split: scattering (γ̂ = 0, absorbing layer) and viscous parts; "
                 f"2D, 2000 discs × {len(args.seeds)} seeds", fontsize=10)
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=150, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()
