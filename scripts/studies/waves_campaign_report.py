"""The numbers of a waves campaign for docs/waves.md: pressure trend, reliability reach, cost.

    .venv/bin/python scripts/studies/waves_campaign_report.py results/thesis_2d_subset

Reads ``summary.csv``, ``waves_by_pressure.csv``, ``timings.csv`` and the Snakemake benchmarks of the
sweep folder.  Prints (1) per (ω̂, γ̂) the over-seed α̂ and ĉ per pressure and the ratios lowest/highest
P̂ (only points reliable at both), (2) per pressure and γ̂ the largest ω̂γ̂ with every seed reliable and the
largest with any seed reliable, and the reasons of the first failures, (3) the wall and CPU times.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    args = parser.parse_args()
    summary = pd.read_csv(args.folder / "summary.csv")
    table = pd.read_csv(args.folder / "waves_by_pressure.csv")
    pressures = sorted(set(table["pressure"]), reverse=True)
    hi, lo = pressures[0], pressures[-1]
    print(f"## trend: α̂ and ĉ per P̂ (mean ± std over seeds; '—' not reliable), ratios P̂={lo:g} / P̂={hi:g}\n")
    head = " | ".join(f"α̂ P̂={p:g}" for p in pressures) + " | " + " | ".join(f"ĉ P̂={p:g}" for p in pressures)
    print(f"| ω̂ | γ̂ | ω̂γ̂ | {head} | α̂ ratio | ĉ ratio |")
    print("|" + "---|" * (5 + 2 * len(pressures)))
    for (g, w), sub in table.groupby(["gamma_hat", "omega_hat"]):
        by_p = {r.pressure: r for r in sub.itertuples()}
        cells_a, cells_c = [], []
        for p in pressures:
            r = by_p.get(p)
            ok = r is not None and r.reliable
            cells_a.append(f"{r.alpha_hat:.4g} ± {r.alpha_hat_std:.1g}" if ok else "—")
            cells_c.append(f"{r.c_hat:.4g} ± {r.c_hat_std:.1g}" if ok else "—")
        both = hi in by_p and lo in by_p and by_p[hi].reliable and by_p[lo].reliable
        ra = f"{by_p[lo].alpha_hat / by_p[hi].alpha_hat:.3g}" if both else "—"
        rc = f"{by_p[lo].c_hat / by_p[hi].c_hat:.3g}" if both else "—"
        print(f"| {w:g} | {g:g} | {w * g:.3g} | " + " | ".join(cells_a + cells_c) + f" | {ra} | {rc} |")
    print("\n## reach: largest ω̂γ̂ reliable at every seed / at any seed; first failure\n")
    print("| P̂ | γ̂ | max ω̂γ̂ (all seeds) | max ω̂ | max ω̂γ̂ (any seed) | first unreliable ω̂ | reason (one seed) |")
    print("|---|---|---|---|---|---|---|")
    for (p, g), sub in table.groupby(["pressure", "gamma_hat"], sort=False):
        sub = sub.sort_values("omega_hat")
        ok = sub[sub["reliable"].astype(bool)]
        seeds = summary[(summary["pressure"] == p) & (summary["gamma_hat"] == g)]
        any_ok = seeds[seeds["reliable"].astype(bool)]
        bad = sub[~sub["reliable"].astype(bool)]
        first = bad["omega_hat"].min() if len(bad) else float("nan")
        reason = ""
        if len(bad):
            rows = seeds[(seeds["omega_hat"] == first) & ~seeds["reliable"].astype(bool)]
            reason = str(rows["reliability"].iloc[0])[:90] if len(rows) else ""
        print(f"| {p:g} | {g:g} | {ok['omega_gamma'].max() if len(ok) else float('nan'):.3g} | "
              f"{ok['omega_hat'].max() if len(ok) else float('nan'):g} | "
              f"{(any_ok['omega_hat'] * any_ok['gamma_hat']).max() if len(any_ok) else float('nan'):.3g} | "
              f"{first:g} | {reason} |")
    print(f"\nreliable points: {int(summary['reliable'].sum())} of {len(summary)} runs; "
          f"{int(table['reliable'].sum())} of {len(table)} over-seed points")
    bench = args.folder / "benchmarks"
    for rule in sorted(p.name for p in bench.iterdir() if p.is_dir()):
        frames = [pd.read_csv(f, sep="\t") for f in (bench / rule).glob("*.tsv")]
        if frames:
            b = pd.concat(frames)
            print(f"{rule}: {len(b)} jobs, wall {b['s'].sum():.0f} s summed ({b['s'].mean():.2f} s mean), "
                  f"CPU {b['cpu_time'].sum():.0f} s")
    timings = pd.read_csv(args.folder / "timings.csv")
    print(f"solve time (the sparse solves alone): {timings['wall_seconds'].sum():.1f} s "
          f"({timings['wall_seconds'].mean() * 1e3:.0f} ms mean)")


if __name__ == "__main__":
    main()
