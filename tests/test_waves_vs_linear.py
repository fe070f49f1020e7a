"""The two engines validate each other (issues 10 and 11): on the same 2D packing, a continuously
driven LAMMPS run (lammps_inputs/waves.lmp) and the time-discrete linear solve of that packing's
linearised equations (analysis.linear_response with the run's Δt̂ and the deck's absorber) agree
grain by grain and in the slab-fitted α̂ and k̂."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import PACKING_TEMPLATES, TEMPLATES

from analysis.linear_response import LinearSystem, driven_response
from analysis.results import load_packing, load_waves_run
from analysis.waves import fit_slabs
from grainsound.packing_jobs import run_packing_job
from grainsound.specs import PackingRun, WavesRun
from grainsound.waves import absorber_damping
from grainsound.waves_jobs import run_point

pytestmark = pytest.mark.lammps

POINTS = [(0.5, 1.0), (1.0, 0.3)]


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    spec = PackingRun(name="t", dimension=2, n_grains=600, pressure_target=1e-2, seed=3)
    folder = tmp_path_factory.mktemp("xval") / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    return spec, folder


@pytest.fixture(scope="module")
def compared(packing):
    spec, folder = packing
    pk = load_packing(folder / "packing.h5")
    system = LinearSystem.from_packing(pk)
    out = {}
    for omega_hat, gamma_hat in POINTS:
        run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=spec.pressure_target,
                       seed=spec.seed, omega_hat=omega_hat, gamma_hat=gamma_hat, amplitude=1e-5,
                       absorber_length=20.0, absorber_strength=1.0)
        result = load_waves_run(run_point(run, folder.parent / run.run_id, TEMPLATES / "waves.lmp",
                                          folder / "packing.h5", folder / "packing.data"))
        grains = result.grains()
        z = grains["amplitude_real"] + 1j * grains["amplitude_imag"]
        walls = pk.grains["walls"]
        # the drive's own lock-in amplitude (u_wall = A sin ω̂t̂ ⇒ Z_wall = iA) normalises the field
        z_wall = np.mean(z[walls == -1])
        eta = absorber_damping(run, pk.grains["positions"][:, 0], walls)
        solve = driven_response(system, omega_hat, gamma_hat, dt_hat=result.plan["dt_hat"], eta=eta)
        out[(omega_hat, gamma_hat)] = (result, z / z_wall, solve.x_amplitude, grains["used"], run)
    return out


@pytest.mark.parametrize("omega_hat,gamma_hat", POINTS)
def test_grain_by_grain_within_one_percent(compared, omega_hat, gamma_hat):
    """Relative L2 of the complex x-amplitude field over the LAMMPS fit window.  The linear solve
    is exact for the fixed network and the run's Δt̂; what remains is the LAMMPS run's own
    departure from a steady linear response: the ramp's transient left in the lock-in (the
    extraction admits 1e-3 unsteadiness per slab) and the O(A/δ) geometric nonlinearity of the
    contacts (A/δ̄ ≈ 1e-3 here).  The issue's bound is 1 %; the measured value is printed."""
    result, z_lmp, z_lin, used, _ = compared[(omega_hat, gamma_hat)]
    assert used.sum() > 50
    err = np.linalg.norm(z_lmp[used] - z_lin[used]) / np.linalg.norm(z_lin[used])
    print(f"ω̂={omega_hat} γ̂={gamma_hat}: relative L2 {err:.3e} over {used.sum()} grains")
    assert err < 0.01


@pytest.mark.parametrize("omega_hat,gamma_hat", POINTS)
def test_slab_fits_agree_within_half_a_percent(compared, omega_hat, gamma_hat):
    """The same extraction (analysis.waves.fit_slabs, same window and slabs) on both fields."""
    result, z_lmp, z_lin, used, run = compared[(omega_hat, gamma_hat)]
    f = result.fit
    assert f["status"] == "ok"
    x0 = result.grains()["x0"]
    lin = fit_slabs(x0, z_lin, used, run.slab_width, f["fit_x_min"], f["fit_x_max"], omega_hat=omega_hat)
    lmp = fit_slabs(x0, z_lmp, used, run.slab_width, f["fit_x_min"], f["fit_x_max"], omega_hat=omega_hat)
    print(f"ω̂={omega_hat} γ̂={gamma_hat}: k̂ {lmp.k_hat:.6g} vs {lin.k_hat:.6g}, α̂ {lmp.alpha_hat:.6g} vs "
          f"{lin.alpha_hat:.6g} ({lin.n_slabs} slabs)")
    assert lmp.k_hat == pytest.approx(lin.k_hat, rel=5e-3)
    assert lmp.alpha_hat == pytest.approx(lin.alpha_hat, rel=5e-3)
    # and the pipeline's own fit of the LAMMPS run is that same fit (normalisation aside)
    assert f["k_hat"] == pytest.approx(lmp.k_hat, rel=1e-9)


def test_linear_engine_through_the_pipeline_has_the_lammps_columns(tmp_path):
    """engine: linear for waves through Snakemake: same summary.csv columns, no LAMMPS run, every
    point fitted over the steady field with its uncertainty and a reliability flag."""
    import subprocess

    import pandas as pd

    from analysis.results import WAVES_COLUMNS
    from tests.conftest import PROJECT, SNAKEMAKE

    config = tmp_path / "lin.yaml"
    config.write_text((PROJECT / "config" / "waves_demo.yaml").read_text().replace("engine: lammps", "engine: linear")
                      .replace("pressure: [0.1, 0.01]", "pressure: [0.1]"))
    proc = subprocess.run(SNAKEMAKE + ["--cores", "2", "--snakefile", str(PROJECT / "Snakefile"), "--directory",
                                       str(tmp_path), "--configfile", str(config)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = pd.read_csv(tmp_path / "results/waves_demo/summary.csv")
    assert list(summary.columns) == WAVES_COLUMNS
    assert (summary["engine"] == "linear").all() and summary["reliable"].all()
    assert (summary["k_hat_err"] > 0).all() and (summary["alpha_hat_err"] > 0).all()
    assert not list((tmp_path / "results/waves_demo/waves").glob("*/log.lammps"))
