#!/usr/bin/env python
"""Fit the long-wave granular model to a sediment CSV.

Usage::

    fit_data.py DATA.csv OUT.json FIGURE_STEM [C_WATER_M_S]

Writes OUT.json (atomically) with f_star_hz, f_star_hz_err, c0_m_s,
c0_m_s_err, chi2, n_points, dof, ... and FIGURE_STEM.png (+ .pdf).
See :mod:`analysis.fitting` for the model, the weights and the errors.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from analysis.fitting import fit_csv  # noqa: E402


def main(argv: list[str]) -> int:
    if len(argv) not in (3, 4):
        print(__doc__, file=sys.stderr)
        return 2
    csv, out_json, stem = argv[0], Path(argv[1]), Path(argv[2])
    c_water = float(argv[3]) if len(argv) == 4 else 1500.0
    result = fit_csv(csv, c_water=c_water)
    result.to_json(out_json)
    stem.parent.mkdir(parents=True, exist_ok=True)
    fig = result.plot()
    for ext in (".png", ".pdf"):
        fig.savefig(stem.with_name(stem.name + ext), dpi=150)
    print(
        f"c0 = {result.c0_m_s:.5g} ± {result.c0_m_s_err:.2g} m/s, "
        f"f* = {result.f_star_hz:.5g} ± {result.f_star_hz_err:.2g} Hz, "
        f"chi2/dof = {result.chi2:.4g}/{result.dof}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
