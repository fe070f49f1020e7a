"""Broadband extraction (docs/performance.md): q̂(ω̂) = k̂ + iα̂ over a whole band from one pulse record,
by spectral ratios between positions (analysis.spectral).

References: the exact lattice q_hat_lattice (what the chain is), its time-discrete form
q_hat_lattice_verlet (what LAMMPS integrates; separates the integrator's error from the
extraction's), and, without LAMMPS, records synthesised from the exact lattice transfer function."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import TEMPLATE

from analysis.signals import ChainSignal
from analysis.spectral import chain_spectral_ratio, light_cone_window_end, slab_series, spectral_ratio
from analysis.theory import q_hat_lattice, q_hat_lattice_verlet
from grainsound.chain import jobs as chain_jobs
from grainsound.chain.spec import ChainRun


def _synthetic_chain(gamma_hat, n_record=12800, reflect_at=None, grains=np.arange(2, 60), omega0=1.0):
    """u_j(t̂) of a semi-infinite exact lattice (or one fixed at grain ``reflect_at``) driven at grain 0 by
    a one-cycle Gaussian pulse: the transfer function e^{iq̂j} (− e^{iq̂(2J−j)} for the fixed end) applied
    in the frequency domain on a long zero-padded grid, then cut to the first ``n_record`` frames."""
    period = 2 * math.pi / omega0
    tau = period
    s = tau / (2 * math.sqrt(math.log(2)))
    dt = period / 32
    n = 1 << 16
    t = np.arange(n) * dt
    u0 = 1e-4 * np.sin(omega0 * t) * np.exp(-((t - 3 * tau) ** 2) / (2 * s * s))
    w = 2 * np.pi * np.fft.rfftfreq(n, dt)
    q = q_hat_lattice(w, gamma_hat)[:, None]
    h = np.exp(1j * q * grains[None, :])
    if reflect_at is not None:
        h = h - np.exp(1j * q * (2 * reflect_at - grains[None, :]))
    u = np.fft.irfft(np.fft.rfft(u0)[:, None] * np.conj(h), n=n, axis=0)
    rng = np.random.default_rng(1)
    # float64 round-off of positions near x ≈ 50 d (ulp 7e-15)
    return t[:n_record], u[:n_record] + 7e-15 * rng.standard_normal((n_record, len(grains)))


def _errors(fit, q):
    b = fit.band
    return (np.abs(fit.k_hat[b] / q[b].real - 1).max(), np.abs(fit.alpha_hat[b] / q[b].imag - 1).max())


@pytest.mark.parametrize("gamma_hat", [0.1, 1.0])
def test_exact_lattice_record_gives_q_over_the_band(gamma_hat):
    """An exact record: k̂ and α̂ within 0.5 % over the band (the band admits a stated standard error up to
    MAX_REL_ERR = 0.5 %; that much is reached only at its edges, where the signal nears the noise) and
    within 1e-5 at the median frequency; the errors agree with the stated uncertainty."""
    grains = np.arange(2, 60)
    t, u = _synthetic_chain(gamma_hat, grains=grains)
    fit = spectral_ratio(t, u, grains.astype(float))
    lo, hi = fit.band_edges()
    assert hi / lo > 30, (lo, hi)  # one pulse: well over a decade of band
    q = q_hat_lattice(fit.omega_hat, gamma_hat)
    ek, ea = _errors(fit, q)
    b = fit.band
    print(f"γ̂={gamma_hat}: band {lo:.3g}–{hi:.3g}, worst k̂ {ek:.2e}, α̂ {ea:.2e}")
    assert ek < 5e-3 and ea < 5e-3, (ek, ea)
    assert np.median(np.abs(fit.alpha_hat[b] / q[b].imag - 1)) < 1e-5
    # the deviation from the truth is within 5 stated standard errors (plus 1e-7 of round-off)
    assert np.all(np.abs(fit.alpha_hat[b] - q[b].imag) < 5 * fit.alpha_hat_err[b] + 1e-7 * q[b].imag)
    assert np.all(np.abs(fit.k_hat[b] - q[b].real) < 5 * fit.k_hat_err[b] + 1e-7 * q[b].real)
    # interpolation onto given frequencies and the direct transform agree with the grid
    w = np.array([0.3, 0.7, 1.1])
    k_at, a_at, _, _ = fit.at(w)
    direct = spectral_ratio(t, u, grains.astype(float), omega_hat=w)
    np.testing.assert_allclose(k_at, direct.k_hat, rtol=1e-5)
    np.testing.assert_allclose(a_at, direct.alpha_hat, rtol=1e-4)


def test_the_light_cone_window_keeps_the_far_end_reflection_out():
    """A chain fixed at grain 80: the reflection (−1, returning along 2J − j) enters the record of every
    receiver.  With the light-cone windows the band is as accurate as without any reflection; with the
    whole record (negative control) the fit is wrong by more than the 2 % target."""
    gamma_hat, grains, last = 0.1, np.arange(2, 40), 80
    t, u = _synthetic_chain(gamma_hat, n_record=32 * 40, reflect_at=last, grains=grains)
    end = light_cone_window_end(grains, last, 1.0, gamma_hat)
    assert end.min() < t[-1]  # the reflection does reach the record
    good = spectral_ratio(t, u, grains.astype(float), window_end=end)
    q = q_hat_lattice(good.omega_hat, gamma_hat)
    assert good.band.sum() > 20
    assert max(_errors(good, q)) < 2e-3
    bad = spectral_ratio(t, u, grains.astype(float), max_rel_err=np.inf)
    qb = q_hat_lattice(bad.omega_hat, gamma_hat)
    assert max(_errors(bad, qb)) > 0.02


def test_a_truncated_response_is_masked():
    """Cut the record while the slow (high-ω̂) part of the pulse is still passing the far receivers: the
    truncation probe drops them there, and what stays in the band is still right; with the probe off
    (negative control) the fit over the same receivers is wrong."""
    gamma_hat, grains = 0.1, np.arange(2, 60)
    t, u = _synthetic_chain(gamma_hat, n_record=32 * 9, grains=grains)  # 9 periods: the pulse peaks at 3
    fit = spectral_ratio(t, u, grains.astype(float))
    assert (fit.reason == "truncation").any() or (fit.n_receivers[fit.band] < len(grains)).any()
    q = q_hat_lattice(fit.omega_hat, gamma_hat)
    if fit.band.any():
        assert max(_errors(fit, q)) < 0.02
    blind = spectral_ratio(t, u, grains.astype(float), max_truncation=np.inf, max_rel_err=np.inf)
    assert max(_errors(blind, q_hat_lattice(blind.omega_hat, gamma_hat))) > 0.02


def test_bad_input_is_refused():
    t = np.arange(100) * 0.1
    with pytest.raises(ValueError, match="displacement"):
        spectral_ratio(t, np.zeros((100, 3)), [0.0, 1.0])
    with pytest.raises(ValueError, match="increasing"):
        spectral_ratio(t, np.zeros((100, 2)), [1.0, 0.0])
    with pytest.raises(ValueError, match="uniformly"):
        spectral_ratio(t**2, np.zeros((100, 2)), [0.0, 1.0])


def test_slab_series_is_the_coherent_mean():
    x0 = np.array([0.2, 0.7, 1.1, 1.6, 1.9, 3.5])
    u = np.arange(12.0).reshape(2, 6)
    series, xs, count, lo = slab_series(u, x0, np.ones(6, bool), 1.0, 0.0, 3.0)
    np.testing.assert_allclose(xs, [0.45, 1.5333333333333334])  # the empty slab [2, 3) is skipped
    np.testing.assert_array_equal(count, [2, 3])
    np.testing.assert_allclose(lo, [0.0, 1.0])
    np.testing.assert_allclose(series[:, 0], u[:, :2].mean(axis=1))


# ------------------------------------------------------------------------------------------
#  LAMMPS: one pulse run per γ̂ on a short chain
# ------------------------------------------------------------------------------------------
#: (ω̂ carrier, γ̂, N): a one-cycle pulse (half-power width one period, peak at 3τ).  At γ̂ = 1 the carrier
#: is 0.5 so that the accuracy-limited Δt̂ (first-order dashpot) keeps the run to seconds.
CHAIN_PULSES = [(1.0, 0.1, 160), (0.5, 1.0, 120)]


@pytest.fixture(scope="module")
def chain_pulses(tmp_path_factory):
    base = tmp_path_factory.mktemp("spectral")
    out = {}
    for omega_hat, gamma_hat, n in CHAIN_PULSES:
        run = ChainRun(name="t", n_grains=n, overlap=0.1, omega_hat=omega_hat, gamma_hat=gamma_hat, mode="pulse",
                       amplitude=1e-4, ramp_periods=3, lockin_periods=4, pulse_cycles=1.0, pulse_peak_factor=3.0,
                       samples_per_period=32, tolerance=1e-3)
        folder = base / run.run_id
        folder.mkdir()
        chain_jobs.render_run(run.as_dict(), TEMPLATE, folder / "in.lmp", folder / "params.json")
        chain_jobs.execute_run(folder / "in.lmp", folder / "params.json", {n: folder / n for n in chain_jobs.DECK_WRITES},
                               folder / "run.json", folder / "log.lammps")
        plan = json.loads((folder / "params.json").read_text())["plan"]
        signal = ChainSignal.from_run_folder(folder, run.as_dict(), plan["dt_hat"], plan["duration"])
        out[gamma_hat] = (chain_spectral_ratio(signal), plan["dt_hat"])
    return out


@pytest.mark.lammps
@pytest.mark.parametrize("gamma_hat", [g for _, g, _ in CHAIN_PULSES])
def test_one_pulse_run_gives_the_lattice_over_its_band(chain_pulses, gamma_hat):
    """The broadband target: within 2 % of the exact lattice over the whole band, which spans more than a
    decade of ω̂ (measured: γ̂ = 0.1, ω̂ 0.039–1.92: k̂ 1.4e-3, α̂ 6.9e-3; γ̂ = 1, ω̂ 0.039–1.16: 4.3e-4,
    3.1e-3).  Against the time-discrete chain the same fit is within 2e-3 of α̂ and 5e-4 of k̂ (measured
    1.9e-3 and 6.8e-5 at worst): the rest of the lattice deviation is the integrator's first-order dashpot
    error at the band's top, where Δt̂ (set at the carrier) is coarsest relative to the period."""
    fit, dt_hat = chain_pulses[gamma_hat]
    lo, hi = fit.band_edges()
    assert hi / lo > 20, (lo, hi)
    assert fit.band.sum() > 100
    exact = q_hat_lattice(fit.omega_hat, gamma_hat)
    ek, ea = _errors(fit, exact)
    print(f"γ̂={gamma_hat}: band ω̂ {lo:.3g}–{hi:.3g} ({fit.band.sum()} frequencies); vs lattice k̂ {ek:.2e}, α̂ {ea:.2e}")
    assert ek < 0.02 and ea < 0.02
    vk, va = _errors(fit, q_hat_lattice_verlet(fit.omega_hat, gamma_hat, dt_hat))
    print(f"γ̂={gamma_hat}: vs time-discrete chain k̂ {vk:.2e}, α̂ {va:.2e}")
    assert vk < 5e-4 and va < 2e-3


# ------------------------------------------------------------------------------------------
#  LAMMPS: a pulse through a small 2D packing against the time-discrete linear solve
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def packing_pulse(tmp_path_factory):
    """A 600-disc packing (P̂ = 1e-2, ~53 d long) with the 20 d absorber, driven by a one-cycle pulse at
    ω̂ = 0.5, γ̂ = 1, recorded from rest for 800 time units, long past the ring-down of everything the
    layer and the wall send back (the record contains the whole response, so its spectra are the full
    transfer function, which is what the linear solve computes).  Timestep tolerance 1e-2: the
    reference is the time-discrete solve with the run's Δt̂, so the integrator error cancels exactly."""
    import dataclasses

    from tests.conftest import PACKING_TEMPLATES, TEMPLATES

    from analysis.atomic import atomic_write_text
    from analysis.results import load_packing
    from analysis.signals import read_dump_positions
    from grainsound.common.decks import render_deck
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun
    from grainsound.waves.spec import WavesRun
    from grainsound.waves.plan import deck_variables, packing_bounds, plan_waves_run
    from grainsound.waves.jobs import DECK_WRITES, execute_run

    spec = PackingRun(name="t", dimension=2, n_grains=600, pressure_target=1e-2, seed=3)
    base = tmp_path_factory.mktemp("packing_pulse")
    folder = base / spec.run_id
    run_packing_job(spec.as_dict(), folder / "packing.h5", folder / "packing.data", folder / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    packing = load_packing(folder / "packing.h5")
    bounds = packing_bounds(packing)
    run = WavesRun(name="t", packing_id=spec.run_id, dimension=2, pressure=spec.pressure_target, seed=spec.seed,
                   omega_hat=0.5, gamma_hat=1.0, mode="pulse", amplitude=1e-5, tolerance=1e-2, absorber_length=20.0,
                   absorber_strength=1.0, pulse_cycles=1.0, pulse_peak_factor=3.0)
    # the production plan refuses this channel for a reflection-free pulse window (too short); the
    # timestep is the one every run on this packing at ω̂ gets, the record is set by hand
    # (uncorrected, as every pulse runs: grainsound.waves.plan._packing_timestep)
    plan = plan_waves_run(dataclasses.replace(run, mode="continuous", dashpot_correction=False), bounds)
    n_steps = int(math.ceil(800.0 / (2 * math.pi / run.omega_hat))) * plan.timestep.steps_per_period
    rf = base / run.run_id
    rf.mkdir()
    deck = render_deck((TEMPLATES / "waves.lmp").read_text(), {**deck_variables(run, plan), "n_steps": n_steps,
                                                               "sample_start": 0})
    atomic_write_text(rf / "in.lmp", deck)
    atomic_write_text(rf / "params.json", json.dumps({"run": run.as_dict()}))
    execute_run(rf / "in.lmp", rf / "params.json", folder / "packing.data", {n: rf / n for n in DECK_WRITES},
                rf / "run.json", rf / "log.lammps")
    steps, _, x = read_dump_positions(rf / "signal.dump")
    _, _, x_initial = read_dump_positions(rf / "initial.dump")
    return packing, bounds, run, plan.timestep.dt_hat, steps * plan.timestep.dt_hat, x - x_initial[0], x_initial[0]


@pytest.mark.lammps
def test_packing_pulse_matches_the_time_discrete_linear_solve(packing_pulse):
    """The broadband target on a 2D packing: the slab-averaged spectral ratios of one pulse record against the
    linear solve of the same packing (time-discrete with the run's Δt̂, the deck's absorber), both fitted
    over the same coherent slabs, at five frequencies across the pulse's band.

    Measured (ω̂ = 0.39, 0.53, 0.67, 0.81, 0.94; band 0.25–1.08): per-slab transfer function
    U_s/U_wall against û_s, relative L2 2.2e-3, 2.7e-4, 4.3e-5, 1.5e-5, 3.3e-4; k̂ within 2.7e-3,
    1e-5, 1.2e-3, 1e-5, 3e-4 and α̂ within 1.2e-3, 1.9e-3, 2.4e-3, 3e-5, 5e-4.  The residue grows
    towards low ω̂; it does not depend on the amplitude (identical at A = 1e-6, so it is not the contact
    nonlinearity) nor on the record length (identical at 400 and 800 time units, so not truncation);
    the continuous runs of tests/test_waves_vs_linear.py show the same 1e-4 level at ω̂ = 0.5.
    Bounds: L2 1e-2, k̂ 1 %, α̂ 3 %
    (α̂ here is small against the slab scatter: the fit's own standard error is 2–4 %)."""
    from analysis.linear_response import LinearSystem, driven_response
    from analysis.spectral import packing_spectral_ratio
    from analysis.waves import fit_slabs, slab_medians
    from grainsound.waves.plan import WALL_SKIP, absorber_damping

    packing, bounds, run, dt_hat, t, u, x0 = packing_pulse
    walls = np.asarray(packing.grains["walls"])
    mask = (walls == 0) & ~np.asarray(packing.grains["rattler"], bool)
    x_min = bounds.x_left + WALL_SKIP * bounds.d_max
    x_max = bounds.x_right - run.absorber_length - 2 * bounds.d_max
    # the disorder's slab scatter is part of k̂'s and α̂'s standard error: admit up to 5 %
    fit, lo = packing_spectral_ratio(t, u, x0, mask, slab_width=1.0, x_min=x_min, x_max=x_max, max_rel_err=0.05)
    b_lo, b_hi = fit.band_edges()
    assert b_hi / b_lo > 2.5, (b_lo, b_hi)
    system = LinearSystem.from_packing(packing)
    eta = absorber_damping(run, x0, walls)
    u_wall = u[:, walls == -1].mean(axis=1)
    frame = t[1] - t[0]
    for w in np.linspace(b_lo, b_hi, 7)[1:-1]:
        i = int(np.argmin(np.abs(fit.omega_hat - w)))
        w = fit.omega_hat[i]
        assert fit.band[i]
        n = fit.n_receivers[i]
        solve = driven_response(system, w, run.gamma_hat, dt_hat=dt_hat, eta=eta)
        x_end = lo[n - 1] + 1.0
        slabs = slab_medians(x0, solve.x_amplitude, mask, 1.0, x_min, x_end, "coherent")
        transfer = fit.spectrum[i, :n] / (np.sum(u_wall * np.exp(1j * w * t)) * frame)
        l2 = np.linalg.norm(transfer - slabs["amplitude"]) / np.linalg.norm(slabs["amplitude"])
        lin = fit_slabs(x0, solve.x_amplitude, mask, 1.0, x_min, x_end, omega_hat=w, clip=0, average="coherent")
        print(f"ω̂={w:.3f} ({n} slabs): transfer L2 {l2:.1e}; k̂ {fit.k_hat[i]:.5f} vs {lin.k_hat:.5f}, "
              f"α̂ {fit.alpha_hat[i]:.5f} vs {lin.alpha_hat:.5f}")
        assert l2 < 1e-2
        assert fit.k_hat[i] == pytest.approx(lin.k_hat, rel=0.01)
        assert fit.alpha_hat[i] == pytest.approx(lin.alpha_hat, rel=0.03)
