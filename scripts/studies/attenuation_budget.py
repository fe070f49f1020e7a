"""The attenuation budget at the attenuation-split points (docs/linear_response.md, 'The complex-frequency
identity and the attenuation budget').

    PYTHONPATH=. .venv/bin/python scripts/studies/attenuation_budget.py \
        --packings results/lr_packings/packings --pressures 1e-3 1e-2 1e-1 --seeds 1 2 3 4 5 6 7 8

At the (P̂, ω̂, γ̂) of ``scripts/studies/lr_attenuation_split.py``, in the same channels and fit
(:func:`analysis.budget.channel_fits`): α̂ measured (the damped contact network) against α̂ predicted
by the undamped bonded network at the complex frequency Ω̂ (scattering and dispersion included), the
pre-stress part (their difference), the scattering part (the bonded network's γ̂ → 0 limit) and the
dispersive viscous part Im k̂(Ω̂) (:func:`analysis.budget.viscous_attenuation`), next to the 1D
Kelvin–Voigt value with γ_eff = γ.  Seeds whose packing is missing are skipped (the count is in the
table).  Writes ``attenuation_budget.csv`` and the figure ``attenuation_budget.png`` under ``--out``
(default ``results/attenuation_budget``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.atomic import atomic_write_csv
from analysis.budget import attenuation_budget, channel_fits
from analysis.results import load_packing

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "lr_packings" / "packings")
    parser.add_argument("--pressures", type=float, nargs="+", default=[1e-3, 1e-2, 1e-1])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6, 7, 8])
    parser.add_argument("--omegas", type=float, nargs="+", default=list(np.geomspace(0.03, 1.0, 10)))
    parser.add_argument("--gammas", type=float, nargs="+", default=[0.0, 0.03, 0.1, 1.0])
    parser.add_argument("--slab", type=float, default=2.0)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "attenuation_budget")
    args = parser.parse_args()
    rows = []
    start = time.perf_counter()
    for pressure in args.pressures:
        files = [args.packings / f"d2_p{pressure:g}_s{s}" / "packing.h5" for s in args.seeds]
        packings = [load_packing(f) for f in files if f.exists()]
        if not packings:
            print(f"P̂={pressure:g}: no packing, skipped")
            continue
        systems: dict = {}
        measured = np.zeros((len(args.omegas), len(args.gammas)))
        predicted, k_pred = np.zeros_like(measured), np.zeros_like(measured)
        for i, omega in enumerate(args.omegas):
            contacts = channel_fits(packings, omega, args.gammas, "contacts", args.slab, systems=systems)
            bonds = channel_fits(packings, omega, args.gammas, "bonds", args.slab, systems=systems)
            for j, gamma in enumerate(args.gammas):
                measured[i, j] = contacts[gamma][0].alpha_hat
                predicted[i, j], k_pred[i, j] = bonds[gamma][0].alpha_hat, bonds[gamma][0].k_hat
        for point in attenuation_budget(pressure, args.omegas, args.gammas, measured, predicted, k_pred):
            rows.append(dict(pressure=pressure, omega_hat=point.omega_hat, gamma_hat=point.gamma_hat,
                             n_seeds=len(packings), alpha_measured=point.alpha_measured,
                             alpha_predicted=point.alpha_predicted, alpha_prestress=point.alpha_prestress,
                             alpha_scattering=point.alpha_scattering, alpha_viscous=point.alpha_viscous,
                             alpha_kelvin_voigt=point.alpha_kelvin_voigt, alpha_dispersion=point.alpha_dispersion,
                             k_undamped=point.k_undamped, phase_over_group_speed=point.dispersion_exponent,
                             prestress_share=point.alpha_prestress / point.alpha_measured,
                             closure=point.closure))
        print(f"P̂={pressure:g}: {len(packings)} packings, done at {time.perf_counter() - start:.1f} s", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_csv(pd.DataFrame(rows), args.out / "attenuation_budget.csv")
    for r in rows:
        print(f"P̂={r['pressure']:g} ω̂={r['omega_hat']:.3g} γ̂={r['gamma_hat']:g} n={r['n_seeds']}: "
              f"meas {r['alpha_measured']:.4g} pred {r['alpha_predicted']:.4g} prestress {r['alpha_prestress']:+.3g} "
              f"scatt {r['alpha_scattering']:.3g} visc {r['alpha_viscous']:.3g} KV {r['alpha_kelvin_voigt']:.3g} "
              f"s {r['phase_over_group_speed']:.2f} closure {r['closure']:+.3f}")
    print(f"total {time.perf_counter() - start:.1f} s")
    plot(rows, args.pressures, args.out / "attenuation_budget.png")


def plot(rows, pressures, figure: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(pressures), figsize=(5 * len(pressures), 4.3), sharey=True)
    for ax, pressure in zip(np.atleast_1d(axes), pressures):
        sel = [r for r in rows if r["pressure"] == pressure and r["gamma_hat"] == 1.0]
        if not sel:
            continue
        w = np.array([r["omega_hat"] for r in sel])
        for key, style, label in [("alpha_measured", "ko-", r"measured (contacts)"),
                                  ("alpha_predicted", "s--", r"undamped bonds at $\hat\Omega$"),
                                  ("alpha_viscous", "^:", r"viscous + dispersion, Im $\hat k(\hat\Omega)$"),
                                  ("alpha_kelvin_voigt", "-.", r"1D Kelvin–Voigt, $\gamma_{eff}=\gamma$"),
                                  ("alpha_scattering", "v-", r"scattering (bonds, $\hat\gamma\to0$)")]:
            y = np.array([r[key] for r in sel])
            ax.plot(w, np.where(y > 0, y, np.nan), style, ms=4, label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\hat\omega$")
        ax.set_title(rf"$\hat P$ = {pressure:g}, $\hat\gamma$ = 1 ({sel[0]['n_seeds']} packings)")
        ax.grid(alpha=0.3, which="both")
    np.atleast_1d(axes)[0].set_ylabel(r"$\hat\alpha$ (per $d_{small}$)")
    np.atleast_1d(axes)[0].legend(fontsize=7)
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=150, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()
