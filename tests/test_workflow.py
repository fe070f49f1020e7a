"""End to end: a tiny sweep through Snakemake, rerun semantics, provenance, hand re-run of a deck."""

from __future__ import annotations

import filecmp
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import SNAKEMAKE, TINY

from analysis.results import load_run
from grainsound.common.lammps_shim import lmp_executable

pytestmark = pytest.mark.lammps

PROJECT = Path(__file__).resolve().parent.parent
REQUIRED_COLUMNS = ["dimension", "mode", "omega_hat", "gamma_hat", "pressure", "seed", "k_hat", "alpha_hat",
                    "c_hat", "k_hat_theory", "alpha_hat_theory", "n_fit"]


def snakemake(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(SNAKEMAKE + ["--cores", "2", "--configfile", "tiny.yaml", *args], cwd=workdir,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("wf")
    for part in ("Snakefile", "workflow", "scripts", "lammps_inputs", "config", "data"):
        src = PROJECT / part
        (shutil.copytree if src.is_dir() else shutil.copy)(src, work / part)
    (work / "tiny.yaml").write_text(TINY)
    proc = snakemake(work)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return work


def test_sweep_produces_summary_and_figures(workdir):
    out = workdir / "results" / "tiny"
    summary = pd.read_csv(out / "summary.csv")
    assert len(summary) == 2
    assert set(REQUIRED_COLUMNS) <= set(summary.columns)
    assert (summary["fit_status"] == "ok").all()
    # The chain's theory column is the exact lattice value; the fit sits on it (see the validation test).
    assert ((summary["k_hat"] / summary["k_hat_theory"] - 1).abs() < 0.01).all()
    for fig in ("dispersion", "snapshot", "profile"):
        for ext in ("png", "pdf"):
            assert (out / "figures" / f"{fig}.{ext}").stat().st_size > 1000


def test_run_folder_keeps_deck_log_parameters_and_provenance(workdir):
    run = workdir / "results" / "tiny" / "runs" / "continuous_w1_g1"
    for name in ("in.chain.lmp", "log.lammps", "params.json", "run.json", "result.h5"):
        assert (run / name).exists(), name
    result = load_run(run / "result.h5")
    assert result.deck == (run / "in.chain.lmp").read_text()
    assert result.provenance["lammps_version"].startswith("LAMMPS (22 Jul 2025")
    assert len(result.provenance["git_commit"]) in (40, 7) or result.provenance["git_commit"] == "unknown"
    assert result.provenance["grainsound_version"]
    assert "v_progress" in (run / "log.lammps").read_text()  # progress lines in the log


def test_nothing_to_do_then_template_edit_reruns_exactly_its_runs(workdir):
    dry = snakemake(workdir, "-n")
    assert "Nothing to be done" in dry.stdout + dry.stderr
    template = workdir / "lammps_inputs" / "chain.lmp"
    template.write_text(template.read_text() + "# edited\n")
    dry = snakemake(workdir, "-n")
    text = dry.stdout + dry.stderr
    assert dry.returncode == 0, text
    for rule in ("render_chain_deck", "run_chain", "extract_chain"):
        # one job per run rendered from the template, i.e. both runs
        assert any(line.split()[:2] == [rule, "2"] for line in text.splitlines()), text


def test_rendered_deck_reruns_by_hand_to_the_same_signal(workdir, tmp_path):
    run = workdir / "results" / "tiny" / "runs" / "continuous_w1_g10"
    shutil.copy(run / "in.chain.lmp", tmp_path / "in.chain.lmp")
    proc = subprocess.run([lmp_executable(), "-in", "in.chain.lmp", "-screen", "none", "-log", "log.lammps"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:]
    assert filecmp.cmp(tmp_path / "signal.dump", run / "signal.dump", shallow=False)


def test_trajectory_opens_in_mdanalysis(workdir):
    import MDAnalysis as mda

    run = workdir / "results" / "tiny" / "runs" / "continuous_w1_g1"
    universe = mda.Universe(str(run / "signal.dump"), format="LAMMPSDUMP", topology_format="LAMMPSDUMP")
    assert universe.atoms.n_atoms == 120
    assert universe.trajectory.n_frames > 10


def test_bad_config_fails_before_any_job(workdir):
    bad = workdir / "bad.yaml"
    bad.write_text("name: tiny\nsweep:\n  gamma_hat: [-1]\n")
    proc = subprocess.run(SNAKEMAKE + ["--cores", "1", "--configfile", "bad.yaml", "-n"], cwd=workdir,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0
    assert "sweep.gamma_hat[0] = -1" in proc.stdout + proc.stderr
    bad.write_text("name: tiny\nsweep:\n  gamma_hat: [.nan]\n")  # NaN passes JSON-schema ranges
    proc = subprocess.run(SNAKEMAKE + ["--cores", "1", "--configfile", "bad.yaml", "-n"], cwd=workdir,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    assert "sweep.gamma_hat[0] = nan" in text and "finite" in text and "Traceback" not in text, text[-2000:]


def test_fit_system_writes_fit_json_and_figure(workdir):
    import json

    proc = subprocess.run(SNAKEMAKE + ["--cores", "1", "--configfile", "config/fit_demo.yaml"], cwd=workdir,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    fit = json.loads((workdir / "results" / "fit_demo" / "fit.json").read_text())
    for key in ("f_star_hz", "f_star_hz_err", "c0_m_s", "c0_m_s_err", "chi2", "n_points"):
        assert key in fit
    assert fit["n_points"] > 0 and fit["f_star_hz_err"] > 0
    assert (workdir / "results" / "fit_demo" / "figures" / "fit.png").stat().st_size > 1000
    # the one figure with the data, the granular fit and the continuum models (analysis.model_comparison)
    assert (workdir / "results" / "fit_demo" / "figures" / "models_vs_data.png").stat().st_size > 1000


@pytest.mark.parametrize("configfile", [None, "config/packing_demo.yaml", "config/fit_demo.yaml",
                                        "config/waves_demo.yaml"])
def test_workflow_is_lint_clean(configfile):
    """`snakemake --lint` exits non-zero on any lint; CI runs it too (.ci/run)."""
    args = ["--lint"] + (["--configfile", configfile] if configfile else [])
    proc = subprocess.run(SNAKEMAKE + args, cwd=PROJECT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "Congratulations, your workflow is in a good condition!" in proc.stdout + proc.stderr
