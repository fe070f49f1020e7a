"""``packings_from``: a waves sweep reuses the packings another sweep built, with no rebuild (docs/waves.md).

One tiny packing is built by the real packing job in a first sweep's folder (where its rule puts it);
a second sweep names it (and runs the bonded network, so the pipeline's bonds path runs too).  Its dry run plans no ``build_packing`` job, its real LAMMPS run reads the
first sweep's files and records them in ``packing_h5`` (relative to its own results folder), and a
missing or mismatched packing is refused before planning, naming the key.
"""

from __future__ import annotations

import subprocess

import pandas as pd
import pytest

from tests.conftest import PACKING_TEMPLATES, PROJECT, SNAKEMAKE

from grainsound import waves
from grainsound.common.registry import runs_to_build
from grainsound.common.config import validate_config
from grainsound.packing.jobs import run_packing_job
from grainsound.common.specs import ConfigError
from tests.test_waves import TINY_WAVES

pytestmark = pytest.mark.lammps

#: The first sweep: test_waves's tiny pipeline sweep (240 discs), named builder, on the linear engine.
BUILDER = TINY_WAVES.replace("name: tinywaves", "name: builder").replace("system: waves", "system: waves\nengine: linear")
#: The second sweep: its own name, LAMMPS on the fixed (bonded) network, another ω̂, the first sweep's packing.
REUSER = (BUILDER.replace("name: builder", "name: reuser\npackings_from: builder")
          .replace("engine: linear", "engine: lammps").replace("omega_hat: [0.5]", "omega_hat: [1.0]")
          .replace("absorber_strength: 1.0", "absorber_strength: 1.0\n  network: bonds"))
PACKING = "d2_p0.01_s1"


def _snakemake(work, config_text, *extra, name="cfg.yaml", targets=()):
    (work / name).write_text(config_text)
    return subprocess.run(SNAKEMAKE + [*targets, "--cores", "2", "--snakefile", str(PROJECT / "Snakefile"), "--directory",
                                       str(work), "--configfile", str(work / name), *extra],
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The builder sweep's packing, built by the real packing job where that sweep's rule puts it."""
    work = tmp_path_factory.mktemp("reuse")
    (spec,) = runs_to_build("packing", validate_config(_config(BUILDER)))
    folder = work / "results" / "builder" / "packings" / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    return work


def _config(text: str) -> dict:
    import yaml

    return yaml.safe_load(text)


def test_dry_run_plans_no_packing_build(built):
    proc = _snakemake(built, REUSER, "-n")
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout + proc.stderr
    assert "build_packing" not in out
    assert "run_waves" in out and "render_waves_deck" in out
    assert not (built / "results" / "reuser" / "packings").exists()


def test_real_reuse_records_the_other_sweeps_packing(built):
    before = (built / "results/builder/packings" / PACKING / "packing.h5").stat().st_mtime_ns
    proc = _snakemake(built, REUSER, targets=["results/reuser/summary.csv"])  # the figures are not this test's
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = pd.read_csv(built / "results/reuser/summary.csv")
    assert len(summary) == 1
    row = summary.iloc[0]
    assert row["engine"] == "lammps" and row["packing_h5"] == f"../builder/packings/{PACKING}/packing.h5"
    assert (built / "results" / "reuser" / row["packing_h5"]).resolve() == \
        (built / "results/builder/packings" / PACKING / "packing.h5").resolve()
    assert row["valid"] and row["k_hat"] > 0
    # the bonded network through the pipeline: its run job bonded the reused packing
    assert row["network"] == "bonds" and row["contacts_closed_backbone"] == 0
    assert row["energy_ok"] and abs(row["energy_residual"]) < 1e-3
    assert not (built / "results" / "reuser" / "packings").exists()
    # the reused file was read, not rebuilt
    assert (built / "results/builder/packings" / PACKING / "packing.h5").stat().st_mtime_ns == before


@pytest.mark.parametrize("edit,words", [
    (("n_grains: 240", "n_grains: 260"), ["packings_from = 'builder'", "n_grains = 240 there, 260 here"]),
    (("width_factor: 4", "width_factor: 4\n  pressure_tolerance: 1.0e-3"), ["pressure_tolerance"]),
    (("pressure: [0.01]", "pressure: [0.01, 0.1]"), ["packings_from = 'builder'", "d2_p0.1_s1", "missing"]),
    (("packings_from: builder", "packings_from: nosuchsweep"), ["packings_from = 'nosuchsweep'", "missing"]),
    (("packings_from: builder", "packings_from: reuser"), ["names this sweep itself"]),
])
def test_missing_or_mismatched_packing_is_refused(built, monkeypatch, edit, words):
    """Refused by config validation (before any job is planned), naming the key and the differing value."""
    monkeypatch.chdir(built)
    with pytest.raises(ConfigError) as exc:
        validate_config(_config(REUSER.replace(*edit)))
    for word in words:
        assert word in str(exc.value), (word, str(exc.value))


def test_snakemake_refuses_a_mismatch_before_planning(built):
    proc = _snakemake(built, REUSER.replace("n_grains: 240", "n_grains: 260"), "-n", name="bad.yaml")
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "n_grains = 240 there, 260 here" in out and "Traceback" not in out
    assert "build_packing" not in out and "run_waves" not in out


def test_packings_from_is_ignored_unless_set(built, monkeypatch):
    monkeypatch.chdir(built)
    config = validate_config(_config(BUILDER))
    assert config["packings_from"] is None
    assert [p.run_id for p in runs_to_build("packing", config)] == [PACKING]
    reuse = validate_config(_config(REUSER))
    assert runs_to_build("packing", reuse) == [] and waves.packing_sweep(reuse) == "builder"
    assert waves.result_files(reuse) == [f"results/reuser/waves/{PACKING}_w1_g1_bonds/result.h5"]
