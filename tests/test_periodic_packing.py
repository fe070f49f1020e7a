"""Fully periodic packings (``packing.geometry: periodic``): square and cubic boxes without walls.

The config key and its errors, the recorded geometry and what every reader does with it (the
linear engine takes the packing's own periodicity, the waves system and the wall-driven modulus
refuse a packing without walls), and small real packings through the production job against the
same requirements as the channels (tests/test_packing.py): every diagonal stress on target, force
balance, the static check, and φ and Z against O'Hern et al., PRE 68, 011306 (2003), plus the
linear network's zero modes, which for a periodic box are exactly the D rigid translations.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import h5py
import numpy as np
import pytest

from analysis.elastic import packing_longitudinal_speed
from analysis.linear_response import LinearSystem, normal_modes
from analysis.packing import JAMMING_PHI, contact_network, net_forces, periodic_axes
from analysis.results import load_packing
from grainsound.common.config import ConfigError, validate_config
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.plan import check, check_config, expand, initial_configuration
from grainsound.packing.protocol import STATIC_KE_PER_GRAIN
from grainsound.packing.spec import PackingRun
from grainsound.waves.plan import check_config as check_waves_config
from grainsound.waves.plan import packing_bounds
from tests.conftest import PACKING_TEMPLATES

# ---------------------------------------------------------------------------------------
# The key, the spec and the initial box (no LAMMPS)
# ---------------------------------------------------------------------------------------


def test_geometry_key_defaults_to_channel_and_is_validated():
    base = {"name": "p", "system": "packing", "dimension": 2, "n_grains": 300}
    assert validate_config(base)["packing"]["geometry"] == "channel"
    runs = expand(validate_config({**base, "packing": {"geometry": "periodic"}}))
    assert runs and all(run.geometry == "periodic" and not run.has_walls for run in runs)
    with pytest.raises(ConfigError, match=r"packing\.geometry"):
        validate_config({**base, "packing": {"geometry": "slab"}})
    # a spec made outside the schema (a script, Snakemake params) meets the same check
    with pytest.raises(ConfigError, match=r"packing\.geometry = 'slab'.*Allowed: one of channel, periodic"):
        check(PackingRun(name="p", dimension=2, n_grains=300, pressure_target=1e-2, seed=1, geometry="slab"))
    # too few grains for a periodic box (40 spheres: a 3.9 d cube, under 3 large diameters): the
    # error names the key and the smallest N
    with pytest.raises(ConfigError, match=r"n_grains = 40 with packing\.geometry = 'periodic'.*n_grains >= \d+"):
        check_config(validate_config({**base, "dimension": 3, "n_grains": 40, "packing": {"geometry": "periodic"}}))


def test_the_shipped_periodic_config_expands_to_its_square_packings():
    """config/periodic_packings.yaml (merged over config.yaml, as Snakemake does): four 10⁵-disc
    square periodic packings at P̂ = 1e-3, 3e-3, 1e-2, 1e-1, the first decompressed from the second,
    passing every check before any LAMMPS time."""
    from grainsound.common.config import load_config

    root = Path(__file__).resolve().parent.parent
    config = load_config(root / "config" / "periodic_packings.yaml", base=root / "config" / "config.yaml")
    runs = expand(config)
    assert [run.pressure_target for run in runs] == [1e-3, 3e-3, 1e-2, 1e-1]
    assert [run.start_id for run in runs] == ["d2_p0.003_s1", None, None, None]
    assert all(run.geometry == "periodic" and run.n_grains == 100000 and run.dimension == 2 for run in runs)
    check_config(config)


def test_a_channel_spec_keeps_its_identity():
    """The default is left out of a channel's params, so packings made before the key keep theirs."""
    channel = PackingRun(name="p", dimension=2, n_grains=300, pressure_target=1e-2, seed=1)
    assert "geometry" not in channel.as_dict() and channel.has_walls
    periodic = PackingRun(name="p", dimension=2, n_grains=300, pressure_target=1e-2, seed=1, geometry="periodic")
    assert periodic.as_dict()["geometry"] == "periodic"
    assert periodic.periodic.tolist() == [True, True] and channel.periodic.tolist() == [False, True]
    assert periodic_axes("channel", 3).tolist() == [False, True, True]


@pytest.mark.parametrize("dim", [2, 3])
def test_periodic_initial_box_is_square_at_phi_init(dim):
    """A square (cubic) box holding the grains at φ_init (= φ_J + 0.03 by default) exactly."""
    from analysis.packing import grain_volume

    run = PackingRun(name="p", dimension=dim, n_grains=1000, pressure_target=1e-2, seed=1, geometry="periodic")
    state = initial_configuration(run)
    box = state["box"]
    np.testing.assert_allclose(box, box[0], rtol=1e-15)
    phi = grain_volume(state["diameters"], dim).sum() / np.prod(box)
    assert phi == pytest.approx(JAMMING_PHI[dim] + 0.03, rel=1e-12)
    assert np.all((state["positions"] >= 0) & (state["positions"] < box))


def test_waves_refuses_a_periodic_geometry_in_its_config():
    """Loading the config runs the system's check_config: the error comes before any LAMMPS time."""
    config = {"name": "w", "system": "waves", "dimension": 2, "n_grains": 400, "packing": {"geometry": "periodic"},
              "sweep": {"pressure": [1e-2], "seed": [1], "omega_hat": [0.5], "gamma_hat": [1.0]}}
    message = r"packing\.geometry = 'periodic'.*no walls.*Allowed: packing\.geometry = 'channel'"
    with pytest.raises(ConfigError, match=message):
        validate_config(config)
    check_waves_config(validate_config({**config, "packing": {"geometry": "channel"}}))  # the control passes


# ---------------------------------------------------------------------------------------
# LAMMPS: small periodic packings through the production job
# ---------------------------------------------------------------------------------------

#: 2D pressures: the ΔZ fit window 1e-3 … 1e-2 (P̂N² ≥ 160 ≫ 1, φ − φ_J < 0.1) and 1e-1 (the deep end).
PRESSURES_2D = [1e-1, 1e-2, 3e-3, 1e-3]
N_2D, N_3D = 400, 400


def _build(args):
    dim, n_grains, pressure, folder = args
    run = PackingRun(name="test", dimension=dim, n_grains=n_grains, pressure_target=pressure, seed=1,
                     geometry="periodic")
    folder = Path(folder)
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    return str(folder / "packing.h5")


@pytest.fixture(scope="module")
def periodic_packings(tmp_path_factory):
    """400 discs at P̂ = 1e-1 … 1e-3 and 400 spheres at P̂ = 1e-2, square/cubic periodic boxes (2 workers)."""
    base = tmp_path_factory.mktemp("periodic")
    jobs = [(2, N_2D, p, str(base / f"d2_p{p:g}")) for p in PRESSURES_2D] + [(3, N_3D, 1e-2, str(base / "d3"))]
    with ProcessPoolExecutor(max_workers=2) as pool:
        paths = list(pool.map(_build, jobs))
    return {(dim, p): load_packing(path) for (dim, _, p, _), path in zip(jobs, paths)}


CASES = [(2, p) for p in PRESSURES_2D] + [(3, 1e-2)]


@pytest.mark.lammps
@pytest.mark.parametrize("dim, pressure", CASES)
def test_periodic_packing_meets_the_requirements(periodic_packings, dim, pressure):
    """Pressure, force balance, static check and geometry of each periodic packing.

    - every diagonal stress component σ_aa of the contact-level virial (an independent sum over the
      stored contacts, equal to LAMMPS's virial to round-off, 1e-8) within the protocol's
      pressure_tolerance 2e-3 of P̂: the refiner stops only when all D components are, so a larger
      error on any axis (there is no wall axis any more) is a failure of the box control; the same
      after the free run with the box frozen;
    - force balance: the largest net force on a non-rattler, recomputed here from the stored
      contacts, below 1e-6 of the mean contact force (FIRE converges the largest force component to
      1e-10 P̂ ≈ 1e-10 of a contact force; 1e-6 is the job's limit, room for round-off);
    - static: the mean KE per grain stays below the thesis's 1e-20 κd² during the undamped free run,
      no single grain above 100× that;
    - no walls: every wall flag 0, the data file declares only the two bulk types, and the file
      records both (all) directions periodic;
    - a square (cubic) box: the per-axis lengths differ only by the strains that equalise the
      diagonal stress, |L_a/L_mean − 1| < 0.1 (the shear-stress fluctuation of N = 400 over the
      shear modulus: measured ≤ 0.006 in 2D and ≤ 0.035 in 3D).
    """
    pk = periodic_packings[(dim, pressure)]
    assert pk.geometry == "periodic" and pk.periodic.tolist() == [True] * dim
    diag = np.diag(pk.stress)
    tolerance = float(pk.parameters["pressure_tolerance"])
    assert np.abs(diag / pressure - 1).max() < tolerance, diag / pressure - 1
    assert abs(pk.stats["pressure_periodic"] / pk.stats["pressure"] - 1) < 1e-12  # every axis is periodic
    assert abs(pk.check["pressure_after_check"] / pressure - 1) < tolerance
    with h5py.File(pk.path, "r") as h5:
        np.testing.assert_allclose(diag, h5["stress"].attrs["lammps"][:dim], rtol=1e-8)
        assert h5["box"].attrs["periodic"] == " ".join("xyz"[:dim])
    assert pk.check["ke_mean_per_grain_max"] < STATIC_KE_PER_GRAIN
    assert pk.check["ke_max_per_grain"] < 100 * STATIC_KE_PER_GRAIN

    g = pk.grains
    network = contact_network(g["positions"] - pk.box_lo, g["diameters"], pk.box_lengths)
    residual = np.linalg.norm(net_forces(len(g["diameters"]), network), axis=1)
    assert residual[~g["rattler"]].max() / network.force.mean() < 1e-6
    assert network.n_contacts == len(pk.contacts["pairs"])

    assert not np.any(g["walls"]) and set(np.unique(g["types"])) <= {1, 2}
    data = (pk.path.parent / "packing.data").read_text()
    assert "\n2 atom types\n" in data
    lengths = pk.box_lengths
    assert np.abs(lengths / lengths.mean() - 1).max() < 0.1, lengths


#: φ and Z_nr of the channel packings at N = 1024 (4 seeds each, scripts/studies/packing_statistics.py),
#: shipped with the docs: the same model and protocol in a channel box.
CHANNEL_STATISTICS = Path(__file__).resolve().parent.parent / "docs" / "figures" / "packing_statistics.csv"


@pytest.mark.lammps
def test_periodic_packings_follow_the_jamming_literature(periodic_packings):
    """Against O'Hern et al. 2003 (the same model), as tests/test_packing.py does for the channels:

    - φ(P̂ = 1e-3) − φ_J in (0, 0.015): above jamming, and within ~2 finite-size widths
      (w ≈ 0.16 N^-0.55 ≈ 0.006 at N = 400) plus the compression at 1e-3 (Δφ ≈ 0.004 at N = 1024,
      docs/packings.md);
    - Z_nr at P̂ = 1e-3 at least the isostatic count of a periodic packing, 2D − (2D−2)/N' for N'
      non-rattlers (D(N'−1) + 1 contacts), and below 2D + 0.5 (ΔZ ≈ 0.15 at N = 1024; 0.5 is the
      room for one 400-disc seed);
    - ΔZ = Z_nr − 2D ∝ P̂^β with β = 1/2 over 1e-3 … 1e-2 (P̂N² ≥ 160 ≫ 1, Goodrich et al. 2012;
      φ − φ_J < 0.1): one seed, β within 0.5 ± 0.12 (the channels' test, and their seed-averaged
      0.53–0.57 at N = 1024–4096);
    - φ increases with P̂.
    """
    dim = 2
    low = periodic_packings[(dim, 1e-3)].stats
    assert 0 < low["phi"] - JAMMING_PHI[dim] < 0.015, low["phi"]
    n_backbone = N_2D * (1 - low["rattler_fraction"])
    z_min = 2 * dim - (2 * dim - 2) / n_backbone
    assert z_min - 1e-9 <= low["z_no_rattlers"] < 2 * dim + 0.5, low["z_no_rattlers"]
    fit_p = [1e-3, 3e-3, 1e-2]
    dz = [periodic_packings[(dim, p)].stats["z_no_rattlers"] - 2 * dim for p in fit_p]
    slope = np.polyfit(np.log(fit_p), np.log(dz), 1)[0]
    assert abs(slope - 0.5) < 0.12, slope
    phis = [periodic_packings[(dim, p)].stats["phi"] for p in PRESSURES_2D]
    assert np.all(np.diff(phis) < 0), phis


@pytest.mark.lammps
@pytest.mark.parametrize("dim, pressure", CASES)
def test_periodic_packing_statistics_match_the_channels(periodic_packings, dim, pressure):
    """The box shape must not change the bulk: φ and Z_nr of a periodic packing within 3 standard
    deviations of one 400-grain seed of the channel packings' seed mean at N = 1024 (the shipped
    statistics).  Their seed spread at N = 1024 is ≤ 0.0005 (2D) and 0.0014 (3D) in φ, ≤ 0.010 and
    0.031 in Z_nr; one seed of N = 400 scatters √(1024/400) = 1.6× more, so 3σ is 0.0025 / 0.007 in φ
    and 0.05 / 0.15 in Z_nr.  The finite-size shift of φ between N = 400 and 1024 (~0.001,
    O'Hern et al.'s φ_J(N)) fits inside."""
    import pandas as pd

    table = pd.read_csv(CHANNEL_STATISTICS)
    reference = table[(table["dimension"] == dim) & np.isclose(table["pressure_target"], pressure)]
    assert len(reference) >= 4
    stats = periodic_packings[(dim, pressure)].stats
    phi_limit, z_limit = {2: (0.0025, 0.05), 3: (0.007, 0.15)}[dim]
    assert abs(stats["phi"] - reference["phi"].mean()) < phi_limit, (stats["phi"], reference["phi"].mean())
    assert abs(stats["z_no_rattlers"] - reference["z_no_rattlers"].mean()) < z_limit, \
        (stats["z_no_rattlers"], reference["z_no_rattlers"].mean())


@pytest.mark.lammps
@pytest.mark.parametrize("dim, pressure", [(2, 1e-3), (2, 1e-1), (3, 1e-2)])
def test_linear_network_has_exactly_the_translations_as_zero_modes(periodic_packings, dim, pressure):
    """The packing's Hessian (contacts with their pre-stress) on the non-rattler backbone, fully
    periodic by default for this geometry, has exactly D zero eigenvalues (the rigid translations; a
    periodic box has no rotation) and none negative: a jammed, mechanically stable packing.  "Zero"
    is |λ| below 1e-10 of the largest diagonal entry (normal_modes' tolerance): round-off in λ of a
    dense eigh is ~1e-15 of ‖K‖, the lowest true mode of a 400-grain box is ~1e-4 of it."""
    pk = periodic_packings[(dim, pressure)]
    system = LinearSystem.from_packing(pk)
    assert system.periodic.tolist() == [True] * dim
    assert len(system.network.pairs) == len(pk.contacts["pairs"])  # the same contacts as the packing's
    modes = normal_modes(system)
    assert modes.n_zero == dim and modes.n_negative == 0, (modes.n_zero, modes.n_negative)
    # the zero modes are the translations: each is uniform over the backbone's grains
    zero = modes.vectors[:, np.abs(modes.eigenvalues) <= modes.zero_tolerance].reshape(len(modes.grains), dim, dim)
    spread = np.abs(zero - zero.mean(axis=0)).max() / np.abs(zero).max()
    assert spread < 1e-8, spread
    lowest = modes.eigenvalues[dim]
    assert lowest > 1e3 * modes.zero_tolerance


@pytest.mark.lammps
def test_readers_refuse_walls_a_periodic_packing_lacks(periodic_packings, tmp_path):
    """x open needs walls: the linear engine, the waves plan and the wall-driven modulus refuse a
    periodic packing with a message that names its geometry."""
    pk = periodic_packings[(2, 1e-2)]
    with pytest.raises(ValueError, match=r"x open needs the walls.*geometry 'periodic'"):
        LinearSystem.from_packing(pk, periodic=[False, True])
    with pytest.raises(ValueError, match="x open needs the walls"):
        LinearSystem.from_packing(pk, periodic=[False, True], copies=2)
    with pytest.raises(ConfigError, match=r"geometry 'periodic'.*no left and right walls"):
        packing_bounds(pk)
    with pytest.raises(ValueError, match="needs a channel packing"):
        packing_longitudinal_speed(pk)


@pytest.mark.lammps
def test_periodic_data_file_is_balanced_in_a_fully_periodic_lammps_deck(periodic_packings):
    """packing.data read by LAMMPS with boundary p p and the wave runs' pair granular (an independent
    force evaluation): every non-rattler's net force below 1e-6 of the mean contact force, the same
    bound as the job's own check (the data file's 17 digits carry the positions to round-off)."""
    from grainsound.common import lammps_shim

    pk = periodic_packings[(2, 1e-2)]
    data = pk.path.parent / "packing.data"
    lmp = lammps_shim.new_instance(["-screen", "none", "-log", "none", "-nocite"])
    try:
        for line in ("units lj", "dimension 2", "atom_style sphere", "atom_modify map array", "boundary p p p",
                     "comm_modify vel yes", f"read_data {data}", "pair_style granular",
                     "pair_coeff * * hooke 1.0 0.0 damping velocity tangential linear_nohistory 0.0 0.0",
                     "run 0"):
            lmp.command(line)
        n = N_2D
        f = lmp.numpy.extract_atom("f")[:n, :2].copy()
        ids = lmp.numpy.extract_atom("id")[:n].copy()
    finally:
        lmp.close()
    f = f[np.argsort(ids)]
    backbone = ~pk.grains["rattler"]
    assert np.abs(f[backbone]).max() / pk.stats["mean_contact_force"] < 1e-6


# ---------------------------------------------------------------------------------------
# Decompressed packings (packing.decompress_from)
# ---------------------------------------------------------------------------------------


def test_decompress_from_names_a_sweep_pressure_and_only_lower_targets_start_from_it():
    """The key's spec: packings below the named pressure start from the same seed's packing there,
    which the same sweep builds from random; the others keep the params they had before the key (no
    start keys); a pressure outside the sweep is refused naming the key and the allowed values."""
    from grainsound.common.registry import SpecTable
    from grainsound.common.specs import spec_from_dict

    base = {"name": "p", "system": "packing", "dimension": 2, "n_grains": 400,
            "sweep": {"pressure": [1e-3, 3e-3, 1e-2], "seed": [1, 2]}}
    plain = {run.run_id: run.as_dict() for run in expand(validate_config({**base, "packing": {"geometry": "periodic"}}))}
    runs = expand(validate_config({**base, "packing": {"geometry": "periodic", "decompress_from": 3e-3}}))
    by_id = {run.run_id: run for run in runs}
    assert by_id["d2_p0.001_s2"].start_id == "d2_p0.003_s2" and by_id["d2_p0.001_s2"].start_pressure == 3e-3
    for run_id in ("d2_p0.003_s1", "d2_p0.01_s1"):
        assert by_id[run_id].start is None and by_id[run_id].as_dict() == plain[run_id]
    params = by_id["d2_p0.001_s1"].as_dict()
    assert params["start_id"] == "d2_p0.003_s1" and spec_from_dict(PackingRun, params) == by_id["d2_p0.001_s1"]
    # the rule's input function: the start packing's file, or none
    table = SpecTable(runs, "packing_id")
    path = table.optional_path_of("results/{name}/packings/{packing_id}/packing.h5", "start_id")

    class Wildcards(dict):
        def __getattr__(self, key):
            return self[key]

    assert path(Wildcards(name="p", packing_id="d2_p0.001_s1")) == "results/p/packings/d2_p0.003_s1/packing.h5"
    assert path(Wildcards(name="p", packing_id="d2_p0.01_s1")) == []
    with pytest.raises(ConfigError, match=r"packing\.decompress_from = 0\.005.*Allowed: one of sweep\.pressure"):
        expand(validate_config({**base, "packing": {"geometry": "periodic", "decompress_from": 5e-3}}))
    # a near miss names no packing of the sweep either (it would make P̂ = 3e-3 start from itself)
    with pytest.raises(ConfigError, match=r"packing\.decompress_from"):
        expand(validate_config({**base, "packing": {"geometry": "periodic", "decompress_from": 0.0030000000000001}}))
    with pytest.raises(ConfigError, match=r"packing\.decompress_from = nan"):
        expand(validate_config({**base, "packing": {"geometry": "periodic", "decompress_from": float("nan")}}))
    with pytest.raises(ConfigError, match=r"packing\.decompress_from"):
        validate_config({**base, "packing": {"decompress_from": -1.0}})


#: Seed of the decompression tests: its path from random does not pass the P̂ = 1e-2 packing (seed 1's
#: does, so both routes end in the same minimum there and a comparison could not tell them apart).
DECOMPRESSION_SEED = 2


@pytest.fixture(scope="module")
def decompressed(tmp_path_factory):
    """400 discs of seed 2: P̂ = 1e-2 and 1e-3 from random, and 1e-3 decompressed from that P̂ = 1e-2
    packing, through the production job (the decompressed one as the rule runs it, start input declared)."""
    base = tmp_path_factory.mktemp("decompressed")
    out = {}
    for label, pressure, start in (("start", 1e-2, None), ("random", 1e-3, None), ("decompressed", 1e-3, 1e-2)):
        run = PackingRun(name="test", dimension=2, n_grains=N_2D, pressure_target=pressure, seed=DECOMPRESSION_SEED,
                         geometry="periodic", start_pressure=start)
        folder = base / label
        run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                        PACKING_TEMPLATES, progress=lambda message: None,
                        start_h5=out["start"].path if start is not None else None)
        out[label] = load_packing(folder / "packing.h5")
    return out


def _first_deck_pressure(packing) -> float:
    """P̂ after the deck's first relaxation (``grainsound-deck cycle 1`` in the packing's LAMMPS log)."""
    for line in (packing.path.parent / "log.lammps").read_text().splitlines():
        if line.startswith("grainsound-deck cycle 1: P = "):
            return float(line.split("P = ")[1].split(",")[0])
    raise AssertionError("no deck cycle in the log")


@pytest.mark.lammps
def test_a_decompressed_packing_starts_from_its_start_and_meets_the_requirements(decompressed):
    """Decompressed from P̂ = 1e-2 to 1e-3 (seed 2), the build starts from the start packing itself: the
    deck's first relaxation of it gives its pressure to 1e-6 (the positions round-trip exactly through the
    data file, and the contact-level and LAMMPS virials agree to the job's 1e-8; a build from random
    relaxes at φ_init instead, tens of per cent off); it meets what a packing compressed from random must
    (every diagonal stress within pressure_tolerance, force balance below 1e-6 of the mean contact force,
    the static check), records where it started, and belongs to the same ensemble: φ and Z_nr within the
    3σ of one 400-disc seed about the channels' N = 1024 mean (as
    test_periodic_packing_statistics_match_the_channels: 0.0025 in φ, 0.05 in Z_nr) and of the packing of
    the same seed compressed from random (two such seeds: √2 × those bounds); φ − φ_J and Z_nr within
    O'Hern et al.'s window at 1e-3 (test_periodic_packings_follow_the_jamming_literature)."""
    import pandas as pd

    pk, start, from_random = decompressed["decompressed"], decompressed["start"], decompressed["random"]
    assert abs(_first_deck_pressure(pk) / start.stats["pressure"] - 1) < 1e-6
    assert abs(_first_deck_pressure(from_random) / start.stats["pressure"] - 1) > 0.1  # the control
    tolerance = float(pk.parameters["pressure_tolerance"])
    assert np.abs(np.diag(pk.stress) / 1e-3 - 1).max() < tolerance
    assert abs(pk.check["pressure_after_check"] / 1e-3 - 1) < tolerance
    assert pk.check["ke_mean_per_grain_max"] < STATIC_KE_PER_GRAIN
    assert pk.stats["max_force_residual"] < 1e-6
    assert pk.parameters["start_pressure"] == 1e-2 and pk.parameters["start_id"] == f"d2_p0.01_s{DECOMPRESSION_SEED}"
    table = pd.read_csv(CHANNEL_STATISTICS)
    reference = table[(table["dimension"] == 2) & np.isclose(table["pressure_target"], 1e-3)]
    assert abs(pk.stats["phi"] - reference["phi"].mean()) < 0.0025
    assert abs(pk.stats["z_no_rattlers"] - reference["z_no_rattlers"].mean()) < 0.05
    assert abs(pk.stats["phi"] - from_random.stats["phi"]) < 0.0025 * np.sqrt(2)
    assert abs(pk.stats["z_no_rattlers"] - from_random.stats["z_no_rattlers"]) < 0.05 * np.sqrt(2)
    assert 0 < pk.stats["phi"] - JAMMING_PHI[2] < 0.015
    n_backbone = N_2D * (1 - pk.stats["rattler_fraction"])
    assert 4 - 2 / n_backbone - 1e-9 <= pk.stats["z_no_rattlers"] < 4.5


@pytest.mark.lammps
def test_packings_that_read_params_take_a_decompressed_one(decompressed):
    """The readers that rebuild a packing's spec from its file accept the derived start_id (the waves
    plan's bounds, through spec_from_dict) and give the spec the build had."""
    from grainsound.common.specs import spec_from_dict

    pk = decompressed["decompressed"]
    run = spec_from_dict(PackingRun, pk.parameters)
    assert run.start_pressure == 1e-2 and run.start_id == pk.parameters["start_id"] and run.run_id == "d2_p0.001_s2"


@pytest.mark.lammps
def test_a_decompressed_build_refuses_a_start_that_is_not_its_own(periodic_packings, tmp_path):
    """The start file must be the packing the spec names (same grains, seed, species, geometry): a
    packing of another pressure's spec with another seed is refused before any LAMMPS time, naming
    the key; a start file without start_pressure (or the reverse) is a programming error."""
    from grainsound.packing.plan import start_configuration

    other_seed = PackingRun(name="test", dimension=2, n_grains=N_2D, pressure_target=1e-3, seed=2, geometry="periodic",
                            start_pressure=1e-2)
    with pytest.raises(ConfigError, match=r"packing\.decompress_from.*differs in seed"):
        start_configuration(other_seed, periodic_packings[(2, 1e-2)])
    plain = PackingRun(name="test", dimension=2, n_grains=N_2D, pressure_target=1e-3, seed=1, geometry="periodic")
    with pytest.raises(Exception, match="start packing is needed exactly when start_pressure is set"):
        run_packing_job(plain.as_dict(), tmp_path / "packing.h5", tmp_path / "packing.data", tmp_path / "log.lammps",
                        PACKING_TEMPLATES, progress=lambda message: None, start_h5=periodic_packings[(2, 1e-2)].path)
    assert not (tmp_path / "packing.h5").exists()
