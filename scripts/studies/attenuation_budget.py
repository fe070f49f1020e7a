"""The attenuation budget at the attenuation-split points (docs/linear_response.md, 'The complex-frequency
identity and the attenuation budget').

    PYTHONPATH=. .venv/bin/python scripts/studies/attenuation_budget.py \
        --packings results/lr_packings/packings --pressures 1e-3 1e-2 1e-1

At the (P̂, ω̂, γ̂) of ``scripts/studies/lr_attenuation_split.py``, in the same channels and fit
(:func:`analysis.budget.budget_table`): α̂ measured (the damped contact network) against α̂ predicted
by the undamped contact network at the complex frequency Ω̂ (scattering, dispersion and the pre-stress's
stiffness included), the closure (α̂_pred − α̂_meas)/α̂_meas with its jackknife error over packings, the
pre-stress part split into its stiffness share (undamped contacts against undamped bonds at Ω̂) and its
damping share (the iω̂γ̂K_g term: measured less predicted), and the bonded network's additive split into
scattering (its γ̂ → 0 limit) and the dispersive viscous part Im k̂(Ω̂)
(:func:`analysis.budget.viscous_attenuation`), next to the 1D Kelvin–Voigt value with γ_eff = γ.  Seeds
whose packing is missing are skipped (the count is in the table).  Writes ``attenuation_budget.csv``,
``channel_scattering.csv`` (with γ̂ = 0 in ``--gammas``: the undamped contact network's coherent α̂ and k̂ at
real ω̂) and the figure ``attenuation_budget.png`` under ``--out`` (default ``results/attenuation_budget``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.atomic import atomic_write_csv
from analysis.budget import budget_table
from analysis.results import load_packing

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packings", type=Path, default=ROOT / "results" / "lr_packings" / "packings")
    parser.add_argument("--pressures", type=float, nargs="+", default=[1e-3, 1e-2, 1e-1])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 73)))
    parser.add_argument("--omegas", type=float, nargs="+", default=list(np.geomspace(0.03, 1.0, 10)))
    # γ̂ = 0 (the undamped channel at real ω̂) only on request: it can meet a resonance of a floppy cluster
    parser.add_argument("--gammas", type=float, nargs="+", default=[0.03, 0.1, 1.0])
    parser.add_argument("--slab", type=float, default=2.0)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "attenuation_budget")
    parser.add_argument("--plot-only", action="store_true", help="redraw the figure from --out's attenuation_budget.csv")
    args = parser.parse_args()
    if args.plot_only:
        rows = pd.read_csv(args.out / "attenuation_budget.csv").to_dict("records")
        plot(rows, sorted({r["pressure"] for r in rows}), args.out / "attenuation_budget.png")
        return
    rows, scattering_rows = [], []
    start = time.perf_counter()
    for pressure in args.pressures:
        files = [args.packings / f"d2_p{pressure:g}_s{s}" / "packing.h5" for s in args.seeds]
        packings = [load_packing(f) for f in files if f.exists()]
        if not packings:
            print(f"P̂={pressure:g}: no packing, skipped")
            continue
        table, scattering = budget_table(packings, pressure, args.omegas, args.gammas, args.slab)
        rows += table
        scattering_rows += scattering
        print(f"P̂={pressure:g}: {len(packings)} packings, done at {time.perf_counter() - start:.1f} s", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_csv(pd.DataFrame(rows), args.out / "attenuation_budget.csv")
    if scattering_rows:
        atomic_write_csv(pd.DataFrame(scattering_rows), args.out / "channel_scattering.csv")
    for r in rows:
        print(f"P̂={r['pressure']:g} ω̂={r['omega_hat']:.3g} γ̂={r['gamma_hat']:g} n={r['n_seeds']}: "
              f"meas {r['alpha_measured']:.4g} pred {r['alpha_predicted']:.4g} bonds {r['alpha_bonds']:.4g} "
              f"prestress {r['alpha_prestress']:+.3g} (stiffness {r['alpha_prestress_stiffness']:+.3g}, damping "
              f"{r['alpha_prestress_damping']:+.3g}) scatt {r['alpha_scattering']:.3g} visc {r['alpha_viscous']:.3g} "
              f"KV {r['alpha_kelvin_voigt']:.3g} s {r['phase_over_group_speed']:.2f} "
              f"closure {r['closure']:+.4f} ± {r['closure_err']:.4f} additive {r['additive_closure']:+.3f}")
    closures = np.array([abs(r["closure"]) for r in rows])
    errors_2 = 2 * np.array([r["closure_err"] for r in rows])
    # resolved: the measured coherent wave is reliable (analysis.coherent.coherent_wave: its jackknife errors
    # and window pass analysis.waves.reliability), so a 10 % closure can be decided there
    resolved = np.array([bool(r["reliable"]) for r in rows])
    inside, outside = closures + errors_2 <= 0.1, closures - errors_2 > 0.1
    print(f"closure at the {int(resolved.sum())} of {len(rows)} points whose measured wave is reliable: max "
          f"{np.nanmax(closures[resolved]):.4f}, {int((closures[resolved] <= 0.1).sum())} within 10 %; at 2 jackknife "
          f"errors {int(inside[resolved].sum())} within 10 %, {int(outside[resolved].sum())} outside, "
          f"{int((resolved & ~inside & ~outside).sum())} undecided")
    print(f"total {time.perf_counter() - start:.1f} s")
    plot(rows, args.pressures, args.out / "attenuation_budget.png")


def plot(rows, pressures, figure: Path) -> None:
    """Top: α̂ and its parts against ω̂ at γ̂ = 1, one panel per P̂; bottom: the closure at every γ̂ with its
    jackknife error where the measured wave is reliable (open markers where it is not), and the ±10 % band."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(pressures), figsize=(5 * len(pressures), 7.6), sharex=True,
                             gridspec_kw={"height_ratios": [3, 2]}, squeeze=False)
    for column, pressure in enumerate(pressures):
        ax, bottom = axes[0, column], axes[1, column]
        sel = [r for r in rows if r["pressure"] == pressure and r["gamma_hat"] == 1.0]
        if not sel:
            continue
        w = np.array([r["omega_hat"] for r in sel])
        for key, style, label in [("alpha_measured", "ko-", r"measured (contacts)"),
                                  ("alpha_predicted", "s--", r"predicted: undamped contacts at $\hat\Omega$"),
                                  ("alpha_bonds", "d:", r"undamped bonds at $\hat\Omega$"),
                                  ("alpha_viscous", "^:", r"viscous + dispersion, Im $\hat k(\hat\Omega)$"),
                                  ("alpha_kelvin_voigt", "-.", r"1D Kelvin–Voigt, $\gamma_{eff}=\gamma$"),
                                  ("alpha_scattering", "v-", r"scattering (bonds, $\hat\gamma\to0$)")]:
            y = np.array([r[key] for r in sel])
            ax.plot(w, np.where(y > 0, y, np.nan), style, ms=4, label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(rf"$\hat P$ = {pressure:g}, $\hat\gamma$ = 1 ({sel[0]['n_seeds']} packings)")
        ax.grid(alpha=0.3, which="both")
        bottom.axhspan(-0.1, 0.1, color="0.9", label="±10 %")
        for gamma, marker, color in zip(sorted({r["gamma_hat"] for r in rows}), "osd^", ("C0", "C1", "C2", "C3")):
            pts = [r for r in rows if r["pressure"] == pressure and r["gamma_hat"] == gamma]
            good = [r for r in pts if r["reliable"]]
            bottom.errorbar([r["omega_hat"] for r in good], [r["closure"] for r in good],
                            yerr=[r["closure_err"] for r in good], fmt=marker, color=color, ms=4, capsize=2,
                            label=rf"$\hat\gamma$ = {gamma:g}")
            # points whose measured coherent wave is not reliable: open, without their (large) errors
            bottom.plot([r["omega_hat"] for r in pts if not r["reliable"]],
                        [r["closure"] for r in pts if not r["reliable"]], marker, color=color, mfc="none", ms=4,
                        alpha=0.5)
        bottom.axhline(0.0, color="k", lw=0.8)
        bottom.set_ylim(-0.5, 0.5)
        bottom.set_xscale("log")
        bottom.set_xlabel(r"$\hat\omega$")
        bottom.grid(alpha=0.3, which="both")
    axes[0, 0].set_ylabel(r"$\hat\alpha$ (per $d_{small}$)")
    axes[1, 0].set_ylabel(r"closure $(\hat\alpha_{pred}-\hat\alpha_{meas})/\hat\alpha_{meas}$")
    axes[0, 0].legend(fontsize=7)
    axes[1, 0].legend(fontsize=7)
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=150, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()
