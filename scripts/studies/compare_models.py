#!/usr/bin/env python
"""Granular fit and continuum models over the shipped sediment data, in one figure.

Usage::

    compare_models.py [DATA.csv [FIGURE_STEM [C_WATER_M_S]]]

Defaults: data/sediment/zhou2009_sandy_lf.csv, results/compare_models/models_vs_data, 1500 m/s.
Fits (c0, f*) with :func:`analysis.fitting.fit_csv`, draws the Biot-Stoll, EDF, GS and
VGS(lambda) presets of :mod:`analysis.continuum` (see docs/continuum.md) and writes
FIGURE_STEM.png/.pdf; prints the fit and the model values at a few frequencies.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from analysis.figures import save_figure  # noqa: E402
from analysis.fitting import fit_csv  # noqa: E402
from analysis.model_comparison import model_curves, plot_models_vs_data  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str]) -> int:
    if len(argv) > 3:
        print(__doc__, file=sys.stderr)
        return 2
    data = Path(argv[0]) if argv else ROOT / "data/sediment/zhou2009_sandy_lf.csv"
    stem = Path(argv[1]) if len(argv) > 1 else ROOT / "results/compare_models/models_vs_data"
    c_water = float(argv[2]) if len(argv) > 2 else 1500.0
    fit = fit_csv(data, c_water=c_water)
    save_figure(plot_models_vs_data(fit, data_label=data.name), stem)
    print(f"data {data}: c0 = {fit.c0_m_s:.5g} ± {fit.c0_m_s_err:.2g} m/s, "
          f"f* = {fit.f_star_hz:.5g} ± {fit.f_star_hz_err:.2g} Hz, chi2/dof = {fit.chi2:.4g}/{fit.dof}")
    f = np.array([1e2, 1e3, 1e4, 1e5])
    for label, cur in model_curves(f).items():
        cells = ", ".join(f"{fi:g} Hz: {r:.4f}, {a:.3g} dB/m" for fi, r, a in
                          zip(f, cur.speed_ratio, cur.attenuation_db_per_m))
        print(f"{label}: {cells}")
    print(f"wrote {stem}.png/.pdf")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
