"""The spatial modulation of an amplitude profile (analysis.waves.amplitude_modulation, the thesis's
Fig. 5.2) and the field's wavenumber spectrum (analysis.waves.wavenumber_spectrum): exact synthetic
profiles and the closed chain, whose reflection from the fixed wall is known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.linear_response import AbsorbingLayer, chain_system, driven_response, layer_reflection_estimate
from analysis.theory import q_hat_lattice
from analysis.waves import amplitude_modulation, wavenumber_spectrum

X = np.arange(0.0, 200.0, 0.5)  # slab centres, d_small


def test_a_wave_and_its_reflection_modulate_at_twice_k():
    """Z = e^{iqx} + r e^{iq(2L−x)}: ln|Z| = −α̂x + ln|1 + ε|, ε = r e^{2iq(L−x)}.  The first-order
    term Re ε is the fitted model exactly (wavenumber 2k̂, depth growing as e^{2α̂x}); the rest, the
    harmonics −Re ε²/2 + … at 4k̂, 6k̂, is what biases the fit, through the window's ends.  Measured
    over the windows below for |r| = 0.5: 0.07–0.09 % on 2k̂ (0.03–0.04 resolutions) and 2.4–3.3 %
    on β; 0.2 % (< 0.1 resolution) and 5 % hold that with margin and are far below any confusion
    with a neighbouring line (a resolution is 2–9 % of 2k̂ here)."""
    k, alpha, length, r = 0.7, 0.02, 200.0, -0.5
    q = k + 1j * alpha
    z = np.exp(1j * q * X) + r * np.exp(1j * q * (2 * length - X))
    for lo in (0.0, 100.0, 150.0):
        keep = X >= lo
        m = amplitude_modulation(X[keep], z[keep])
        assert m.wavenumber == pytest.approx(2 * k, rel=2e-3), lo
        assert abs(m.wavenumber - 2 * k) < 0.1 * m.resolution
        assert m.growth == pytest.approx(2 * alpha, rel=0.05), lo
        # the depth at the window's end is the first-order |ε| = |r| e^{−2α̂(L−x)} there; the
        # harmonics and the line refit move it by O(|ε|²/2) of the sinusoid: 10 % of |r|
        assert m.depth_at(m.x_max) == pytest.approx(abs(r) * math.exp(-2 * alpha * (length - m.x_max)), rel=0.1)
        assert m.explained > 0.95
        assert m.slope == pytest.approx(-alpha, rel=0.05)
        assert m.false_alarm < 1e-12  # a line 5–100 × its periodogram's median


def test_two_beating_waves_modulate_at_their_difference():
    """Two forward waves e^{iq₁x} + b e^{iq₂x}: ε = b e^{i(q₂−q₁)x}, wavenumber |k̂₁ − k̂₂|, depth
    changing as e^{(α̂₁−α̂₂)x}.  |b| = 0.3: the harmonic misfit is |b|²/2 as above; measured 0.13 %
    on Δk̂ (Δk̂ = 0.2 is 6 resolutions), so 0.5 % (0.02 resolutions) holds it."""
    q1, q2, b = 0.7 + 0.02j, 0.5 + 0.03j, 0.3
    z = np.exp(1j * q1 * X) + b * np.exp(1j * q2 * X)
    m = amplitude_modulation(X, z)
    assert m.wavenumber == pytest.approx(q1.real - q2.real, rel=5e-3)
    assert m.growth == pytest.approx(q1.imag - q2.imag, abs=0.1 * abs(q1.imag - q2.imag))
    # a reflection of the same waves would sit at 2k̂₁ = 1.4 or 2k̂₂ = 1.0, 2–4 × Δk̂ away
    assert abs(m.wavenumber - 2 * q2.real) > 10 * m.resolution


def test_a_single_decaying_wave_has_no_modulation():
    """Negative control: ln|e^{iqx}| is the straight line −α̂x, so the fitted depth is round-off
    (the lstsq on 400 points of O(1)…O(10) values: 1e-12 is 10⁴ × machine ε times the scale)."""
    z = np.exp(1j * (0.7 + 0.02j) * X)
    m = amplitude_modulation(X, z)
    assert m.depth < 1e-12
    assert m.residual_rms < 1e-12
    assert m.slope == pytest.approx(-0.02, rel=1e-10)


def test_noise_gives_an_error_that_covers_the_truth():
    """A modulation of depth 0.1 at k = 1.1 in white noise σ = 0.1 on ln|Z| (fixed seed): the
    fitted k is within 4 of its standard errors (the errors are the white-residual covariance,
    exact for this noise; 4σ fails by chance with probability 6e-5)."""
    rng = np.random.default_rng(7)
    y = -0.03 * X + 0.1 * np.cos(1.1 * X + 0.4) + 0.1 * rng.standard_normal(len(X))
    m = amplitude_modulation(X, np.exp(y), growth=False)
    assert abs(m.wavenumber - 1.1) < 4 * m.wavenumber_err
    assert m.wavenumber_err < 0.1 * m.resolution  # the fit refines far below the grid
    assert m.depth == pytest.approx(0.1, abs=4 * 0.1 * math.sqrt(2 / len(X)))


def test_the_closed_chain_modulates_at_twice_the_lattice_wavenumber():
    """The thesis's chain (200 grains, spacing a = 0.9 d) with its far wall fixed: the steady state
    is exactly A e^{iq̂j} + B e^{−iq̂j} with q̂ the lattice's (analysis.theory.q_hat_lattice, an
    independent closed form), so the modulation is 2k̂/a per d.  The fixed wall reflects fully
    (|ε| → 1 at the wall), the harmonics are larger than above: measured 0.20 % over the whole chain,
    0.03 % up to a layer's entrance; 0.5 % holds both (0.1 resolution).  With a designed absorbing
    layer the depth in front of it falls by the layer's reflection over the cavity wall's, e^{−2α̂ℓ}
    having been lost over the layer length ℓ: layer_reflection_estimate gives the layer's (WKB, the
    sum of its two parts, whose phases it does not know) and the measured ratio must be below 3 × that
    (measured 0.86 and 0.80 of it; 3 × for the estimate's first order in the gradient) and far below 1."""
    a = 0.9
    for omega, gamma in ((0.5, 0.1), (0.3, 0.1)):
        system = chain_system(200)
        q = complex(q_hat_lattice(omega, gamma))
        k, alpha = q.real / a, q.imag / a
        bulk = system.walls == 0
        x = system.positions[:, 0]
        z = driven_response(system, omega, gamma).x_amplitude
        m = amplitude_modulation(x[bulk], z[bulk])
        assert m.wavenumber == pytest.approx(2 * k, rel=5e-3)
        assert m.growth == pytest.approx(2 * alpha, rel=0.15)  # measured 7–8 %: the wall's |ε| = 1
        layer = AbsorbingLayer.designed(system, omega, k, n_wavelengths=3.0)
        za = driven_response(system, omega, gamma, layer=layer).x_amplitude
        front = bulk & (x < layer.start_x)
        band = dict(k_min=2 * k - 0.1, k_max=2 * k + 0.1)
        cavity = amplitude_modulation(x[front], z[front], **band)
        absorbed = amplitude_modulation(x[front], za[front], **band)
        assert cavity.wavenumber == pytest.approx(2 * k, rel=5e-3)
        ell = layer.end_x - layer.start_x
        estimate = sum(layer_reflection_estimate(k * ell, layer.rate_max / omega)) / math.exp(-2 * alpha * ell)
        ratio = absorbed.depth / cavity.depth
        print(f"ω̂ = {omega}: k_m/2k̂ − 1 = {m.wavenumber / (2 * k) - 1:.2e}, depth ratio {ratio:.2e} "
              f"(estimate {estimate:.2e})")
        assert ratio < 3 * estimate < 0.05


def test_wavenumber_spectrum_finds_forward_and_backward_waves():
    """A forward wave and a weaker backward one on scattered positions: the decay-compensated
    spectrum peaks at +k̂ and −k̂ (within the 0.001 grid; the lobes are 2π/X = 0.03 wide), with the
    heights of the two waves at x_ref (the backward one is compensated with the forward's decay, so
    it is taken at its value where it is, at x_ref = 0 here both are 1 and 0.4)."""
    rng = np.random.default_rng(3)
    x = np.sort(rng.uniform(0.0, 200.0, 2000))
    k = 0.6
    z = np.exp(1j * k * x) + 0.4 * np.exp(-1j * k * x)  # no decay: both heights exact
    grid = np.arange(-1.0, 1.0, 0.001)
    spec = wavenumber_spectrum(x, z, grid)
    forward = grid[np.argmax(np.where(grid > 0, spec, 0))]
    backward = grid[np.argmax(np.where(grid < 0, spec, 0))]
    assert forward == pytest.approx(k, abs=1e-3)
    assert backward == pytest.approx(-k, abs=1e-3)
    # the other wave's sidelobe at the peak is O(1/(2kX)) = 4e-3 of its height
    assert spec.max() == pytest.approx(1.0, abs=0.01)
    assert spec[np.argmin(np.abs(grid + k))] == pytest.approx(0.4, abs=0.01)


def test_white_noise_is_not_taken_for_a_line():
    """Negative control of the false-alarm probability: ln|Z| a straight decay plus white noise
    (σ = 0.3, fixed seed).  Over 200 seeds 1.5 % of such profiles fall below 0.01 (the nominal 1 %,
    the Hann window's correlated bins) and the median is 0.40; this seed's is 0.32, with its largest
    bin 3.0 × the median and 3 % of the variance in the sinusoid (drawn values, so the test asks
    only > 0.01, < 4 and < 0.1), against < 1e-12 and > 0.95 for the reflection above."""
    rng = np.random.default_rng(0)
    m = amplitude_modulation(X, np.exp(-0.03 * X + 0.3 * rng.standard_normal(len(X))))
    assert m.false_alarm > 0.01
    assert m.peak_to_median < 4.0  # over the 200 seeds 3.0 ± 0.35, 99th percentile 3.8
    assert m.explained < 0.1
