"""MPI (docs/cluster.md): a packing built on 2 ranks meets the same checks as on 1 rank, a wave run on
1 and 2 ranks gives the same α̂ and k̂, and the rank count follows the system size unless the config
sets it.  The chain's 1-vs-2-rank agreement is in test_execution.py.

The ranks are started as every LAMMPS run is (``lammps_shim.mpi_argv``: the wheel's mpiexec here);
timings are not tested (docs/performance.md, scripts/benchmarks/scaling.py).
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from analysis.results import load_packing, load_waves_run
from grainsound.common.config import ConfigError, validate_config
from grainsound.common.execution import GRAINS_PER_RANK, auto_ranks, mpi_ranks
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import STATIC_KE_PER_GRAIN
from grainsound.packing.spec import PackingRun
from grainsound.waves.spec import WavesRun
from grainsound.waves.jobs import run_point
from tests.conftest import PACKING_TEMPLATES, PROJECT, SNAKEMAKE, TEMPLATES

#: Small enough for seconds, large enough that 2 ranks each own a slab several contact lengths wide.
N_GRAINS = {2: 200, 3: 200}


def _build(folder: Path, dim: int, ranks: int, n_grains: int, pressure: float = 1e-2, width: float | None = None):
    run = PackingRun(name="mpi", dimension=dim, n_grains=n_grains, pressure_target=pressure, seed=1,
                     width_factor=width or (10.0 if dim == 2 else 4.0))
    folder.mkdir(parents=True, exist_ok=True)
    lines: list[str] = []
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lines.append, mpi_ranks=ranks)
    return load_packing(folder / "packing.h5"), folder, lines


def _contact_pairs(packing) -> set:
    return {tuple(sorted(map(int, pair))) for pair in packing.contacts["pairs"]}


@pytest.mark.lammps
@pytest.mark.parametrize("dim", [2, 3])
def test_a_packing_on_two_ranks_passes_the_same_checks(tmp_path, dim):
    """A packing built on 2 ranks (atoms gathered by id) meets every check the 1-rank one does:
    - the LAMMPS log says "on 2 procs" and the outcome records 2 ranks;
    - pressure: every σ_ii and the virial P̂ within 1 % of the target (the job's own check is 0.2 %),
      also after the free run without barostat;
    - static: KE per grain below the thesis's 1e-20 κd²; force balance below 1e-6 of the mean
      contact force (FORCE_BALANCE_LIMIT);
    - the same contact network and rattlers as on 1 rank.  Two ranks only reorder force sums, a
      round-off change; FIRE converges both to the same minimum, so a contact could differ only
      if an overlap sat within round-off of zero.  Measured (N = 200, P̂ = 1e-2): z 4.4800 (2D) and
      7.2200 (3D) on both; P̂ 0.01001832177 vs 0.01001832361 (2D), 0.01000307685 on both (3D);
      KE per grain 6.4e-25 (2D), 5.6e-24 / 4.7e-24 (3D); positions within 4e-4 d (2D, the rattlers,
      which no force holds) and 5e-8 d (3D).
    """
    n = N_GRAINS[dim]
    one, _, _ = _build(tmp_path / "r1", dim, 1, n)
    two, folder, lines = _build(tmp_path / "r2", dim, 2, n)
    assert " on 2 procs for " in (folder / "log.lammps").read_text()
    assert two.protocol["mpi_ranks"] == 2 and one.protocol["mpi_ranks"] == 1
    assert any("cycle" in line for line in lines)  # rank 0's progress reaches the job's log
    for pk in (one, two):
        assert np.abs(np.diag(pk.stress) / 1e-2 - 1).max() < 0.01
        assert abs(pk.stats["pressure"] / 1e-2 - 1) < 0.01
        assert abs(pk.check["pressure_after_check"] / 1e-2 - 1) < 0.01
        assert pk.check["ke_mean_per_grain_max"] < STATIC_KE_PER_GRAIN
        assert pk.stats["max_force_residual"] < 1e-6
        assert len(pk.grains["positions"]) == n
    assert _contact_pairs(two) == _contact_pairs(one)
    assert two.stats["z"] == one.stats["z"]
    np.testing.assert_array_equal(two.grains["rattler"], one.grains["rattler"])
    np.testing.assert_array_equal(two.grains["walls"], one.grains["walls"])
    # the same grains, in id order (gathered, not rank-local): species and masses match exactly
    np.testing.assert_array_equal(two.grains["diameters"], one.grains["diameters"])
    print(f"\nD={dim} N={n}: P̂ {one.stats['pressure']:.10g} / {two.stats['pressure']:.10g}, "
          f"z {one.stats['z']:.4f} / {two.stats['z']:.4f}, KE {one.check['ke_mean_per_grain_max']:.2e} / "
          f"{two.check['ke_mean_per_grain_max']:.2e}, max |Δx| "
          f"{np.abs(one.grains['positions'] - two.grains['positions']).max():.2e} d")


@pytest.mark.lammps
def test_a_failure_on_two_ranks_is_reported_once_with_its_reason(tmp_path):
    """A protocol failure on 2 ranks raises the same PackingFailed as on 1 rank (rank 0 reports it)."""
    from grainsound.packing.protocol import PackingFailed

    run = PackingRun(name="t", dimension=2, n_grains=N_GRAINS[2], pressure_target=1e-4, seed=1, max_cycles=2)
    with pytest.raises(PackingFailed, match=r"pressure not within 0.002 of P̂ = 0.0001 after 2 cycles"):
        run_packing_job(run.as_dict(), tmp_path / "packing.h5", tmp_path / "packing.data", tmp_path / "log.lammps",
                        PACKING_TEMPLATES, progress=lambda m: None, mpi_ranks=2)
    assert not (tmp_path / "packing.h5").exists() and not (tmp_path / "packing.data").exists()


@pytest.mark.lammps
def test_a_wave_run_on_one_and_two_ranks_gives_the_same_fit(tmp_path):
    """The same wave run (a tiny waves_demo: 200 discs, W = 4, P̂ = 0.1, ω̂ = γ̂ = 1) on one packing,
    on 1 and 2 ranks: the extracted k̂ and α̂ agree within 1e-6 relative (the target, docs/performance.md).

    Two ranks only reorder the force sums: a round-off change (~1e-16) in a linear, damped system
    that the lock-in fit carries through unamplified, so 1e-6 is far above what they can differ
    by and far below the fits' own uncertainties (k̂_err, α̂_err ≈ 3e-2 here).  Measured: k̂ 0.8238385382 vs
    0.8238385399 (2.1e-9), α̂ 0.4629796153 vs 0.4629796138 (3.3e-9)."""
    packing, folder, _ = _build(tmp_path / "packing", 2, 1, 200, pressure=0.1, width=4.0)
    run = WavesRun(name="mpi", packing_id="d2_p0.1_s1", dimension=2, pressure=0.1, seed=1, omega_hat=1.0,
                   gamma_hat=1.0, amplitude=1e-6, tolerance=1e-2, ramp_periods=2, lockin_periods=4,
                   absorber_length=8.0, absorber_strength=1.0)
    fits = {}
    for ranks in (1, 2):
        out = run_point(run, tmp_path / f"waves_r{ranks}", TEMPLATES / "waves.lmp", folder / "packing.h5",
                        folder / "packing.data", mpi_ranks=ranks)
        log = (out.parent / "log.lammps").read_text()
        assert f" on {ranks} procs for " in log
        result = load_waves_run(out)
        assert result.health["valid"]
        fits[ranks] = result.fit
    for key in ("k_hat", "alpha_hat"):
        assert abs(fits[2][key] / fits[1][key] - 1) < 1e-6, (key, fits[1][key], fits[2][key])
    print(f"\nk̂ {fits[1]['k_hat']!r} / {fits[2]['k_hat']!r}, α̂ {fits[1]['alpha_hat']!r} / {fits[2]['alpha_hat']!r} "
          f"(±{fits[1]['k_hat_err']:.1e}, ±{fits[1]['alpha_hat_err']:.1e})")


# ---- the rank count: `auto` (the default) from the grain count, an explicit integer wins


def test_auto_rank_count_follows_the_grain_count():
    """One rank per GRAINS_PER_RANK grains, at least 1, at most max_mpi_ranks; an integer is used as is."""
    assert GRAINS_PER_RANK == 4000
    assert [auto_ranks(n, 8) for n in (1, 400, 3000, 7999, 8000, 10_000, 40_000, 10**6)] == [1, 1, 1, 1, 2, 2, 8, 8]
    assert auto_ranks(10**6, 3) == 3 and auto_ranks(10_000, 1) == 1
    assert mpi_ranks({"mpi_ranks": "auto", "max_mpi_ranks": 8}, 10_000) == 2
    assert mpi_ranks({"mpi_ranks": 3, "max_mpi_ranks": 1}, 100) == 3  # explicit: not capped, not sized


def test_rank_settings_are_validated_naming_the_key():
    base = {"name": "r", "system": "chain", "n_grains": 200, "sweep": {"omega_hat": [1.0], "gamma_hat": [1.0]}}
    assert validate_config(base)["resources"]["mpi_ranks"] == "auto"  # the default
    assert validate_config({**base, "resources": {"mpi_ranks": 4}})["resources"]["mpi_ranks"] == 4
    for bad in ("many", 0, 1025, 2.5, True):
        with pytest.raises(ConfigError, match=r"resources\.mpi_ranks"):
            validate_config({**base, "resources": {"mpi_ranks": bad}})
    with pytest.raises(ConfigError, match=r"resources\.max_mpi_ranks"):
        validate_config({**base, "resources": {"max_mpi_ranks": 0}})


BIG_WAVES = """
name: bigwaves
system: waves
dimension: 2
n_grains: 10000
sweep: {pressure: [0.01], seed: [1], omega_hat: [0.5], gamma_hat: [1.0]}
"""


def _dry_threads(tmp_path: Path, extra: str = "", cores: int = 8) -> dict[str, str]:
    """The dry run's job blocks for build_packing and run_waves: {rule: block}."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "big.yaml").write_text(BIG_WAVES + extra)
    proc = subprocess.run(SNAKEMAKE + ["-n", "--cores", str(cores), "--snakefile", str(PROJECT / "Snakefile"),
                                       "--directory", str(tmp_path), "--configfile", str(tmp_path / "big.yaml")],
                          cwd=PROJECT, capture_output=True, text=True, timeout=300)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text[-3000:]
    blocks = {}
    # a job's block ends at a blank line or a [timestamp] (indented inside a group job's listing)
    for block in re.split(r"\n\n|\n(?=\s*\[)", text):
        match = re.search(r"^\s*(?:local)?rule (build_packing|run_waves):", block, re.M)
        if match:
            blocks[match.group(1)] = block
    assert set(blocks) == {"build_packing", "run_waves"}, text[-3000:]
    return blocks


def test_dry_run_shows_the_rank_count_chosen_from_the_system_size(tmp_path):
    """A 10,000-grain waves sweep: `auto` gives its packing build and its wave run 2 ranks (threads 2,
    2 SLURM tasks started by srun); max_mpi_ranks: 1 caps that, an explicit mpi_ranks: 3 wins."""
    for rule, block in _dry_threads(tmp_path / "auto").items():
        assert "threads: 2" in block and "mpi_ranks=2" in block and "tasks=2" in block and "mpi=srun" in block, block
    for rule, block in _dry_threads(tmp_path / "capped", "resources: {max_mpi_ranks: 1}\n").items():
        assert "threads:" not in block and "mpi_ranks=1" in block and "mpi=" not in block, block  # 1 is not shown
    for rule, block in _dry_threads(tmp_path / "explicit", "resources: {mpi_ranks: 3, max_mpi_ranks: 1}\n").items():
        assert "threads: 3" in block and "mpi_ranks=3" in block, block


# ---- batching: a run's jobs are one group, and the slurm profile puts k runs in one SLURM job

EIGHT_RUNS = """
name: eight
n_grains: 120
sweep:
  omega_hat: [0.5, 1.0]
  gamma_hat: [1.0, 2.0, 5.0, 10.0]
"""


@pytest.mark.parametrize("k, jobs", [(3, 3), (20, 1)])
def test_slurm_dry_run_batches_n_runs_into_ceil_n_over_k_jobs(tmp_path, k, jobs):
    """8 chain runs under the slurm profile with group-components chain_run=k: ⌈8/k⌉ group jobs, each
    holding whole runs (render, run, extract); aggregate and figures stay their own jobs."""
    (tmp_path / "eight.yaml").write_text(EIGHT_RUNS)
    proc = subprocess.run(SNAKEMAKE + ["-n", "--profile", str(PROJECT / "workflow/profiles/slurm"),
                                       "--slurm-no-account", "--snakefile", str(PROJECT / "Snakefile"),
                                       "--directory", str(tmp_path), "--configfile", str(tmp_path / "eight.yaml"),
                                       "--group-components", f"chain_run={k}"],
                          cwd=PROJECT, capture_output=True, text=True, timeout=300)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text[-3000:]
    groups = re.split(r"Group job chain_run \(jobs in lexicogr\. order\):", text)[1:]
    assert len(groups) == jobs, text[-3000:]
    runs_per_group = []
    for group in groups:
        rules = re.findall(r"^\s+rule (render_chain_deck|run_chain|extract_chain):", group, re.M)
        runs = set(re.findall(r"^\s+wildcards: name=eight, run_id=(\S+)", group, re.M))
        assert sorted(set(rules)) == ["extract_chain", "render_chain_deck", "run_chain"]
        assert len(rules) == 3 * len(runs)  # whole runs only
        runs_per_group.append(len(runs))
    assert sum(runs_per_group) == 8 and max(runs_per_group) <= k, runs_per_group
    # the light rules outside the groups are single jobs
    assert re.search(r"^rule aggregate:", text, re.M) and re.search(r"^rule chain_figures:", text, re.M)
