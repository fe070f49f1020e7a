"""Shared fixtures: run chain points through the real pipeline steps (render → LAMMPS → extract)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import numpy as np

from analysis import layout
from analysis.results import load_waves_run
from grainsound.chain import jobs as chain_jobs
from grainsound.chain.validation import validation_run
from grainsound.chain.spec import ChainRun
from grainsound.packing.protocol import templates
from grainsound.waves.spec import WavesRun
from grainsound.waves.plan import absorber_damping
from grainsound.waves.jobs import run_point as run_waves_job

PROJECT = Path(__file__).resolve().parent.parent
TEMPLATES = PROJECT / "lammps_inputs"
TEMPLATE = TEMPLATES / "chain.lmp"
#: The packing protocol's templates by role, as the build rule passes them.
PACKING_TEMPLATES = templates(TEMPLATES)
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
#: A two-run sweep that finishes in seconds (workflow tests).
TINY = """
name: tiny
n_grains: 120
sweep:
  omega_hat: [1.0]
  gamma_hat: [1.0, 10.0]
"""


def make_run(omega_hat: float, gamma_hat: float, mode: str = "continuous", n_grains: int | None = None,
             amplitude: float = 1e-4) -> ChainRun:
    """The validation run at (ω̂, γ̂) (:func:`grainsound.chain.validation.validation_run`)."""
    return validation_run(omega_hat, gamma_hat, mode, n_grains, amplitude)


def run_point(run: ChainRun, folder: Path) -> Path:
    """Render, run and extract one run in ``folder`` with the project's template."""
    return chain_jobs.run_point(run, folder, TEMPLATE)


def chain_files(folder: Path) -> dict[str, Path]:
    """The dumps and tables a chain run wrote into ``folder``, by the names ``extract_run`` takes."""
    return {"initial": folder / layout.INITIAL_DUMP, "signal": folder / layout.SIGNAL_DUMP,
            "final": folder / layout.FINAL_DUMP, "energy": folder / layout.ENERGY_TXT,
            "health": folder / layout.HEALTH_TXT}


def run_points(runs: list[ChainRun], base: Path) -> dict[str, Path]:
    """Run several points on 2 worker processes (the machine has 2 cores)."""
    return chain_jobs.run_points(runs, base, TEMPLATE, workers=2)


def weak_contact_case(tmp_path: Path, drive: dict) -> tuple[WavesRun, Path]:
    """The weak-contact case (tests/test_waves.py, tests/test_waves_linear_start.py): 400 discs, W = 5,
    P̂ = 1e-3, seed 1, ω̂ = 0.5, γ̂ = 1, the run as a config with ``drive`` expands it (auto amplitude and
    absorber) and the folder of its packing (built in ``tmp_path``)."""
    from grainsound.common.config import validate_config
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun
    from grainsound.waves.plan import expand

    spec = PackingRun(name="weak", dimension=2, n_grains=400, pressure_target=1e-3, seed=1, width_factor=5.0)
    folder = tmp_path / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    config = validate_config({"name": "weak", "system": "waves", "engine": "lammps", "dimension": 2,
                              "n_grains": spec.n_grains, "packing": {"width_factor": spec.width_factor},
                              "timestep": {"tolerance": 1e-2}, "drive": drive,
                              "sweep": {"pressure": [spec.pressure_target], "seed": [spec.seed],
                                        "omega_hat": [0.5], "gamma_hat": [1.0]}})
    (run,) = expand(config)
    return run, folder


def run_waves_point(run: WavesRun, packing_folder: Path, packing):
    """Run one waves point (the project's deck) next to ``packing_folder`` and load it.

    Returns the result, the complex x-amplitude field normalised by the driven wall's own lock-in
    amplitude (u_wall = A sin ω̂t̂ ⇒ Z_wall = iA), and the absorber's per-grain damping η, the two
    things a linear solve of the same packing needs to be compared with it.
    """
    result = load_waves_run(run_waves_job(run, packing_folder.parent / run.run_id, TEMPLATES / "waves.lmp",
                                          packing_folder / "packing.h5", packing_folder / "packing.data"))
    grains = result.grains()
    z = grains["amplitude_real"] + 1j * grains["amplitude_imag"]
    walls = packing.grains["walls"]
    eta = absorber_damping(run, packing.grains["positions"][:, 0], walls)
    return result, z / np.mean(z[walls == -1]), eta


@pytest.fixture(scope="session")
def project_root() -> Path:
    return PROJECT
