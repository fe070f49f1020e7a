"""The two engines validate each other (docs/linear_response.md): on the same 2D packing, a continuously
driven LAMMPS run (lammps_inputs/waves.lmp) and the time-discrete linear solve of that packing's
linearised equations (analysis.linear_response with the run's Δt̂, the deck's coefficients κ̂', γ̂'
and the deck's absorber) agree grain by grain and in the slab-fitted α̂ and k̂.

With the corrected dashpot (docs/timestep.md, the default) the run also matches the *continuous-time*
solve with the true κ = 1, γ̂, up to the pre-stress residual that the time-discrete solve predicts
(docs/timestep.md)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import PACKING_TEMPLATES, run_waves_point

from analysis.linear_response import LinearSystem, driven_response
from analysis.results import load_packing
from analysis.waves import fit_slabs
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.spec import PackingRun
from grainsound.waves.spec import WavesRun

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
    out = {}
    for omega_hat, gamma_hat in POINTS:
        run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=spec.pressure_target,
                       seed=spec.seed, omega_hat=omega_hat, gamma_hat=gamma_hat, amplitude=1e-5,
                       absorber_length=20.0, absorber_strength=1.0)
        result, z, eta = run_waves_point(run, folder, pk)
        plan = result.plan
        # what LAMMPS integrated: κ̂' scales the springs and (fixed overlaps) the preload forces
        deck = LinearSystem.from_packing(pk, kappa=plan["kappa_deck"])
        solve = driven_response(deck, omega_hat, plan["gamma_deck"], dt_hat=plan["dt_hat"], eta=eta)
        exact = driven_response(LinearSystem.from_packing(pk), omega_hat, gamma_hat, eta=eta)
        uncorrected = driven_response(LinearSystem.from_packing(pk), omega_hat, gamma_hat, dt_hat=plan["dt_hat"],
                                      eta=eta)
        out[(omega_hat, gamma_hat)] = (result, z, solve.x_amplitude, result.grains()["used"], run,
                                       exact.x_amplitude, uncorrected.x_amplitude)
    return out


@pytest.mark.parametrize("omega_hat,gamma_hat", POINTS)
def test_grain_by_grain_within_one_percent(compared, omega_hat, gamma_hat):
    """Relative L2 of the complex x-amplitude field over the LAMMPS fit window.  The linear solve
    is exact for the fixed network and the run's Δt̂; what remains is the LAMMPS run's own
    departure from a steady linear response: the ramp's transient left in the lock-in (the
    extraction admits 1e-3 unsteadiness per slab) and the O(A/δ) geometric nonlinearity of the
    contacts (A/δ̄ ≈ 1e-3 here).  The bound is 1 %; the measured value is printed."""
    result, z_lmp, z_lin, used, *_ = compared[(omega_hat, gamma_hat)]
    assert used.sum() > 50
    err = np.linalg.norm(z_lmp[used] - z_lin[used]) / np.linalg.norm(z_lin[used])
    print(f"ω̂={omega_hat} γ̂={gamma_hat}: relative L2 {err:.3e} over {used.sum()} grains")
    assert err < 0.01


@pytest.mark.parametrize("omega_hat,gamma_hat", POINTS)
def test_slab_fits_agree_within_half_a_percent(compared, omega_hat, gamma_hat):
    """The same extraction (analysis.waves.fit_slabs, same window and slabs) on both fields."""
    result, z_lmp, z_lin, used, run, *_ = compared[(omega_hat, gamma_hat)]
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


@pytest.mark.parametrize("omega_hat,gamma_hat", POINTS)
def test_corrected_run_matches_the_continuous_solve(compared, omega_hat, gamma_hat):
    """(the corrected dashpot, docs/timestep.md, on a packing) The corrected LAMMPS run against the CONTINUOUS-time solve
    with the true coefficients, slab-fitted on the run's window.  The time-discrete solve with the
    deck's κ̂', γ̂' predicts the residual: the pre-stress term −γ̂' Re ŝ · G (G ∝ f/r is scaled with
    κ̂', the correction needs it unscaled) plus the absorber's half-step viscous force (uncorrected;
    it only touches the reflection).  Checks: (1) the run is closer to the continuous solve than
    the uncorrected scheme at the same Δt̂ would be, by ≥ 5× in k̂ and α̂ (measured in the output);
    (2) its distance from the continuous solve is the predicted residual to within the run's own
    departure from the time-discrete solve (the 5e-3 slab tolerance above, measured ~1e-4);
    (3) the planner's estimate of the residual (grainsound.waves.plan.prestress_residual, the plan's
    integrator_error) bounds the predicted residual."""
    result, z_lmp, z_disc, used, run, z_exact, z_raw = compared[(omega_hat, gamma_hat)]
    f, plan = result.fit, result.plan
    assert plan["dashpot_correction"]
    x0 = result.grains()["x0"]
    fits = {name: fit_slabs(x0, z, used, run.slab_width, f["fit_x_min"], f["fit_x_max"], omega_hat=omega_hat)
            for name, z in (("lammps", z_lmp), ("discrete", z_disc), ("exact", z_exact), ("raw", z_raw))}
    ex = fits["exact"]

    def rel(name):
        return (fits[name].k_hat / ex.k_hat - 1.0, fits[name].alpha_hat / ex.alpha_hat - 1.0)

    (k_l, a_l), (k_d, a_d), (k_r, a_r) = rel("lammps"), rel("discrete"), rel("raw")
    print(f"ω̂={omega_hat} γ̂={gamma_hat} Δt̂={plan['dt_hat']:.4g} κ̂'={plan['kappa_deck']:.6f}: vs continuous, "
          f"LAMMPS k̂ {k_l:.2e} α̂ {a_l:.2e}; predicted (time-discrete, deck) k̂ {k_d:.2e} α̂ {a_d:.2e}; "
          f"uncorrected scheme k̂ {k_r:.2e} α̂ {a_r:.2e}; planner bound {plan['integrator_error']:.2e}")
    assert max(abs(k_d), abs(a_d)) <= plan["integrator_error"]
    assert abs(k_l - k_d) <= 5e-3 and abs(a_l - a_d) <= 5e-3
    assert max(abs(k_d), abs(a_d)) * 5 <= max(abs(k_r), abs(a_r))
    assert abs(k_l) <= 1e-3 + abs(k_d) and abs(a_l) <= 5e-3 + abs(a_d)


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
