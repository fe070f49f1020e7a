"""``waves.network: bonds`` — the contact network held fixed (docs/waves.md, 'Fixed contact network').

The bonded deck (``lammps_inputs/waves.lmp``, ``bond_style bpm/spring``: a bond at every pair with a
positive overlap, unstressed, spring κ and normal dashpot γ) and the time-discrete linear solve of
the same bonded network (``LinearSystem.from_packing(..., network="bonds")``: no pre-stress term)
agree grain by grain and slab-fitted, as the contact network and its solve do
(tests/test_waves_vs_linear.py).  The pre-stress term is what separates the two networks: the
bonded run is compared with the contact solve too, and must differ from it by far more than from
its own solve, otherwise the check could not tell the two linear models apart.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import PACKING_TEMPLATES, TEMPLATES, run_waves_point

from analysis.health import MAX_LINEAR_DEPARTURE, WAVES_ENERGY_RTOL
from analysis.linear_response import LinearSystem, bonded_pairs, driven_response, stiffness_matrix
from analysis.results import load_packing, load_waves_run
from analysis.waves import fit_slabs
from grainsound.packing.data import write_bonded_data
from grainsound.packing.jobs import run_packing_job
from grainsound.packing.spec import PackingRun
from grainsound.waves.spec import WavesRun
from grainsound.waves.jobs import run_point


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    spec = PackingRun(name="t", dimension=2, n_grains=600, pressure_target=1e-2, seed=3)
    folder = tmp_path_factory.mktemp("bonds") / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    return spec, folder


def test_bonded_operator_is_the_contact_operator_without_prestress(packing):
    """K(bonds) = Σ κ n nᵀ exactly: the contact Hessian minus its geometric term, on every pair with δ > 0."""
    _, folder = packing
    pk = load_packing(folder / "packing.h5")
    contacts, bonds = LinearSystem.from_packing(pk), LinearSystem.from_packing(pk, network="bonds")
    assert not bonds.prestress and contacts.prestress
    assert (bonds.network.overlap > 0).all() and len(bonds.network.pairs) >= len(contacts.network.pairs)
    no_prestress = stiffness_matrix(bonds.n_grains, bonds.network, prestress=False)
    assert abs(bonds.stiffness - no_prestress).max() == 0
    # the geometric term is what differs: −(f/r)(I − nnᵀ) per pair, so the difference is a positive
    # semi-definite matrix (f > 0) with zero trace in the normal directions; its size is f/r ~ δ/r ≪ κ
    geometric = no_prestress - stiffness_matrix(bonds.n_grains, bonds.network)
    f_over_r = bonds.network.force / np.linalg.norm(bonds.network.branch, axis=1)
    assert 0 < abs(geometric).max() <= 8 * f_over_r.max()  # at most ~8 contacts per disc
    u = np.random.default_rng(0).normal(size=geometric.shape[0])
    assert u @ (geometric @ u) > 0
    # every contact of the contact network is a bond (bonds add only the pairs below its round-off threshold)
    contact_pairs = {tuple(p) for p in contacts.network.pairs}
    assert contact_pairs <= {tuple(p) for p in bonds.network.pairs}
    with pytest.raises(ValueError, match="network"):
        LinearSystem.from_packing(pk, network="glue")


def test_bonded_data_file_bonds_exactly_the_linear_pairs(packing, tmp_path):
    _, folder = packing
    pk = load_packing(folder / "packing.h5")
    pairs = bonded_pairs(LinearSystem.from_packing(pk, network="bonds"))
    n = write_bonded_data(folder / "packing.h5", folder / "packing.data", tmp_path / "bonded.data")
    text = (tmp_path / "bonded.data").read_text()
    bonds = np.array([line.split()[2:] for line in text.split("\nBonds\n\n")[1].splitlines() if line], int)
    assert n == len(pairs) and np.array_equal(bonds, pairs + 1)
    assert f"{n} bonds" in text and "1 bond types" in text and "Velocities" not in text
    # the atoms' numbers are the packing file's, moved into the hybrid sphere bond order
    src = {line.split()[0]: line.split() for line in
           (folder / "packing.data").read_text().split("Atoms # sphere\n\n")[1].split("\n\n")[0].splitlines()}
    atoms = text.split("Atoms # hybrid sphere bond\n\n")[1].split("\n\n")[0].splitlines()
    assert len(atoms) == len(src)
    for line in atoms:
        w = line.split()
        s = src[w[0]]
        assert w[1] == s[1] and w[2:5] == s[4:7] and w[5:7] == s[2:4] and w[7] == "0" and w[8:] == s[7:]


POINTS = [(0.5, 1.0), (1.0, 0.3)]


@pytest.fixture(scope="module")
def compared(packing):
    spec, folder = packing
    pk = load_packing(folder / "packing.h5")
    out = {}
    for omega_hat, gamma_hat in POINTS:
        run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=spec.pressure_target,
                       seed=spec.seed, omega_hat=omega_hat, gamma_hat=gamma_hat, amplitude=1e-5,
                       absorber_length=20.0, absorber_strength=1.0, network="bonds")
        result, z, eta = run_waves_point(run, folder, pk)
        # the time-discrete solve of what the deck integrated: κ̂', γ̂' when the dashpot is corrected
        plan = result.plan
        kappa, gamma = plan.get("kappa_deck", 1.0), plan.get("gamma_deck", gamma_hat)
        bonds = LinearSystem.from_packing(pk, network="bonds", kappa=kappa)
        contacts = LinearSystem.from_packing(pk, kappa=kappa)
        solve = {name: driven_response(system, omega_hat, gamma, dt_hat=plan["dt_hat"], eta=eta).x_amplitude
                 for name, system in (("bonds", bonds), ("contacts", contacts))}
        out[(omega_hat, gamma_hat)] = (result, z, solve, result.grains()["used"], run)
    return out


@pytest.mark.lammps
@pytest.mark.parametrize("omega_hat,gamma_hat", POINTS)
def test_bonded_run_matches_its_linear_solve_grain_by_grain(compared, omega_hat, gamma_hat):
    """Relative L2 of the field over the LAMMPS fit window; 1 % as for the contact network (the same
    remaining sources: the ramp's transient in the lock-in and O(A/r) geometric nonlinearity of the
    bonds).  Measured 1.2e-4 and ~2e-4.  The contact solve (with pre-stress) must be much further
    off (measured 6e-2 at P̂ = 1e-2), so the check sees the pre-stress term."""
    result, z_lmp, solve, used, _ = compared[(omega_hat, gamma_hat)]
    err = {name: np.linalg.norm(z_lmp[used] - z[used]) / np.linalg.norm(z[used]) for name, z in solve.items()}
    print(f"ω̂={omega_hat} γ̂={gamma_hat}: relative L2 vs bonded solve {err['bonds']:.3e}, vs contact solve "
          f"{err['contacts']:.3e} over {used.sum()} grains ({result.fit['n_slabs']} slabs)")
    # the window ends at the lock-in's steadiness floor; at (1, 0.3) it holds ~40 grains in 6-7 slabs
    assert used.sum() > 30 and result.health["valid"]
    assert result.parameters["network"] == "bonds" and result.health["contacts_closed_backbone"] == 0
    assert err["bonds"] < 0.01
    assert err["contacts"] > 20 * err["bonds"]
    # the run's power budget closes (analysis.health.waves_energy_balance; measured 3.7e-6 and 2.5e-5)
    h = result.health
    print(f"  energy: P_in {h['power_in']:.4g}, dashpot {h['dashpot_loss']:.4g}, absorber {h['absorber_loss']:.3g}, "
          f"dE/dt {h['energy_rate']:.3g}, residual {h['energy_residual']:.2e}")
    assert h["energy_ok"] and abs(h["energy_residual"]) < WAVES_ENERGY_RTOL


@pytest.mark.lammps
@pytest.mark.parametrize("omega_hat,gamma_hat", POINTS)
def test_bonded_slab_fits_agree_within_half_a_percent(compared, omega_hat, gamma_hat):
    result, z_lmp, solve, used, run = compared[(omega_hat, gamma_hat)]
    f = result.fit
    x0 = result.grains()["x0"]
    lin = fit_slabs(x0, solve["bonds"], used, run.slab_width, f["fit_x_min"], f["fit_x_max"], omega_hat=omega_hat)
    lmp = fit_slabs(x0, z_lmp, used, run.slab_width, f["fit_x_min"], f["fit_x_max"], omega_hat=omega_hat)
    print(f"ω̂={omega_hat} γ̂={gamma_hat}: k̂ {lmp.k_hat:.6g} vs {lin.k_hat:.6g}, α̂ {lmp.alpha_hat:.6g} vs "
          f"{lin.alpha_hat:.6g} ({lin.n_slabs} slabs)")
    assert lmp.k_hat == pytest.approx(lin.k_hat, rel=5e-3)
    assert lmp.alpha_hat == pytest.approx(lin.alpha_hat, rel=5e-3)


@pytest.mark.lammps
def test_low_pressure_contact_opens_in_the_contact_network_but_the_bond_holds(tmp_path):
    """P̂ = 1e-3 (mean overlap 1.1e-3, smallest 6e-6), A = 5e-5 (the largest the amplitude check allows),
    γ̂ = 0.1 so the wave reaches the weak contacts, a slow 40-period ramp.  Contact network: a
    load-bearing contact opens (two backbone grains end with one contact fewer; flagged, the run
    invalid, its energy balance off by 7e-2: with no steady window the field departs from the linear
    one over the channel by 1.8, measured, far above the tolerance).  Bonded network: the same pair crosses r_i + r_j (counted
    as a change) but the bond holds, so their counts are back at the initial ones and nothing unbonded
    touched them (closed flag 0), and the bonds' budget closes.

    Why the slow ramp: this γ̂ = 0.1 network keeps what the start-up excites (its soft modes decay over
    hundreds of periods), and the budget reads that transient as a residual.  With the default 3-period
    ramp the bonded residual of seeds 1–5 is 1.5e-3, −1.7e-2, 2.4e-3, 7.3e-3, −5e-4 even with pair
    granular switched off (amplitude-independent: the same at A = 5e-6), and rattlers kicked during the
    ramp add ±2e-3 (seed 1: −7e-5 or 3.3e-3 depending on the packing protocol).  With 40 periods it is
    ≤ 3.3e-4 for seeds 1–4 with either protocol; seed 5 is 2.2e-3 (1.9e-3 with the tight refiner), with 12
    (13) grains touching a grain they are not bonded to (1.5e-4 without pair granular), which the run
    reports (``contacts_closed``)
    (scripts/studies/bonded_energy_residual.py; docs/waves.md)."""
    spec = PackingRun(name="t", dimension=2, n_grains=600, pressure_target=1e-3, seed=1)
    folder = tmp_path / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    rattler = np.asarray(load_packing(folder / "packing.h5").grains["rattler"], bool)
    final, energy, health = {}, {}, {}
    for network in ("contacts", "bonds"):
        run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=1e-3, seed=1, omega_hat=0.5,
                       gamma_hat=0.1, amplitude=5e-5, absorber_length=20.0, absorber_strength=1.0, network=network,
                       ramp_periods=40,
                       # the finer uncorrected step, on which the residuals above were measured
                       dashpot_correction=False)
        result = load_waves_run(run_point(run, tmp_path / run.run_id, TEMPLATES / "waves.lmp",
                                          folder / "packing.h5", folder / "packing.data"))
        assert result.health["contacts_changed_backbone"] > 0 and not result.health["valid"]
        health[network] = result.health
        final[network] = np.loadtxt(tmp_path / run.run_id / "final.dump", skiprows=9, ndmin=2)
        energy[network] = result.health["energy_residual"]
    # the opened contact breaks the contact run's power budget (measured 7.1e-2); the bonded run's closes
    # (measured 9.9e-5, 9.4e-5 with the previous packing protocol)
    print(f"energy residual: contacts {energy['contacts']:.3g}, bonds {energy['bonds']:.3g}")
    assert abs(energy["contacts"]) > 10 * WAVES_ENERGY_RTOL and abs(energy["bonds"]) < WAVES_ENERGY_RTOL
    assert not health["contacts"]["valid"] and health["contacts"]["contacts_closed"] == 0
    # the run is invalid because the field departs from the linear one, not because a contact changed
    print(f"departure from the linear field: contacts {health['contacts']['linear_departure']:.3g} (changed grains "
          f"carry {health['contacts']['changed_force_share']:.2g} of the contact force), bonds "
          f"{health['bonds']['linear_departure']:.3g}")
    assert health["contacts"]["linear_departure"] > MAX_LINEAR_DEPARTURE
    c, b = final["contacts"], final["bonds"]
    assert health["bonds"]["contacts_closed"] == int((b[:, 8] > 0).sum())  # closings reported, rattlers included
    opened = (c[:, 6] < c[:, 5]) & ~rattler  # backbone grains that end with fewer contacts
    print(f"contact network: {int(opened.sum())} backbone grains lost a contact (ids {c[opened, 0].astype(int)}); "
          f"bonded: counts {b[opened, 5:7].tolist()}, changed {b[opened, 7].tolist()}, closed {b[opened, 8].tolist()}")
    assert opened.sum() >= 2
    assert np.array_equal(b[opened, 6], b[opened, 5])  # the bond held: the pair is back in contact
    assert (b[opened, 7] > 0).all()  # its crossing of r_i + r_j was counted
    assert (b[opened, 8] == 0).all()  # and no unbonded pair touched these grains
    assert (c[:, 8] == 0).all()  # the contact deck has no bonds, so no closed flags


def test_linear_engine_solves_the_bonded_network(packing, tmp_path):
    """engine: linear with waves.network: bonds solves the network without pre-stress (its own run id)."""
    from grainsound.waves.jobs import solve_linear_run

    spec, folder = packing
    fits = {}
    for network in ("contacts", "bonds"):
        run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=spec.pressure_target, seed=spec.seed,
                       omega_hat=0.5, gamma_hat=1.0, amplitude=1e-5, absorber_length=20.0, absorber_strength=1.0,
                       engine="linear", network=network)
        solve_linear_run(run.as_dict(), folder / "packing.h5", tmp_path / f"{run.run_id}.h5")
        result = load_waves_run(tmp_path / f"{run.run_id}.h5")
        assert result.parameters["network"] == network and result.health["energy_ok"]
        g = result.grains()
        fits[network] = (result.fit, g["amplitude_real"] + 1j * g["amplitude_imag"], g["used"])
    assert run.run_id.endswith("_w0.5_g1_bonds_linear")
    # without the pre-stress term the field differs by several % (6 % L2 on the LAMMPS window) and k̂ by
    # 1.8e-3 on the linear engine's own (longer) window at P̂ = 1e-2
    (fb, zb, used), (fc, zc, _) = fits["bonds"], fits["contacts"]
    assert np.linalg.norm(zb[used] - zc[used]) / np.linalg.norm(zc[used]) > 1e-2
    assert abs(fb["k_hat"] / fc["k_hat"] - 1) > 1e-3


def test_linear_batch_shares_the_packing_but_not_the_network(packing, tmp_path):
    """One solve_waves_linear job makes the packing, its linear system per network and its statistics
    once for all its runs (grainsound.waves.jobs.solve_linear_batch): each run's result must be exactly
    the one its own solve_linear_run gives (same arithmetic, so equal to the last bit), and a bonds run
    in the same batch must get the bonded system, not the contact system made first."""
    from grainsound.waves.jobs import solve_linear_batch, solve_linear_run
    from grainsound.waves.plan import LinearBatch

    spec, folder = packing
    runs = [WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=spec.pressure_target, seed=spec.seed,
                     omega_hat=omega_hat, gamma_hat=gamma_hat, amplitude=1e-5, absorber_length=20.0,
                     absorber_strength=1.0, engine="linear", network=network)
            for omega_hat, gamma_hat, network in ((0.5, 1.0, "contacts"), (0.5, 1.0, "bonds"), (1.0, 0.3, "contacts"))]
    batch_files = [tmp_path / "batch" / "results" / "t" / "waves" / run.run_id / "linear.h5" for run in runs]
    for path in batch_files:
        path.parent.mkdir(parents=True)
    solve_linear_batch(LinearBatch(spec.run_id, tuple(runs)).as_dict(), folder / "packing.h5", batch_files)
    for run, path in zip(runs, batch_files):
        single = tmp_path / "single" / "results" / "t" / "waves" / run.run_id / "linear.h5"
        single.parent.mkdir(parents=True)
        solve_linear_run(run.as_dict(), folder / "packing.h5", single)
        a, b = load_waves_run(path), load_waves_run(single)
        assert a.parameters == b.parameters and a.parameters["network"] == run.network
        for key in ("k_hat", "alpha_hat", "k_hat_err", "alpha_hat_err"):
            assert a.fit[key] == b.fit[key], key
        assert a.packing["c_L_hat"] == b.packing["c_L_hat"] and a.packing["packing_id"] == spec.run_id
        ga, gb = a.grains(), b.grains()
        assert np.array_equal(ga["amplitude_real"], gb["amplitude_real"])
    contacts, bonds = (load_waves_run(p).fit["k_hat"] for p in batch_files[:2])
    assert abs(bonds / contacts - 1) > 1e-3  # the pre-stress term: the bonds run did not reuse the contact system
