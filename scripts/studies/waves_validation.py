"""Square-lattice validation of system waves: LAMMPS (waves.lmp through the real job) against the
exact time-discrete chain q̂_Verlet(ω̂, γ̂, Δt̂) (docs/waves.md).

    PYTHONPATH=. .venv/bin/python scripts/studies/waves_validation.py [folder]

The runs go to ``folder`` (default ``results/waves_validation``).
"""
import sys
import time
from pathlib import Path

from analysis.results import load_waves_run
from grainsound.packing.lattice import write_square_lattice
from grainsound.waves.spec import WavesRun
from grainsound.waves.jobs import run_point

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "lammps_inputs" / "waves.lmp"
CASES = [(1.0, 1.0, 0.0), (1.2, 0.3, 0.0), (1.0, 1.0, 20.0), (0.5, 2.0, 30.0)]
base = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "results" / "waves_validation"
print("omega_hat gamma_hat absorber dt_hat n_steps wall_s n_slabs fit_x k_rel_err alpha_rel_err k_stderr/k reliable")
for w, g, absorber in CASES:
    folder = base / f"w{w:g}_g{g:g}_a{absorber:g}"
    data, h5 = write_square_lattice(folder / "packing", 100, 4, 0.9)
    run = WavesRun(name="validation", packing_id="lattice", dimension=2, pressure=0.1, seed=0, omega_hat=w,
                   gamma_hat=g, amplitude=1e-4, tolerance=1e-2, slab_width=0.9, absorber_length=absorber,
                   absorber_strength=1.0 if absorber else 0.0)
    t0 = time.perf_counter()
    r = load_waves_run(run_point(run, folder / "run", TEMPLATE, h5, data))
    f, th = r.fit, r.theory
    print(f"{w:g} {g:g} {absorber:g} {r.plan['dt_hat']:.4g} {r.plan['n_steps']} {time.perf_counter() - t0:.2f} "
          f"{f['n_slabs']} [{f['fit_x_min']:.3g},{f['fit_x_max']:.3g}) {f['k_hat'] / th['k_hat_verlet'] - 1:.2e} "
          f"{f['alpha_hat'] / th['alpha_hat_verlet'] - 1:.2e} {f['k_hat_err'] / f['k_hat']:.1e} {f['reliable']}")
