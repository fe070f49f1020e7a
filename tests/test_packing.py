"""Jammed packings: contact analysis against hand-computable cases, the pressure controller
against a synthetic elastic solid, and real small LAMMPS packings against the requirements
(pressure within 1 % of target before and after the barostat is off, force balance, static
KE) and against the jamming literature (O'Hern et al., PRE 68, 011306 (2003))."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import h5py
import numpy as np
import pytest

from analysis.packing import JAMMING_PHI, contact_network, packing_stats, rattler_mask, virial_stress
from grainsound.common.config import ConfigError, validate_config
from grainsound.packing.plan import expand as expand_packings
from grainsound.packing.plan import initial_configuration, species_diameters
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.protocol import STATIC_KE_PER_GRAIN, PackingFailed, templates
from grainsound.packing.pressure_control import PressureController
from grainsound.packing.spec import PackingRun
from tests.conftest import PACKING_TEMPLATES

# ---------------------------------------------------------------------------------------
# Pure numpy: definitions checked on configurations with known answers
# ---------------------------------------------------------------------------------------


def test_square_lattice_stress_and_coordination():
    """Square lattice of unit discs at spacing a < 1: 4 contacts each, force κ(1-a), and the
    virial stress σ_xx = σ_yy = f a / a² (one x-bond and one y-bond per cell of area a²)."""
    a, n = 0.98, 6
    grid = np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="ij"), -1).reshape(-1, 2) * a
    d = np.ones(len(grid))
    stats, net, rattlers = packing_stats(grid + 0.1, d, np.array([n * a, n * a]))
    f = 1.0 - a
    assert net.n_contacts == 2 * n * n
    np.testing.assert_allclose(net.force, f, rtol=1e-12)
    np.testing.assert_allclose(np.diag(stats.stress), f / a, rtol=1e-12)
    assert abs(stats.stress[0, 1]) < 1e-15
    assert stats.z == 4.0 and stats.z_no_rattlers == 4.0 and not rattlers.any()
    assert stats.max_force_residual < 1e-12  # every disc is balanced by symmetry
    assert stats.phi == pytest.approx(np.pi / 4 / a**2, rel=1e-12)
    assert stats.pressure_rms_overlap == pytest.approx(np.sqrt(2.0) * f, rel=1e-12)  # 2 contacts/grain


def test_rattlers_are_removed_iteratively():
    """A chain hanging off a rigid core: removing its end grain under-coordinates the next."""
    core = [(i, j) for i in range(4) for j in range(i + 1, 4)]  # 4 grains, 3 contacts each (2D: ok)
    tail = [(3, 4), (4, 5)]                                         # 4 has 2 contacts, 5 has 1
    mask = rattler_mask(6, np.array(core + tail), dimension=2)
    assert mask.tolist() == [False, False, False, False, True, True]
    # in 3D a grain needs 4 contacts: the whole structure rattles
    assert rattler_mask(6, np.array(core + tail), dimension=3).all()


def test_virial_matches_finite_difference_of_energy():
    """P = -dE/dV under an affine dilation (harmonic E = Σ κδ²/2), an independent route."""
    rng = np.random.default_rng(3)
    n, box = 60, np.array([8.0, 8.0])
    pos = rng.random((n, 2)) * box
    d = np.where(rng.random(n) < 0.5, 1.0, 1.4)

    def energy(scale):
        net = contact_network(pos * scale, d, box * scale)
        return 0.5 * np.sum(net.overlap**2)

    h = 1e-6
    volume = np.prod(box)
    dE_dV = (energy(1 + h) - energy(1 - h)) / (volume * ((1 + h) ** 2 - (1 - h) ** 2))
    net = contact_network(pos, d, box)
    p_virial = np.trace(virial_stress(net, volume)) / 2
    assert p_virial == pytest.approx(-dE_dV, rel=1e-6)  # central difference, error O(h²)


def test_initial_configuration_is_seeded_and_exact():
    run = PackingRun(name="t", dimension=2, n_grains=301, pressure_target=1e-2, seed=7)
    a, b = initial_configuration(run), initial_configuration(run)
    c = initial_configuration(PackingRun(name="t", dimension=2, n_grains=301, pressure_target=1e-2, seed=8))
    np.testing.assert_array_equal(a["positions"], b["positions"])
    assert not np.array_equal(a["positions"], c["positions"])
    assert (a["diameters"] == 1.4).sum() == round(0.5 * 301)
    poly = PackingRun(name="t", dimension=3, n_grains=400, pressure_target=1e-2, seed=1, polydispersity=0.1,
                      size_bins=5, width_factor=5)
    diam = species_diameters(poly)
    assert len(diam) == 10
    # each species' K diameters have mean d_s and relative standard deviation σ exactly
    np.testing.assert_allclose(diam[:5].mean(), 1.0)
    np.testing.assert_allclose(diam[:5].std() / diam[:5].mean(), 0.1)
    np.testing.assert_allclose(diam[5:].std() / diam[5:].mean(), 0.1)


class _ElasticSolid:
    """Synthetic packing: linear isotropic elasticity in the log strains e_a (bulk B, shear G),
    plus an optional stress drop (a 'rearrangement') the first time the volume crosses a value."""

    def __init__(self, dim, bulk, shear, e0, jump_at=None):
        self.dim, self.bulk, self.shear, self.e = dim, bulk, shear, np.array(e0, float)
        self.jump_at, self.jumped = jump_at, False
        self.reference = np.zeros(dim)

    def stress(self):
        strain = self.e - self.reference
        lam = self.bulk - 2 * self.shear / self.dim
        sigma = -(lam * strain.sum() + 2 * self.shear * strain)
        if self.jump_at is not None and not self.jumped and self.e.sum() > self.jump_at:
            self.jumped = True
            self.reference += 0.02 * sigma.mean() / self.bulk / self.dim  # stress relaxes
        return np.clip(sigma, 0, None)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("jump", [False, True])
def test_pressure_controller_converges_on_an_elastic_solid(dim, jump):
    """From 50 % overpressure and 10 % anisotropy the controller reaches every diagonal
    component within 1e-3 of the target in a few dozen cycles, also across a stress jump."""
    target = 1e-3
    e0 = np.full(dim, -0.006) + np.linspace(0, 0.002, dim)
    solid = _ElasticSolid(dim, bulk=0.3, shear=0.02, e0=e0, jump_at=-0.01 if jump else None)
    ctrl = PressureController(target, dim)
    for cycle in range(60):
        sigma = solid.stress()
        if np.abs(sigma / target - 1).max() < 1e-3:
            break
        solid.e = solid.e + ctrl.propose(solid.e, sigma)
    assert np.abs(solid.stress() / target - 1).max() < 1e-3, cycle


def test_packing_config_errors_name_the_key():
    base = {"name": "p", "system": "packing", "dimension": 2, "n_grains": 300}
    runs = expand_packings(validate_config({**base, "sweep": {"pressure": [1e-3, 1e-2], "seed": [1, 2, 3]}}))
    assert len(runs) == 6 and len({r.run_id for r in runs}) == 6
    cases = {
        "packing.wall_thickness": {"packing": {"wall_thickness": 1.5, "diameter_ratio": 1.6}},
        "packing.phi_init": {"packing": {"phi_init": 0.80}},
        "n_grains": {"n_grains": 40},
        "sweep.pressure": {"sweep": {"pressure": [0.0]}},
        "packing.width_factor": {"packing": {"width_factor": 2.0}},
        "packing.diameter_ratio": {"packing": {"diameter_ratio": 0.5}},
    }
    for key, bad in cases.items():
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            validate_config({**base, **bad})


# ---------------------------------------------------------------------------------------
# LAMMPS: small packings through the real protocol
# ---------------------------------------------------------------------------------------

PRESSURES = [1e-1, 1e-2, 3e-3, 1e-3, 1e-4]
N_SMALL = 256


def _small_run(dim: int, pressure: float, seed: int = 1) -> PackingRun:
    return PackingRun(name="test", dimension=dim, n_grains=N_SMALL, pressure_target=pressure, seed=seed,
                      width_factor=10.0 if dim == 2 else 4.0)


def _build(args):
    dim, pressure, seed, folder = args
    run = _small_run(dim, pressure, seed)
    folder = Path(folder)
    run_packing_job(run.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    return str(folder / "packing.h5")


@pytest.fixture(scope="module")
def small_packings(tmp_path_factory):
    """2D and 3D packings of 256 grains at P̂ = 1e-1 … 1e-4 (built once, on 2 workers)."""
    base = tmp_path_factory.mktemp("packings")
    jobs = [(dim, p, 1, str(base / f"d{dim}_p{p:g}")) for dim in (2, 3) for p in PRESSURES]
    with ProcessPoolExecutor(max_workers=2) as pool:
        paths = list(pool.map(_build, jobs))
    from analysis.results import load_packing

    return {(dim, p): load_packing(path) for (dim, p, _, _), path in zip(jobs, paths)}


@pytest.mark.lammps
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("pressure", PRESSURES)
def test_pressure_on_target_and_static(small_packings, dim, pressure):
    """The requirements (docs/packings.md, 'Results'), on every packing:
    - the virial pressure and each periodic-direction stress within 1 % of the target
      (the protocol aims at 0.2 %), also after a free run with the barostat off;
    - static: KE per grain (mean over grains, the thesis criterion) < 1e-20 κd² during the
      free run, and no single grain above 1e-18;
    - force balance: the largest net force on a non-rattler below 1e-6 of the mean contact
      force (the minimiser converges forces to 1e-10 P̂; 1e-6 leaves room for round-off)."""
    pk = small_packings[(dim, pressure)]
    diag = np.diag(pk.stress)
    assert np.abs(diag / pressure - 1).max() < 0.01
    assert abs(pk.stats["pressure"] / pressure - 1) < 0.01
    assert abs(pk.stats["pressure_periodic"] / pressure - 1) < 0.01
    assert abs(pk.check["pressure_after_check"] / pressure - 1) < 0.01
    assert pk.check["ke_mean_per_grain_max"] < STATIC_KE_PER_GRAIN
    assert pk.check["ke_max_per_grain"] < 100 * STATIC_KE_PER_GRAIN  # no single grain runs away either
    assert pk.stats["max_force_residual"] < 1e-6
    # the contact-level stress is LAMMPS's virial (same contacts and law, independent sum)
    with h5py.File(pk.path, "r") as h5:
        lammps_virial = h5["stress"].attrs["lammps"][:dim]
    np.testing.assert_allclose(diag, lammps_virial, rtol=1e-8)


@pytest.mark.lammps
def test_jamming_statistics_follow_the_literature(small_packings):
    """Against O'Hern et al. 2003 (harmonic, frictionless, 50:50 bidisperse 1:1.4):
    - φ → φ_J as P̂ → 0: at P̂ = 1e-4, |φ − φ_J| < 0.015 (their finite-size width of φ_J
      for N = 256 is w ≈ 0.16 N^-0.55 ≈ 0.008 in 2D; 0.015 ≈ 2w also covers 3D);
    - Z_nr → Z_iso = 2D: at P̂ = 1e-4 at least the isostatic minimum 2D − (2D−2)/N' of a
      periodic packing and less than 2D + 0.2 (measured ΔZ at N = 1024: 0.04 in 2D, 0.11 in 3D);
    - excess coordination ΔZ = Z_nr − 2D ∝ P̂^β with β = 1/2 for harmonic contacts, where
      the scaling regime holds: P̂N² ≫ 1 (Goodrich, Liu & Nagel, PRL 109, 095704 (2012):
      below it ΔZ is set by the finite-N isostatic count) and φ − φ_J < 0.1 (deeper, the
      exponents change; Zhao, Tian & Xu, PRL 106, 125503 (2011)).  For N = 256 that is
      1e-3 ≤ P̂ ≤ 1e-2 (P̂N² ≥ 65).  One seed: the slope within 0.5 ± 0.12 (seed-averaged
      at N = 1024–4096 it is 0.53–0.57, docs/packings.md; the rest is room for the scatter
      of a single 256-grain seed)."""
    for dim in (2, 3):
        low = small_packings[(dim, 1e-4)].stats
        assert abs(low["phi"] - JAMMING_PHI[dim]) < 0.015, (dim, low["phi"])
        # a jammed periodic packing has at least D(N'-1)+1 contacts among its N' non-rattlers
        n_backbone = N_SMALL * (1 - low["rattler_fraction"])
        z_min = 2 * dim - (2 * dim - 2) / n_backbone
        assert z_min - 1e-9 <= low["z_no_rattlers"] < 2 * dim + 0.2, (dim, low["z_no_rattlers"])
        fit_p = [1e-3, 3e-3, 1e-2]
        dz = [small_packings[(dim, p)].stats["z_no_rattlers"] - 2 * dim for p in fit_p]
        slope = np.polyfit(np.log(fit_p), np.log(dz), 1)[0]
        assert abs(slope - 0.5) < 0.12, (dim, slope)
        # packing fraction increases with pressure
        phis = [small_packings[(dim, p)].stats["phi"] for p in PRESSURES]
        assert np.all(np.diff(phis) < 0)


@pytest.mark.lammps
def test_same_seed_same_packing_and_data_file_reads(tmp_path):
    """Same seed → bit-identical packing; the data file opens in MDAnalysis and in a wave-run
    style LAMMPS deck (x walls frozen, boundary f p), where the bulk stays force-balanced."""
    import MDAnalysis as mda

    from analysis.results import load_packing
    from grainsound.common import lammps_shim

    a = load_packing(_build((2, 1e-2, 5, tmp_path / "a")))
    b = load_packing(_build((2, 1e-2, 5, tmp_path / "b")))
    np.testing.assert_array_equal(a.grains["positions"], b.grains["positions"])
    np.testing.assert_array_equal(a.contacts["force"], b.contacts["force"])
    c = load_packing(_build((2, 1e-2, 6, tmp_path / "c")))
    assert not np.array_equal(a.grains["positions"], c.grains["positions"])

    data = tmp_path / "a" / "packing.data"
    u = mda.Universe(str(data), atom_style="id type diameter density x y z")
    assert u.atoms.n_atoms == N_SMALL
    order = np.argsort(u.atoms.ids)
    np.testing.assert_allclose(u.atoms.positions[order, :2], a.grains["positions"], atol=1e-4)  # float32

    walls = a.grains["walls"]
    assert (walls == -1).any() and (walls == 1).any()
    lmp = lammps_shim.new_instance(["-screen", "none", "-log", "none", "-nocite"])
    try:
        for line in ("units lj", "dimension 2", "atom_style sphere", "atom_modify map array",
                     "boundary f p p", "comm_modify vel yes", f"read_data {data}",
                     "pair_style granular", "pair_coeff * * hooke 1.0 0.0 damping velocity "
                     "tangential linear_nohistory 0.0 0.0", "group wall type 3 4 5 6",
                     "group bulk subtract all wall", "run 0"):
            lmp.command(line)
        f = lmp.numpy.extract_atom("f")[:N_SMALL, :2].copy()
        ids = lmp.numpy.extract_atom("id")[:N_SMALL].copy()
        types = lmp.numpy.extract_atom("type")[:N_SMALL].copy()
    finally:
        lmp.close()
    f, types = f[np.argsort(ids)], types[np.argsort(ids)]
    bulk = walls == 0
    np.testing.assert_array_equal(np.isin(types, [3, 4, 5, 6]), ~bulk)
    rattler = a.grains["rattler"]
    scale = a.stats["mean_contact_force"]
    # the walls are cut out of the periodic packing: bulk grains keep every contact
    assert np.abs(f[bulk & ~rattler]).max() / scale < 1e-6


@pytest.mark.lammps
def test_failed_protocol_leaves_no_valid_looking_output(tmp_path):
    """A packing that cannot reach its pressure in max_cycles raises PackingFailed with the
    numbers, and leaves neither packing.h5 nor packing.data (the LAMMPS log is kept)."""
    run = PackingRun(name="t", dimension=2, n_grains=N_SMALL, pressure_target=1e-4, seed=1, max_cycles=5)
    with pytest.raises(PackingFailed, match=r"pressure not within 0.002 of P̂ = 0.0001 after 5 cycles"):
        run_packing_job(run.as_dict(), tmp_path / "packing.h5", tmp_path / "packing.data",
                        tmp_path / "log.lammps", PACKING_TEMPLATES, progress=lambda m: None)
    assert not (tmp_path / "packing.h5").exists() and not (tmp_path / "packing.data").exists()
    # a LAMMPS error (here: an unknown pair style in a bad template copy) names the ERROR line and the log
    bad = tmp_path / "templates"
    bad.mkdir()
    copies = templates(bad)
    for role, path in copies.items():
        path.write_text(PACKING_TEMPLATES[role].read_text())
    (bad / "packing.lmp").write_text((bad / "packing.lmp").read_text().replace("pair_style      harmonic/cut",
                                                                                "pair_style      no/such/style"))
    with pytest.raises(PackingFailed, match=r"(?s)ERROR: Unrecognized pair style.*LAMMPS log: .*log2.lammps"):
        run_packing_job(run.as_dict(), tmp_path / "p2.h5", tmp_path / "p2.data", tmp_path / "log2.lammps",
                        copies, progress=lambda m: None)
    assert not (tmp_path / "p2.h5").exists()
    assert "minimize" in (tmp_path / "log.lammps").read_text()
    assert not list(tmp_path.glob(".scratch-*"))


@pytest.mark.lammps
def test_polydisperse_3d_packing_and_its_data_file(tmp_path):
    """Optional polydispersity (σ = 0.1, 4 diameters per species → 8 species types, 24 with the
    walls) runs through the same protocol in 3D; the data file opens in MDAnalysis with the
    diameters it was built with."""
    import MDAnalysis as mda

    from analysis.results import load_packing
    run = PackingRun(name="t", dimension=3, n_grains=N_SMALL, pressure_target=1e-2, seed=2,
                     polydispersity=0.1, size_bins=4, width_factor=4.0)
    run_packing_job(run.as_dict(), tmp_path / "packing.h5", tmp_path / "packing.data", tmp_path / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda m: None)
    pk = load_packing(tmp_path / "packing.h5")
    assert np.abs(np.diag(pk.stress) / 1e-2 - 1).max() < 0.01
    assert pk.check["ke_mean_per_grain_max"] < STATIC_KE_PER_GRAIN
    assert len(np.unique(pk.grains["diameters"])) == 8
    np.testing.assert_allclose(np.sort(np.unique(pk.grains["diameters"])), np.sort(species_diameters(run)))
    # masses follow m = d^3 (m_small = 1)
    np.testing.assert_allclose(pk.grains["masses"], pk.grains["diameters"] ** 3, rtol=1e-12)
    u = mda.Universe(str(tmp_path / "packing.data"), atom_style="id type diameter density x y z")
    order = np.argsort(u.atoms.ids)
    np.testing.assert_allclose(u.atoms.positions[order], pk.grains["positions"], atol=1e-4)
    assert set(np.unique(u.atoms.types.astype(int))) <= set(range(1, 25))


@pytest.mark.lammps
def test_truncated_packing_file_is_refused(small_packings, tmp_path):
    """A truncated or never-completed packing.h5 is refused (IncompleteResult), so the workflow
    moves it aside and rebuilds it instead of reading it."""
    import shutil

    from analysis.results import IncompleteResult, is_complete, load_packing

    source = small_packings[(2, 1e-2)].path
    assert is_complete(source)
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(source.read_bytes()[: source.stat().st_size // 2])
    unfinished = tmp_path / "unfinished.h5"
    shutil.copyfile(source, unfinished)
    with h5py.File(unfinished, "r+") as h5:
        h5.attrs["complete"] = False
    for bad in (truncated, unfinished):
        assert not is_complete(bad)
        with pytest.raises(IncompleteResult):
            load_packing(bad)


@pytest.mark.lammps
def test_a_moving_packing_fails_the_static_check(tmp_path):
    """Negative control for the static check: a check deck that kicks one grain (as a packing
    that is not at rest would be) makes the job fail with "not static" and leave no output."""
    import grainsound.packing as packing_module
    bad = tmp_path / "templates"
    bad.mkdir()
    (bad / "packing.lmp").write_text(PACKING_TEMPLATES["packing"].read_text())
    check = PACKING_TEMPLATES["check"].read_text()
    kicked = check.replace("velocity        all set 0.0 0.0 0.0",
                           "velocity        all set 0.0 0.0 0.0\ngroup kick id 7\nvelocity kick set 1.0e-6 0.0 0.0")
    assert kicked != check
    (bad / "packing_check.lmp").write_text(kicked)
    copies = templates(bad)
    run = _small_run(2, 1e-2)
    with pytest.raises(PackingFailed, match="not static"):
        run_packing_job(run.as_dict(), tmp_path / "p.h5", tmp_path / "p.data", tmp_path / "log.lammps",
                        copies, progress=lambda m: None)
    assert not (tmp_path / "p.h5").exists() and not (tmp_path / "p.data").exists()
