#!/usr/bin/env python
"""Energy balance W = D + ΔK + ΔŨ of a few chain runs (both drives, γ̂ = 0 … 10).

Usage::

    PYTHONPATH=. .venv/bin/python scripts/studies/energy_balance.py [OUT_DIR]

Runs each point through the pipeline (render → LAMMPS → extract) in OUT_DIR
(default: results/energy_balance) and prints the drive work, dashpot loss, energy
change and the residual, absolute and relative (see :mod:`analysis.health`).
"""

from __future__ import annotations

import sys
from pathlib import Path

from analysis.results import load_run
from grainsound.chain.jobs import run_points
from grainsound.chain.validation import validation_run

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "lammps_inputs" / "chain.lmp"

POINTS = [("continuous", 0.2, 0.1, 400), ("continuous", 0.5, 1.0, 400), ("continuous", 1.0, 10.0, 120),
          ("continuous", 0.5, 0.0, 200), ("pulse", 0.5, 0.1, 600), ("pulse", 1.0, 1.0, 400)]


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else ROOT / "results" / "energy_balance"
    runs = [validation_run(w, g, mode=m, n_grains=n) for m, w, g, n in POINTS]
    results = run_points(runs, out, TEMPLATE)
    print(f"{'run':24s} {'W':>11s} {'D':>11s} {'ΔK+ΔŨ':>11s} {'residual':>10s} {'relative':>9s} ok")
    for run in runs:
        h = load_run(results[run.run_id]).health
        change = h["kinetic_end"] - h["kinetic_start"] + h["elastic_end"] - h["elastic_start"]
        print(f"{run.run_id:24s} {h['drive_work']:11.4e} {h['dashpot_loss']:11.4e} {change:11.4e} "
              f"{h['energy_residual_abs']:10.2e} {h['energy_residual']:9.2e} {h['energy_ok']}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
