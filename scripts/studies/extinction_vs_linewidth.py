"""The channel's coherent extinction against the plane-wave linewidth of periodic boxes at the same P̂
(docs/plane_waves.md, 'Extinction length against linewidth').

    PYTHONPATH=. .venv/bin/python scripts/studies/extinction_vs_linewidth.py \
        --lines results/plane_wave_damping/lines.csv --coherent results/thesis_2d/waves_coherent.csv

A plane wave of the undamped packing loses its coherent energy at the rate Γ(k) (the full width of
ω̂ Im χ, ``scripts/studies/plane_wave_damping.py``); a wave driven at ω̂ travelling at the group speed
ĉ_g then loses its coherent *intensity* over ℓ̂ = ĉ_g/Γ, i.e. its coherent amplitude decays at
α̂_s = Γ/(2ĉ_g).  The channel measures α̂_s directly: the ensemble-coherent wave's γ̂ → 0 intercept
(``alpha_scattering`` of ``waves_coherent.csv``, :func:`analysis.coherent.extinction`).  Per P̂ present in
both: the boxes' longitudinal lines give Γ(ω̂) and ĉ_g (:func:`analysis.plane_waves.linewidth_model`); errors by a jackknife over the box seeds, and the channel's
error from its table.  Writes ``extinction_vs_linewidth.csv`` and ``.png`` under ``--out`` (default
``results/extinction_vs_linewidth``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.atomic import atomic_write_csv
from analysis.coherent import jackknife
from analysis.plane_waves import linewidth_model_of

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=Path, default=ROOT / "results" / "plane_wave_damping" / "lines.csv")
    parser.add_argument("--coherent", type=Path, default=ROOT / "results" / "thesis_2d" / "waves_coherent.csv")
    parser.add_argument("--max-grains", type=int, default=4000,
                        help="use the boxes up to this many grains (the 2000-disc ones of the default study)")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "extinction_vs_linewidth")
    args = parser.parse_args()
    lines = pd.read_csv(args.lines)
    lines = lines[lines["n_grains"] <= args.max_grains]  # one box size
    full = pd.read_csv(args.coherent)
    full = full[full["dimension"] == 2]
    # alpha_scattering is the γ̂ → 0 intercept through the point's reliable γ̂ (analysis.coherent): one row per
    # (P̂, ω̂) carries it; its inputs are the reliable rows of that (P̂, ω̂)
    table = full[full["gamma_hat"] == full["gamma_hat"].min()]
    rows = []
    for pressure in sorted(set(lines["pressure"]).intersection(table["pressure"])):
        box = lines[np.isclose(lines["pressure"], pressure)]
        longitudinal = box[box["polarisation"] == "longitudinal"]
        model = linewidth_model_of(longitudinal)
        seeds = sorted(box["seed"].unique())
        replicas = ([linewidth_model_of(longitudinal[longitudinal["seed"] != s]) for s in seeds]
                    if len(seeds) >= 3 else [])
        print(f"P̂ = {pressure:g}: {model.n_lines} resolved L lines of {len(seeds)} boxes, Γ ∝ Ω^{model.exponent:.2f} "
              f"over Ω = {model.omega_min:.3f}–{model.omega_max:.3f}, c₀ = {model.c0:.3f}")
        for _, point in table[np.isclose(table["pressure"], pressure)].sort_values("omega_hat").iterrows():
            w = float(point["omega_hat"])
            width, group, alpha_box = model.width(w), model.group_speed(w), model.attenuation(w)
            if not np.isfinite(alpha_box):
                continue
            alpha_box_err = jackknife([m.attenuation(w) for m in replicas]) if replicas else np.nan
            alpha_channel, err = float(point["alpha_scattering"]), float(point["alpha_scattering_err"])
            same = full[np.isclose(full["pressure"], pressure) & np.isclose(full["omega_hat"], w)]
            inputs = sorted(float(g) for g in same.loc[same["reliable"].astype(bool), "gamma_hat"])
            ratio = alpha_box / alpha_channel
            rows.append(dict(pressure=pressure, omega_hat=w, gamma_hat_smallest=float(point["gamma_hat"]),
                             width=width, group_speed=group, alpha_box=alpha_box, alpha_box_err=alpha_box_err,
                             ell_box=1 / (2 * alpha_box), alpha_channel=alpha_channel, alpha_channel_err=err,
                             ell_channel=1 / (2 * alpha_channel), ratio=ratio,
                             ratio_err=ratio * float(np.hypot(alpha_box_err / alpha_box, err / alpha_channel)),
                             intercept_gammas=" ".join(f"{g:g}" for g in inputs), n_box_lines=model.n_lines))
            r = rows[-1]
            print(f"  ω̂ = {w:g}: box Γ = {width:.4f}, ĉ_g = {group:.3f}, α̂ = {alpha_box:.4f} ± {alpha_box_err:.4f}; "
                  f"channel α̂ = {alpha_channel:.4f} ± {err:.4f} (intercept through the reliable γ̂ = "
                  f"{r['intercept_gammas'] or 'none'}); box/channel = {ratio:.2f} ± {r['ratio_err']:.2f}")
    if not rows:
        raise SystemExit("no pressure and frequency shared by the boxes' resolved lines and the channel's table")
    args.out.mkdir(parents=True, exist_ok=True)
    frame = pd.DataFrame(rows)
    atomic_write_csv(frame, args.out / "extinction_vs_linewidth.csv")
    plot(frame, args.out / "extinction_vs_linewidth.png")


def plot(frame: pd.DataFrame, figure: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for (pressure, group), marker in zip(frame.groupby("pressure"), "osd"):
        ax.errorbar(group["omega_hat"], group["alpha_channel"], yerr=group["alpha_channel_err"], fmt=marker + "-",
                    ms=5, capsize=2, label=rf"channel, coherent $\hat\gamma\to0$ ($\hat P$ = {pressure:g})")
        ax.errorbar(group["omega_hat"], group["alpha_box"], yerr=group["alpha_box_err"], fmt=marker + "--", mfc="none",
                    ms=5, capsize=2, label=rf"periodic boxes, $\Gamma_L/2\hat c_g$ ($\hat P$ = {pressure:g})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\hat\omega$")
    ax.set_ylabel(r"scattering attenuation $\hat\alpha_s$ (per $d_{small}$)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=150, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()
