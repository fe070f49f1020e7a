"""Effective 1D medium per pressure (and γ̂) from a waves sweep's waves_by_pressure.csv (docs/waves.md, 'Campaign').

    .venv/bin/python scripts/studies/waves_effective_medium.py results/thesis_2d_subset/waves_by_pressure.csv

Fits c_eff = √κ_eff and τ_eff = γ_eff/κ_eff of the 1D chain (:func:`analysis.effective_medium.fit_effective_medium`)
to the reliable over-seed points of every (P̂, γ̂), weighted by the std over seeds; prints γ_eff/γ = τ_eff/γ̂
and the misfits, writes ``effective_medium.csv`` and the collapse figure ``waves_effective_medium.png/.pdf``
under ``--out`` (default ``results/waves_effective_medium/<sweep>``, the sweep being the folder of the
table): measured α̂/k̂ against ω̂τ_eff with the effective chain's curve (one curve for every point if
the effective medium describes them).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.effective_medium import effective_q, fit_effective_medium
from analysis.figures import _pressure_colours, plt, save_figure

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("table", type=Path)
    parser.add_argument("--model", default="continuum", choices=["continuum", "lattice"])
    parser.add_argument("--out", type=Path, default=None, help="default: results/waves_effective_medium/<sweep>")
    parser.add_argument("--figure", type=Path, default=None, help="figure stem (default: OUT/waves_effective_medium)")
    args = parser.parse_args()
    args.out = args.out or ROOT / "results" / "waves_effective_medium" / args.table.resolve().parent.name
    args.figure = args.figure or args.out / "waves_effective_medium"
    args.out.mkdir(parents=True, exist_ok=True)
    table = pd.read_csv(args.table)
    good = table[table["reliable"].astype(bool)]
    rows = []
    for (p, g), sub in good.groupby(["pressure", "gamma_hat"]):
        if len(sub) < 2:
            continue
        fit = fit_effective_medium(sub["omega_hat"], sub["k_hat"], sub["alpha_hat"], g, k_err=sub["k_hat_std"],
                                   alpha_err=sub["alpha_hat_std"], model=args.model)
        rows.append({"pressure": p, "gamma_hat": g, "omega_min": sub["omega_hat"].min(),
                     "omega_max": sub["omega_hat"].max(), "c_L_hat": sub["c_L_hat"].mean(), **fit.as_dict()})
    out = pd.DataFrame(rows).sort_values(["gamma_hat", "pressure"], ascending=[True, False])
    out.to_csv(args.out / "effective_medium.csv", index=False)
    print("| γ̂ | P̂ | points (ω̂ range) | c_eff | c_L | τ_eff | γ_eff/γ | rms k̂ misfit | rms α̂ misfit |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in out.itertuples():
        print(f"| {r.gamma_hat:g} | {r.pressure:g} | {r.n_points} ({r.omega_min:g}–{r.omega_max:g}) | "
              f"{r.c_eff:.4f} ± {r.c_eff_err:.2g} | {r.c_L_hat:.4f} | {r.tau_eff:.4g} ± {r.tau_eff_err:.2g} | "
              f"{r.gamma_ratio:.3g} ± {r.gamma_ratio_err:.2g} | {100 * r.rms_k:.2g} % | {100 * r.rms_alpha:.2g} % |")
    fig, ax = plt.subplots(figsize=(6, 4.4), constrained_layout=True)
    norm, cmap = _pressure_colours(out["pressure"])
    markers = dict(zip(sorted(set(out["gamma_hat"])), "os^Dv"))
    for r in out.itertuples():
        sub = good[(good["pressure"] == r.pressure) & (good["gamma_hat"] == r.gamma_hat)]
        x = sub["omega_hat"] * r.tau_eff
        ax.loglog(x, sub["alpha_hat"] / sub["k_hat"], markers[r.gamma_hat], color=cmap(norm(r.pressure)),
                  mec="k", mew=0.4, ms=5)
    xs = np.geomspace(1e-3, 1e2, 200)
    q = effective_q(xs, 1.0, 1.0, "continuum")
    ax.loglog(xs, q.imag / q.real, "k-", lw=1, label="Kelvin–Voigt continuum (1D)")
    for g, m in markers.items():
        ax.plot([], [], m, color="0.3", ls="none", label=f"γ̂ = {g:g}")
    ax.set(xlabel=r"$\hat\omega\,\tau_{eff}$", ylabel=r"$\hat\alpha/\hat k$",
           xlim=(0.5 * (good["omega_hat"].min() * out["tau_eff"].min()), 2 * good["omega_hat"].max() * out["tau_eff"].max()))
    ax.legend(fontsize=7)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label=r"$\hat P$")
    ax.set_title("collapse onto the effective 1D medium (one τ_eff per P̂, γ̂)", fontsize=9)
    save_figure(fig, args.figure, {"source": str(args.table)})


if __name__ == "__main__":
    main()
