"""The ensemble-coherent wave (analysis.coherent, docs/waves.md "The ensemble-coherent wave"): the
average over seeds, its window, its jackknife errors, the reliability criterion without an absolute
α̂ floor, and a tiny linear-engine sweep writing waves_coherent.csv through Snakemake."""

from __future__ import annotations

import math
import os
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

from tests.conftest import PROJECT, SNAKEMAKE
from tests.test_waves import TINY_WAVES

from analysis.coherent import (COHERENT_DOMINANCE, WAVES_COHERENT_COLUMNS, coherent_wave, ensemble_fit,
                               ensemble_profile, extinction, phase_extent, slab_profile, tracked_phase)
from analysis.results import load_waves_run
from analysis.waves import MAX_ALPHA_REL_ERR, reliability

K, ALPHA = 0.4, 0.05
EDGES = np.arange(0.0, 60.0 + 1e-9, 1.0)


def _grains(rng, n=1800, length=60.0):
    return np.sort(rng.uniform(0.0, length, n))


def _plane_wave(x, k=K, alpha=ALPHA):
    return np.exp((1j * k - alpha) * x)


def test_coherent_average_of_identical_realisations_is_each_one():
    """Three copies of one disordered field: ⟨Z⟩ is that field's own cross-section mean slab by slab,
    the incoherent remainder is zero (so the window is every slab), the fit is the single field's and
    the jackknife over the copies has nothing to resample (error 0)."""
    rng = np.random.default_rng(2)
    x = _grains(rng)
    z = _plane_wave(x) * (1 + 0.3 * rng.standard_normal(len(x))) * np.exp(0.5j * rng.uniform(-1, 1, len(x)))
    mask = np.ones(len(x), bool)
    one = slab_profile(x, z, mask, EDGES)
    three = [one, one, one]
    profile = ensemble_profile(three)
    np.testing.assert_allclose(profile["amplitude"], one.u_sum / one.count, rtol=1e-13)
    np.testing.assert_allclose(profile["total_intensity"], one.intensity_sum / one.count, rtol=1e-13)
    np.testing.assert_allclose(profile["incoherent_of_mean"], 0.0, atol=1e-25)
    wave = coherent_wave(three, EDGES, 0.5)
    single = ensemble_fit([one], 0.5, 1.0)
    assert wave.coherent_slabs == wave.slabs_available == len(EDGES) - 1
    assert wave.alpha_hat == pytest.approx(single.alpha_hat, rel=1e-12)
    assert wave.k_hat == pytest.approx(single.k_hat, rel=1e-12)
    assert wave.alpha_hat_err == pytest.approx(0.0, abs=1e-12) and wave.k_hat_err == pytest.approx(0.0, abs=1e-12)


def test_jackknife_error_of_a_known_spread():
    """100 packings whose waves differ in α̂ (one ensemble) or in k̂ (another) with known standard
    deviations σ_α, σ_k: the ensemble's α̂, k̂ scatter from one draw of packings to the next by σ/√n,
    and the jackknife error must give that within 20 %.  (One ensemble spread in both would not do:
    the k̂ spread dephases the mean, ⟨e^{ik̂x}⟩ ∝ e^{−σ_k²x²/2}, so its α̂ also carries the sample's
    k̂ variance — real, but not a known spread.)"""
    rng = np.random.default_rng(11)
    n, sigma_alpha, sigma_k = 100, 0.004, 0.005
    x = _grains(rng, 600)
    mask = np.ones(len(x), bool)
    alphas = ALPHA + sigma_alpha * rng.standard_normal(n)
    ks = K + sigma_k * rng.standard_normal(n)
    by_alpha = coherent_wave([slab_profile(x, _plane_wave(x, K, a), mask, EDGES) for a in alphas], EDGES, 0.5)
    by_k = coherent_wave([slab_profile(x, _plane_wave(x, k, ALPHA), mask, EDGES) for k in ks], EDGES, 0.5)
    print(f"α̂ err {by_alpha.alpha_hat_err:.4g} (expected {sigma_alpha / math.sqrt(n):.4g}), "
          f"k̂ err {by_k.k_hat_err:.4g} (expected {sigma_k / math.sqrt(n):.4g})")
    for wave in (by_alpha, by_k):  # this spread never stops the coherent wave here
        assert wave.coherent_slabs == wave.slabs_available == len(EDGES) - 1
    assert by_alpha.alpha_hat_err == pytest.approx(sigma_alpha / math.sqrt(n), rel=0.2)
    assert by_k.k_hat_err == pytest.approx(sigma_k / math.sqrt(n), rel=0.2)
    # against this draw's own spread (16 % above σ_α for α̂ here) the jackknife is closer still
    assert by_alpha.alpha_hat_err == pytest.approx(alphas.std(ddof=1) / math.sqrt(n), rel=0.05)
    assert by_k.k_hat_err == pytest.approx(ks.std(ddof=1) / math.sqrt(n), rel=0.05)
    assert by_alpha.alpha_hat == pytest.approx(ALPHA, abs=3 * sigma_alpha / math.sqrt(n) + 1e-3)
    assert by_k.k_hat == pytest.approx(K, abs=3 * sigma_k / math.sqrt(n))


def test_window_stops_where_an_incoherent_floor_takes_over():
    """Every packing carries the same decaying coherent wave plus its own random field of constant
    rms η per slab (the incoherent floor).  The remainder of the n-seed mean is η²/n, so the
    coherent intensity e^{−2α̂x} stops dominating it by ``COHERENT_DOMINANCE`` at
    x* = ln(n/(D η²))/(2α̂); the window must end there (within 5 d: the remainder is estimated from
    n = 20 seeds, and pooling ``COHERENT_POOL_SLABS`` slabs moves the end ~1 d earlier), and without
    the floor it runs to the end."""
    rng = np.random.default_rng(5)
    n, eta, alpha = 20, 1.0e-3, 0.1
    edges = np.arange(0.0, 150.0 + 1e-9, 1.0)
    x = _grains(rng, 3000, 150.0)
    mask = np.ones(len(x), bool)
    slab = np.floor(x).astype(int)
    clean = _plane_wave(x, K, alpha)
    noisy = []
    for _ in range(n):
        floor = eta * (rng.standard_normal(150) + 1j * rng.standard_normal(150)) / math.sqrt(2)
        noisy.append(slab_profile(x, clean + floor[slab], mask, edges))
    x_star = math.log(n / (COHERENT_DOMINANCE * eta ** 2)) / (2 * alpha)
    wave = coherent_wave(noisy, edges, 0.5)
    print(f"window [{wave.fit_x_min}, {wave.fit_x_max}) against x* = {x_star:.2f}; α̂ = {wave.alpha_hat:.5f} ± "
          f"{wave.alpha_hat_err:.2g}, k̂ = {wave.k_hat:.5f} ± {wave.k_hat_err:.2g}, {wave.reason}")
    assert abs(wave.fit_x_max - x_star) < 5.0
    assert wave.alpha_hat == pytest.approx(alpha, abs=5 * wave.alpha_hat_err + 1e-3)
    assert wave.k_hat == pytest.approx(K, abs=5 * wave.k_hat_err + 1e-3)
    assert wave.reliable, wave.reason
    free = coherent_wave([slab_profile(x, clean, mask, edges)] * 3, edges, 0.5)
    assert free.fit_x_max == pytest.approx(150.0)


def test_a_short_wave_is_followed_slab_by_slab():
    """k̂ = 2.3 per d between 1 d slabs: every raw phase step is 2.3 rad, beyond a fixed π/2 step rule,
    yet the wave is sampled below Nyquist (k̂w < π).  With a per-slab phase jitter of up to ±0.6 rad
    (the same in every copy: a coherent field measured with noise) some raw steps pass π and the
    usual unwrapping takes the wrong turn; following the wave (each phase within π of the prediction)
    does not, recovers k̂, and the point is reliable: after the fitted wave is taken out neighbouring
    slabs differ by ≤ 1.2 rad < π/2.  A wave at k̂w > π would alias, which no unwrapping can undo."""
    rng = np.random.default_rng(8)
    x = _grains(rng, 2400)
    mask = np.ones(len(x), bool)
    k_short = 2.3
    slab = np.floor(x).astype(int)
    jitter = np.exp(1j * rng.uniform(-0.6, 0.6, size=len(EDGES)))
    profile = slab_profile(x, _plane_wave(x, k_short, ALPHA) * jitter[slab], mask, EDGES)
    xs, values = profile.x_sum / profile.count, profile.u_sum / profile.count
    raw = np.abs(_wrapped_steps(values))
    assert np.median(raw) > math.pi / 2  # the fixed step rule refuses this wave (most steps pass π/2)
    naive = np.unwrap(np.angle(values))
    naive_k = np.polyfit(xs, naive, 1)[0]
    assert abs(naive_k - k_short) > 0.05, naive_k  # the usual unwrapping lost turns
    phase, deviation = tracked_phase(xs, values)
    assert deviation.max() < math.pi / 2
    wave = coherent_wave([profile] * 3, EDGES, 1.5)
    print(f"k̂: followed {wave.k_hat:.5f}, usual unwrapping {naive_k:.4f}; largest step after the wave "
          f"is taken out {wave.max_phase_step:.3f} rad")
    # the jitter (σ = 0.35 rad per slab, 60 slabs) moves the fitted slope by ~0.35·√(12/60³) ≈ 3e-3
    assert wave.k_hat == pytest.approx(k_short, abs=0.01)
    assert wave.window_end == "common slabs" and wave.coherent_slabs == len(EDGES) - 1
    assert wave.reliable, wave.reason


def _wrapped_steps(values):
    return np.angle(values[1:] / values[:-1])


def test_window_ends_where_the_phase_is_lost():
    """The coherent wave of identical copies (no incoherent remainder, so the intensity never ends the
    window) whose phase is scrambled from x = 40 d on: the window must end at the first slab the
    tracker cannot follow (within 8 slabs of 40 d: each scrambled slab lies within π/2 of the
    prediction with probability ½), say so (``window_end``), and fit the clean part exactly."""
    rng = np.random.default_rng(3)
    x = _grains(rng, 2400)
    mask = np.ones(len(x), bool)
    z = _plane_wave(x, 1.1, ALPHA)
    slab = np.floor(x).astype(int)
    scramble = np.exp(2j * math.pi * rng.uniform(size=len(EDGES)))
    z = np.where(x >= 40.0, z * scramble[slab], z)
    wave = coherent_wave([slab_profile(x, z, mask, EDGES)] * 3, EDGES, 0.8)
    print(f"window [{wave.fit_x_min}, {wave.fit_x_max}), ended by {wave.window_end}: k̂ = {wave.k_hat:.6f}")
    assert wave.window_end == "phase"
    assert 40.0 <= wave.fit_x_max <= 48.0
    assert wave.k_hat == pytest.approx(1.1, rel=2e-3) and wave.reliable, wave.reason
    assert phase_extent(*(lambda p: (p["x"], p["amplitude"]))(ensemble_profile([slab_profile(x, z, mask, EDGES)]))) \
        == wave.coherent_slabs


def test_typical_decay_is_the_mean_log_amplitude():
    """⟨ln|Z|⟩ decays at the mean of the packings' rates even where ⟨Z⟩ does not: packings with
    random phases at equal rates have no coherent wave, yet ξ̂ = 1/α̂_typical."""
    rng = np.random.default_rng(4)
    x = _grains(rng, 600)
    mask = np.ones(len(x), bool)
    profiles = [slab_profile(x, _plane_wave(x) * np.exp(1j * rng.uniform(0, 2 * np.pi)), mask, EDGES)
                for _ in range(8)]
    wave = coherent_wave(profiles, EDGES, 0.5)
    assert wave.alpha_typical == pytest.approx(ALPHA, rel=1e-9)
    assert wave.xi_hat == pytest.approx(1 / ALPHA, rel=1e-9)


def test_reliability_has_no_absolute_alpha_floor():
    """The one criterion (analysis.waves.reliability): relative errors ≤ 10 % (α̂), ≤ 5 % (k̂), and a
    window of one wavelength or three decay lengths, whichever is shorter.  A small α̂ measured to
    1 % is reliable; one with a 30 % error is not (the former 0.002 floor passed it)."""
    assert reliability(0.5, 0.005, 0.001, 1.0e-5, 40.0, 40, 0.3) == "ok"
    floor_passed = reliability(0.5, 0.005, 0.005, 0.0015, 40.0, 40, 0.3)
    assert floor_passed.startswith("α̂") and "relative error" in floor_passed
    assert reliability(0.5, 0.005, 0.2, 0.2 * MAX_ALPHA_REL_ERR, 40.0, 40, 0.3) == "ok"
    assert reliability(0.5, 0.005, 0.2, 0.21 * MAX_ALPHA_REL_ERR, 40.0, 40, 0.3).startswith("α̂")
    assert reliability(0.5, 0.03, 0.2, 0.001, 40.0, 40, 0.3).startswith("k̂")
    # one wavelength is 12.6 d, three decay lengths 15 d: 12 d is too short, 13 d enough
    assert reliability(0.5, 0.005, 0.2, 0.001, 12.0, 12, 0.3).startswith("window")
    assert reliability(0.5, 0.005, 0.2, 0.001, 13.0, 13, 0.3) == "ok"
    # a strongly damped wave: three decay lengths (3 d) are shorter than its wavelength (12.6 d)
    assert reliability(0.5, 0.005, 1.0, 0.01, 5.0, 5, 0.3) == "ok"
    assert reliability(0.5, 0.005, 0.2, 0.001, 40.0, 40, 2.0).startswith("phase step")
    assert reliability(0.5, 0.005, -0.2, 0.001, 40.0, 40, 0.3).startswith("α̂")


def test_extinction_is_the_zero_damping_intercept():
    gamma = np.array([0.1, 0.3, 1.0])
    a0, b = 0.02, 0.15
    alpha0, err = extinction(gamma, a0 + b * gamma, np.full(3, 1e-3))
    assert alpha0 == pytest.approx(a0, rel=1e-12) and 0 < err < 2e-3
    assert math.isnan(extinction(gamma[:1], gamma[:1], np.full(1, 1e-3))[0])  # one γ̂ gives no line


# ------------------------------------------------------------------ a tiny sweep through Snakemake
TINY_COHERENT = (TINY_WAVES.replace("name: tinywaves", "name: tinycoherent")
                 .replace("system: waves", "system: waves\nengine: linear").replace("seed: [1]", "seed: [1, 2, 3]"))


@pytest.mark.lammps
def test_tiny_linear_sweep_writes_waves_coherent(tmp_path):
    """Three 240-disc packings (LAMMPS), one linear solve each, the aggregate: waves_coherent.csv has
    the point with its three seeds, jackknife errors and a window inside every seed's; its profile's
    ⟨Z⟩ is the pooled mean of the three run files' grains."""
    work = tmp_path / "wf"
    work.mkdir()
    for part in ("Snakefile", "workflow", "scripts", "lammps_inputs", "config", "data"):
        src = PROJECT / part
        (shutil.copytree if src.is_dir() else shutil.copy)(src, work / part)
    (work / "tiny.yaml").write_text(TINY_COHERENT)
    env = {**os.environ, "PYTHONPATH": str(PROJECT)}
    proc = subprocess.run(SNAKEMAKE + ["--cores", "2", "--configfile", "tiny.yaml"], cwd=work, env=env,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    folder = work / "results" / "tinycoherent"
    table = pd.read_csv(folder / "waves_coherent.csv")
    summary = pd.read_csv(folder / "summary.csv")
    print(table.T.to_string())
    print(summary[["seed", "k_hat", "k_hat_err", "alpha_hat", "alpha_hat_err", "fit_x_min", "fit_x_max", "reliable",
                   "reliability"]].to_string())
    assert list(table.columns) == WAVES_COHERENT_COLUMNS and len(table) == 1
    row = table.iloc[0]
    assert row["n_seeds"] == 3 and row["seeds"] == "1 2 3" and row["engine"] == "linear"
    for key in ("alpha_hat", "alpha_hat_err", "k_hat", "k_hat_err", "c_hat", "xi_hat"):
        assert np.isfinite(row[key]) and row[key] > 0, (key, row[key])
    assert row["fit_x_max"] > row["fit_x_min"] and row["n_slabs"] >= 3
    assert row["reliable"] == (row["reason"] == "ok")
    assert len(summary) == 3  # the per-seed rows keep their own flags
    profiles = pd.read_csv(folder / "waves_coherent_profiles.csv")
    first = profiles.iloc[0]
    total, count = 0j, 0
    for seed in (1, 2, 3):
        run = load_waves_run(next((folder / "waves").glob(f"d2_p0.01_s{seed}_*")) / "linear.h5")
        g = run.grains()
        x = g["x0"] - run.plan["packing_x_left"]
        use = (g["walls"] == 0) & ~g["rattler"].astype(bool) & (x >= first["x_lo"]) & (x < first["x_lo"] + 1.0)
        total += g["amplitude"][use].sum()
        count += int(use.sum())
    assert count == first["count"]
    assert complex(first["amplitude_real"], first["amplitude_imag"]) == pytest.approx(total / count, rel=1e-9)
