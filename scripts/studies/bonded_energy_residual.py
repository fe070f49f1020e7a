#!/usr/bin/env python
"""What the bonded wave run's energy residual is made of, on the low-pressure packings of
``tests/test_waves_bonds.py`` (600 discs, P̂ = 10⁻³, A = 5·10⁻⁵, ω̂ = 0.5, γ̂ = 0.1, absorber 20 d,
the uncorrected step).

Usage::

    PYTHONPATH=. .venv/bin/python scripts/studies/bonded_energy_residual.py [--seeds 1 2 3 4 5]
        [--ramp-periods 3 40] [--out OUT_DIR]

Per seed: the packing (this checkout's protocol), then for each ramp length the contact run, the
bonded run, and the bonded run with pair granular switched off (κ = γ = 0 in ``pair_coeff``: grains no
bond holds can no longer touch anything, so the network is exactly the linear springs and dashpots
the budget counts).  The last is a counterfactual, not a physical run: the difference between the two
bonded residuals is the share of the unbonded closings, what is left is the budget's own residual
for that window (a slowly decaying transient of the γ̂ = 0.1 network, amplitude-independent).
Prints one line per run: the residual, dE/dt / P_in, the backbone grains that lost a contact and the
grains (backbone, rattlers) flagged as closing an unbonded contact.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from analysis.results import load_packing, load_waves_run
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import templates
from grainsound.packing.spec import PackingRun
from grainsound.waves.jobs import run_point
from grainsound.waves.spec import WavesRun

ROOT = Path(__file__).resolve().parents[2]
INPUTS = ROOT / "lammps_inputs"
#: The bonded deck's pair granular switched off (grains not bonded pass through each other).
NO_PAIR = ('if "${network} == bonds" then "pair_coeff * * hooke 0.0 0.0 tangential linear_nohistory 0.0 0.0 '
           'damping velocity"\n')


def _no_pair_template(folder: Path) -> Path:
    text = (INPUTS / "waves.lmp").read_text()
    anchor = "group           left  type"
    if anchor not in text:
        raise RuntimeError("waves.lmp changed: cannot place the pair_coeff override")
    path = folder / "waves.lmp"
    path.write_text(text.replace(anchor, NO_PAIR + anchor, 1))
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    parser.add_argument("--ramp-periods", type=int, nargs="+", default=[3, 40])
    parser.add_argument("--out", type=Path, default=None, help="work folder (default: a temporary one)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as scratch:
        out = args.out or Path(scratch)
        out.mkdir(parents=True, exist_ok=True)
        no_pair = _no_pair_template(Path(scratch))
        print(f"{'seed':>4s} {'ramp':>4s} {'run':16s} {'residual':>10s} {'dE/P_in':>8s} {'opened':>6s} "
              f"{'closed bb':>9s} {'closed rattl':>12s}")
        for seed in args.seeds:
            spec = PackingRun(name="t", dimension=2, n_grains=600, pressure_target=1e-3, seed=seed)
            folder = out / spec.run_id
            run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                            templates(INPUTS), progress=lambda message: None)
            rattler = np.asarray(load_packing(folder / "packing.h5").grains["rattler"], bool)
            for ramp in args.ramp_periods:
                for label, network, template in (("contacts", "contacts", INPUTS / "waves.lmp"),
                                                 ("bonds", "bonds", INPUTS / "waves.lmp"),
                                                 ("bonds, no pair", "bonds", no_pair)):
                    run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=1e-3, seed=seed,
                                   omega_hat=0.5, gamma_hat=0.1, amplitude=5e-5, absorber_length=20.0,
                                   absorber_strength=1.0, network=network, dashpot_correction=False,
                                   ramp_periods=ramp)
                    where = out / f"r{ramp}_{label.replace(', ', '_').replace(' ', '_')}" / run.run_id
                    h = load_waves_run(run_point(run, where, template, folder / "packing.h5",
                                                 folder / "packing.data")).health
                    final = np.loadtxt(where / "final.dump", skiprows=9, ndmin=2)
                    opened = int(((final[:, 6] < final[:, 5]) & ~rattler).sum())
                    closed = final[:, 8] > 0
                    print(f"{seed:4d} {ramp:4d} {label:16s} {h['energy_residual']:+10.2e} "
                          f"{h['energy_rate'] / h['power_in']:+8.3f} {opened:6d} {int((closed & ~rattler).sum()):9d} "
                          f"{int((closed & rattler).sum()):12d}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
