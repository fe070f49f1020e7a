"""engine: linear for the chain — the frequency-domain solve through the pipeline's job, against the
exact lattice on the validation matrix, and through Snakemake with the same summary columns."""

from __future__ import annotations

import subprocess

import pandas as pd
import pytest

from analysis.results import SUMMARY_COLUMNS, load_run, summary_row
from grainsound.chain.plan import expand
from grainsound.chain.jobs import solve_linear_run
from grainsound.chain.validation import CONTINUOUS_MATRIX
from grainsound.common.config import ConfigError, validate_config
from tests.conftest import PROJECT, SNAKEMAKE, TINY


def _linear_config(points):
    omegas = sorted({w for w, _ in points})
    gammas = sorted({g for _, g in points})
    return validate_config({"name": "lin", "engine": "linear", "n_grains": 400,
                            "sweep": {"omega_hat": omegas, "gamma_hat": gammas}})


@pytest.fixture(scope="module")
def matrix_rows(tmp_path_factory):
    base = tmp_path_factory.mktemp("linear")
    config = _linear_config(CONTINUOUS_MATRIX)
    wanted = {(w, g) for w, g in CONTINUOUS_MATRIX}
    rows = {}
    for run in expand(config):
        if (run.omega_hat, run.gamma_hat) in wanted:
            path = base / f"{run.run_id}.h5"
            solve_linear_run(run.as_dict(), path)
            rows[(run.omega_hat, run.gamma_hat)] = summary_row(load_run(path))
    return rows


def test_matrix_is_covered(matrix_rows):
    assert len(matrix_rows) == len(CONTINUOUS_MATRIX) >= 12


@pytest.mark.parametrize("omega_hat,gamma_hat", CONTINUOUS_MATRIX)
def test_linear_engine_matches_the_exact_lattice(matrix_rows, omega_hat, gamma_hat):
    """The solve is exact to round-off (tests/test_linear_response.py: 4e-12 against the exact finite
    chain); what the pipeline adds is the absorbing layer behind the configured chain (200 continuum
    wavelengths), whose reflection is the only systematic error of the fitted slopes.  Measured on
    this matrix: |k̂ err| ≤ 1.3e-11 and |α̂ err| ≤ 1.5e-10 (with 20, 40, 100 wavelengths α̂ reached
    1e-7, 1.5e-8, 1.1e-9: the error is the layer's).  The target is 1e-9: that is the
    tolerance for both, 7x above the α̂ reached."""
    row = matrix_rows[(omega_hat, gamma_hat)]
    assert row["engine"] == "linear" and row["fit_status"] == "ok" and row["valid"]
    assert abs(row["k_rel_err"]) < 1e-9, row
    assert abs(row["alpha_rel_err"]) < 1e-9, row
    assert abs(row["energy_residual"]) < 1e-12  # wall power = dashpot + layer losses (round-off)
    assert row["n_fit"] >= 20


def test_linear_engine_refuses_a_pulse():
    with pytest.raises(ConfigError, match="drive.mode = 'pulse' with engine = 'linear'"):
        validate_config({"name": "t", "engine": "linear", "drive": {"mode": "pulse"}})


@pytest.mark.lammps
def test_linear_sweep_through_snakemake_has_the_summary_columns(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY + "engine: linear\n")
    proc = subprocess.run(SNAKEMAKE + ["--cores", "2", "--snakefile", str(PROJECT / "Snakefile"),
                                       "--directory", str(tmp_path), "--configfile", "tiny.yaml"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = pd.read_csv(tmp_path / "results/tiny/summary.csv")
    assert list(summary.columns) == SUMMARY_COLUMNS
    assert (summary["engine"] == "linear").all() and (summary["fit_status"] == "ok").all()
    assert (summary["k_rel_err"].abs() < 1e-9).all()
    for fig in ("dispersion", "snapshot", "profile"):
        assert (tmp_path / "results/tiny/figures" / f"{fig}.png").stat().st_size > 1000
    assert not list((tmp_path / "results/tiny/runs").glob("*/log.lammps"))  # no LAMMPS ran
