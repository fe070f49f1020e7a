"""Grain motion in time (analysis.grain_motion): the step-by-step integrator of the linearised
wall-driven packing, its spectrum, and the start-up transient ringing in the closed channel's
longitudinal modes (the low-frequency envelope of the thesis's Fig. 5.1, docs/waves.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.grain_motion import (channel_modes, envelope_modulation, motion_spectrum, period_lockin,
                                   simulate_driven, spectral_peaks, wall_displacement)
from analysis.linear_response import LinearSystem, chain_system, driven_response


def test_wall_displacement_is_the_decks_drive():
    t = np.linspace(0.0, 30.0, 301)
    u = wall_displacement(t, 1.0, ramp_periods=2, amplitude=2.0)
    t_ramp = 4 * math.pi
    expected = 2.0 * np.where(t < t_ramp, np.sin(math.pi * t / (2 * t_ramp)) ** 2, 1.0) * np.sin(t)
    assert np.allclose(u, expected, atol=1e-15)
    assert np.allclose(wall_displacement(t, 1.0, 0), np.sin(t))


def test_integrator_reaches_the_time_discrete_steady_state():
    """A damped chain (the thesis's, as a packing) with an absorbing layer: after the start-up has decayed, the last period's
    lock-in equals the time-discrete steady state (driven_response with the same Δt̂), whose
    recursion the integrator runs.  The slowest transient, the lowest cavity mode, decays at
    least as e^{−γ̂ω̂₁²t̂/2} (the absorber only adds to it): ω̂₁ = 2 sin(π/42) = 0.150 here, so after
    t̂ = 400·2π it is below e^{−28}; what is left is round-off (measured 3e-14).  1e-5 is far above
    both and far below any slip of the recursion (a dashpot on the wrong velocity shows at 1e-2)."""
    system = chain_system(22)
    omega, gamma, dt = 1.0, 1.0, 2 * math.pi / 200
    eta = np.where((system.positions[:, 0] > 12.0) & (system.walls == 0), 0.5, 0.0)
    n_steps = 200 * 400
    grains = np.flatnonzero(system.walls == 0)[::3]
    motion = simulate_driven(system, omega, gamma, dt, n_steps, ramp_periods=2, eta=eta, grains=grains,
                             record_every=5)
    lock = period_lockin(motion.time, motion.displacement, omega)
    steady = 1j * driven_response(system, omega, gamma, dt_hat=dt, eta=eta).x_amplitude[grains]
    err = np.linalg.norm(lock.amplitude[-1] - steady) / np.linalg.norm(steady)
    print(f"last period vs time-discrete steady state: relative L2 {err:.2e}")
    assert err < 1e-5


def test_transient_rings_in_the_lowest_cavity_mode():
    """The thesis's set-up on a small channel: abrupt start, no absorber, light damping.  Long after
    the drive's own wave has decayed into the channel, the strongest line below ω̂/2 of a deep
    grain's motion is the closed channel's first longitudinal mode, for the chain the fixed–fixed
    lattice's exact ω̂₁ = 2 sin(π/(2(n+1))) (n free grains).  channel_modes finds it
    to round-off; the spectral peak (Hann window, 8× zero padding) lies within a quarter of the
    record's resolution 2π/T of it (the padded main lobe's maximum sits on the line up to the leakage
    of the neighbouring lines; measured 0.008 resolutions)."""
    n_grains = 26
    system = chain_system(n_grains)
    exact = 2.0 * math.sin(math.pi / (2 * (n_grains - 1)))
    modes = channel_modes(system, n_modes=12)
    assert modes.longitudinal_frequency(1) == pytest.approx(exact, rel=1e-9)
    assert modes.longitudinal[:, 0].max() > 0.99  # the profile sin(πξ) is one mode
    omega, gamma = 1.2, 0.3
    dt = 2 * math.pi / omega / 120
    n_steps = 120 * 150
    deep = np.array([int(0.6 * n_grains)])
    motion = simulate_driven(system, omega, gamma, dt, n_steps, ramp_periods=0, grains=deep, record_every=4)
    spec = motion_spectrum(motion.time, motion.displacement, t_min=0.3 * motion.time[-1])
    peaks, _ = spectral_peaks(spec, omega_max=0.5 * omega)
    print(f"peak {peaks[0]:.6f}, mode {exact:.6f}, resolution {spec.resolution:.4f}")
    assert abs(peaks[0] - exact) < 0.25 * spec.resolution
    # the same drive started with the deck's sin² ramp: the low line is gone (ramp spectrum ∝ (ω̂T_r)^-3)
    ramped = simulate_driven(system, omega, gamma, dt, n_steps, ramp_periods=3, grains=deep, record_every=4)
    spec_r = motion_spectrum(ramped.time, ramped.displacement, t_min=0.3 * ramped.time[-1])
    line = lambda s: float(np.interp(exact, s.omega_hat, s.amplitude[:, 0]))  # noqa: E731
    print(f"line at ω̂₁: abrupt {line(spec):.3e}, ramp 3 {line(spec_r):.3e}")
    assert line(spec_r) < 0.05 * line(spec)
    lock_a = period_lockin(motion.time, motion.displacement, omega)
    lock_r = period_lockin(ramped.time, ramped.displacement, omega)
    half = 0.5 * motion.time[-1]
    assert envelope_modulation(lock_r, half)[1, 0] < 0.05 * envelope_modulation(lock_a, half)[1, 0]


def test_spectrum_scaling_and_checks():
    t = np.arange(4096) * 0.05
    u = 0.3 * np.cos(1.7 * t) + 0.01 * np.cos(0.4 * t)
    spec = motion_spectrum(t, u)
    w, a = spectral_peaks(spec, n_peaks=2)
    assert w == pytest.approx([1.7, 0.4], abs=0.1 * spec.resolution)
    assert a == pytest.approx([0.3, 0.01], rel=0.02)  # Hann coherent gain; padding scallop < 2 %
    with pytest.raises(ValueError, match="uniform"):
        motion_spectrum(np.r_[t[:10], t[11:20]], u[:19])
    with pytest.raises(ValueError, match="whole periods"):
        period_lockin(t, u, 1.7)


@pytest.mark.lammps
def test_packing_transient_rings_in_its_longitudinal_cavity_modes(tmp_path):
    """A 600-disc 2D packing in the thesis geometry (W = 10, a ≈ 54 d closed channel), the thesis's
    abrupt start, no absorber, γ̂ = 0.1.

    * The channel's first longitudinal mode (channel_modes) sits at πc_L/L, c_L the independent
      quasi-static speed of analysis.elastic: within 5 % (the static c_L and the modes' plane-wave
      speed differ by 0.9–2.5 % per packing, docs/waves.md; L between the walls' innermost centres
      is uncertain by about half a large diameter, 1.3 % here; measured 1 % on a 2000-disc packing).
    * Long after the drive's own wave has decayed, the strongest line below ω̂/2 of a deep grain's
      motion is one of the channel's first three longitudinal modes, within a quarter of the record's
      resolution 2π/T (the lattice test's criterion; Kelvin–Voigt damps these modes only at
      γ̂ω̂²/2 ≈ 1e-4–1e-3, so they ring through the record).
    * The deck's sin² ramp of 3 periods lowers that line by more than 10× (the ramp's spectrum at
      ω̂_n ≪ ω̂ falls as (ω̂T_r)^-3; measured 38× on the 2000-disc packing)."""
    from analysis.elastic import longitudinal_modulus
    from analysis.results import load_packing
    from grainsound.packing.jobs import run_packing_job
    from grainsound.packing.spec import PackingRun
    from tests.conftest import PACKING_TEMPLATES

    spec = PackingRun(name="t", dimension=2, n_grains=600, pressure_target=1e-2, seed=3)
    run_packing_job(spec.as_dict(), tmp_path / "packing.h5", tmp_path / "packing.data", tmp_path / "log.lammps",
                    PACKING_TEMPLATES, progress=lambda message: None)
    system = LinearSystem.from_packing(load_packing(tmp_path / "packing.h5"))
    modes = channel_modes(system, n_modes=40, n_profiles=3)
    c_l = longitudinal_modulus(system, wall_skip=2.0).c_longitudinal
    predicted = math.pi * c_l / modes.length
    first = modes.longitudinal_frequency(1)
    print(f"first longitudinal mode {first:.5f}, πc_L/L {predicted:.5f} (L = {modes.length:.2f} d)")
    assert first == pytest.approx(predicted, rel=0.05)
    x = system.positions[:, 0]
    ok = (system.walls == 0) & ~system.rattler & ~system.isolated
    x_left = x[system.walls == -1].max()
    deep = np.array([int(np.argmin(np.where(ok, np.abs(x - x_left - 0.6 * modes.length), np.inf)))])
    omega, gamma, dt = 0.5, 0.1, 2 * math.pi / 0.5 / 144
    n_steps = 144 * 120
    spectra = {}
    for ramp in (0, 3):
        motion = simulate_driven(system, omega, gamma, dt, n_steps, ramp_periods=ramp, grains=deep, record_every=4)
        spectra[ramp] = motion_spectrum(motion.time, motion.displacement, t_min=0.3 * motion.time[-1])
    spec0 = spectra[0]
    peaks, _ = spectral_peaks(spec0, omega_max=0.5 * omega)
    cavity = np.array([modes.longitudinal_frequency(n) for n in (1, 2, 3)])
    nearest = cavity[np.argmin(np.abs(cavity - peaks[0]))]
    print(f"strongest low line {peaks[0]:.5f}; cavity modes {np.round(cavity, 5)}; resolution {spec0.resolution:.4f}")
    assert abs(peaks[0] - nearest) < 0.25 * spec0.resolution
    line = [float(np.interp(nearest, s.omega_hat, s.amplitude[:, 0])) for s in (spectra[0], spectra[3])]
    print(f"line: abrupt {line[0]:.3e}, ramp 3 {line[1]:.3e}")
    assert line[1] < 0.1 * line[0]
