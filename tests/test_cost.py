"""The cost model (docs/performance.md, 'Cost model'): ``snakemake estimate`` needs no LAMMPS and follows the plans;
a tiny sweep's estimate is within 30 % of what its Snakemake benchmark files then measure."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from grainsound.chain.plan import expand, plan_chain_run
from grainsound.common.config import load_schema, validate_config
from grainsound.common.cost import RATES_FILE, estimate, fit_linear, load_rates, measured
from tests.conftest import PROJECT, SNAKEMAKE, TINY


def _config(text: str) -> dict:
    base = yaml.safe_load((PROJECT / "config" / "config.yaml").read_text())
    base.update(yaml.safe_load(text))
    return validate_config(base, load_schema(PROJECT / "workflow/schemas/config.schema.yaml"))


def _snakemake(work: Path, *args: str) -> subprocess.CompletedProcess:
    # targets first: --configfile takes several values
    return subprocess.run(SNAKEMAKE + [*args, "--cores", "2", "--snakefile", str(PROJECT / "Snakefile"), "--directory",
                                       str(work), "--configfile", "tiny.yaml"], cwd=work, capture_output=True,
                          text=True, timeout=900, env={**os.environ, "PYTHONPATH": str(PROJECT)})


def test_the_calibration_file_has_its_provenance():
    rates = load_rates(PROJECT / RATES_FILE)
    assert "calibrate_cost.py" in rates["provenance"]["command"] and rates["provenance"]["commit"]
    for rule in ("run_chain", "extract_chain", "run_waves", "extract_waves", "build_packing", "solve_waves_linear"):
        assert rates["jobs"][rule]["rate"] > 0, rule
    assert rates["jobs"]["run_chain"]["rate"] > 1e6  # atom-steps per CPU second: LAMMPS, not a typo
    # the linear engine's rule is calibrated on its own (calibrate_cost.py --linear), with its provenance
    linear = rates["provenance"]["linear"]
    assert "calibrate_cost.py --linear" in linear["command"] and linear["commit"] and linear["load_average"]
    assert rates["jobs"]["solve_waves_linear"]["work"] == "grain-solves" and "waves_linear_run" in rates["disk"]


@pytest.mark.lammps
def test_linear_waves_estimate_prices_grain_solves(tmp_path):
    """engine: linear has one solve_waves_linear job per packing whose work is the packing's grains × its
    runs (a driven solve, a fit and a result file each, all linear in N): the estimate no longer raises."""
    from analysis import layout
    from analysis.results import load_packing
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.plan import packings_of
    from grainsound.waves.plan import linear_batches
    from tests.conftest import PACKING_TEMPLATES

    config = _config("name: lin\nsystem: waves\nengine: linear\ndimension: 2\nn_grains: 300\n"
                     "packing: {width_factor: 5}\nwaves: {absorber_length: 10.0, absorber_strength: 1.0}\n"
                     "sweep: {pressure: [0.01], seed: [2], omega_hat: [0.5, 1.0], gamma_hat: [0.3, 1.0, 3.0]}\n")
    (packing,) = packings_of(config)
    folder = tmp_path / layout.PACKING_RUN.path("", "lin", packing.run_id)
    run_packing_job(packing.as_dict(), folder / layout.PACKING_H5, folder / layout.PACKING_DATA, folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    rates = load_rates(PROJECT / RATES_FILE)
    jobs = [j for j in estimate(config, rates, results_root=tmp_path) if j.rule == "solve_waves_linear"]
    grains = len(load_packing(folder / layout.PACKING_H5).grains["diameters"])
    (batch,) = linear_batches(config)
    assert len(jobs) == 1 and len(batch.runs) == 6
    assert jobs[0].work == grains * 6
    r = rates["jobs"]["solve_waves_linear"]
    assert jobs[0].cpu_s == pytest.approx(r["overhead_s"] + grains * 6 / r["rate"])
    d = rates["disk"]["waves_linear_run"]
    assert jobs[0].disk_bytes == pytest.approx(d["bytes_per_run"] + 6 * d["bytes_per_result"]
                                               + grains * 6 * d["bytes_per_grain"])


def test_fit_linear_recovers_overhead_and_rate():
    work = np.array([1e6, 3e6, 1e7, 4e7])
    overhead, rate = fit_linear(list(work), list(0.8 + work / 5e6))
    assert overhead == pytest.approx(0.8, rel=1e-9) and rate == pytest.approx(5e6, rel=1e-9)
    assert fit_linear([5.0, 5.0], [1.0, 3.0]) == (2.0, None)  # no spread in the work: a constant


def test_estimate_follows_the_plans():
    config = _config(TINY)
    rates = load_rates(PROJECT / RATES_FILE)
    jobs = estimate(config, rates)
    runs = [j for j in jobs if j.rule == "run_chain"]
    assert len(runs) == len(expand(config))
    for run, job in zip(expand(config), runs):
        plan = plan_chain_run(run)
        assert job.work == plan.n_grains * plan.n_steps
        r = rates["jobs"]["run_chain"]
        assert job.cpu_s == pytest.approx(r["overhead_s"] + job.work / r["rate"])
        assert job.disk_bytes > 0


def test_snakemake_estimate_runs_without_lammps(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    proc = _snakemake(tmp_path, "estimate")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "core-h" in proc.stdout and "run_chain" in proc.stdout and "total" in proc.stdout
    out = json.loads((tmp_path / "results/tiny/estimate.json").read_text())
    assert out["total_cpu_s"] > 0 and out["total_disk_bytes"] > 0
    assert not list(tmp_path.rglob("log.lammps")) and not (tmp_path / "results/tiny/runs").exists()


@pytest.mark.slow
def test_tiny_sweep_estimate_is_within_30_percent_of_its_benchmarks(tmp_path):
    """The estimate, then the sweep; CPU seconds (benchmark cpu_time) summed over the jobs the estimate
    names, and the bytes of the results folder, within 30 % (the target)."""
    (tmp_path / "tiny.yaml").write_text(TINY)
    assert _snakemake(tmp_path, "estimate").returncode == 0
    proc = _snakemake(tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    est = json.loads((tmp_path / "results/tiny/estimate.json").read_text())
    got = measured(tmp_path / "results/tiny")
    rules = [r for r in est["rules"] if not r.startswith("(")]
    total_e = sum(est["rules"][r]["cpu_s"] for r in rules)
    total_m = sum(got[r]["cpu_s"] for r in rules)
    print(f"estimate {total_e:.1f} CPU s, measured {total_m:.1f}; disk {est['total_disk_bytes']:.3g} vs "
          f"{got['(disk)']['bytes']:.3g} B")
    assert abs(total_e / total_m - 1) <= 0.3
    assert abs(est["total_disk_bytes"] / got["(disk)"]["bytes"] - 1) <= 0.3
