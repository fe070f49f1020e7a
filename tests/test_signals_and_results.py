"""Float64 capture, lock-in and the fit window on synthetic signals; HDF5 results refuse bad files."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from analysis.chain_fit import ContinuousDriveFit, WaveFit
from analysis.results import IncompleteResult, load_run, write_run
from analysis.signals import ChainSignal, lockin, read_dump_positions
from analysis.theory import q_hat_lattice


def write_dump(path, steps, x):
    with open(path, "w") as fh:
        for step, row in zip(steps, x):
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(row)}\n")
            fh.write("ITEM: BOX BOUNDS ff ff ff\n-1 400\n-1 1\n-1 1\nITEM: ATOMS id type x y z\n")
            for i, xi in enumerate(row, 1):
                fh.write(f"{i} 1 {xi:.17g} 0 0\n")


def test_dump_reader_round_trips_doubles_exactly(tmp_path):
    rng = np.random.default_rng(1)
    x = np.arange(300) * 0.9 + 1e-9 * rng.standard_normal((5, 300))
    write_dump(tmp_path / "d.dump", [0, 10, 20, 30, 40], x)
    steps, ids, back = read_dump_positions(tmp_path / "d.dump")
    assert steps.tolist() == [0, 10, 20, 30, 40] and ids.tolist() == list(range(1, 301))
    assert np.array_equal(back, x)  # bit-for-bit
    # Why float64: in float32 a 1e-9 d displacement at x ≈ 270 d is below the spacing of floats.
    u32 = (x.astype(np.float32) - x[0].astype(np.float32))[1:, -1]
    assert np.all(np.abs(u32 - (x - x[0])[1:, -1]) > 0.5 * np.abs((x - x[0])[1:, -1]).min()) or np.all(u32 == 0)


def test_truncated_dump_is_detected(tmp_path):
    write_dump(tmp_path / "d.dump", [0, 10], np.zeros((2, 50)))
    text = (tmp_path / "d.dump").read_text().splitlines()
    (tmp_path / "d.dump").write_text("\n".join(text[:-10]) + "\n")
    with pytest.raises(ValueError, match="truncated"):
        read_dump_positions(tmp_path / "d.dump")


def test_lockin_recovers_amplitude_and_ignores_drift():
    w = 0.7
    t = np.arange(4 * 32) * (2 * np.pi / w) / 32
    z = np.array([1e-4 * np.exp(0.3j), 2e-7 * np.exp(-1.1j)])
    u = np.real(z[None, :] * np.exp(-1j * w * t)[:, None]) + 3e-6 + 1e-8 * t[:, None]
    res = lockin(t, u, w)
    np.testing.assert_allclose(res.amplitude, z, rtol=1e-10)
    assert np.all(res.residual_rms < 1e-18)


def synthetic_chain(omega, gamma, n=200, front=None, noise=0.0, seed=0):
    """An exact lattice wave A e^{iq̂j} sampled over 4 whole periods, optionally cut by a front."""
    q = complex(q_hat_lattice(omega, gamma))
    period = 2 * np.pi / omega
    t = 50 * period + np.arange(4 * 32 + 1) * period / 32
    j = np.arange(n)
    u = np.real(1e-4 * np.exp(1j * q * j)[None, :] * np.exp(-1j * omega * t)[:, None])
    if front is not None:  # grains beyond the front only start moving halfway through the window
        late = j >= front
        u[: len(t) // 2, late] = 0.0
    u = u + noise * np.random.default_rng(seed).standard_normal(u.shape)
    return ChainSignal(time=t, displacement=u, x0=j * 0.9, spacing=0.9, omega_hat=omega, gamma_hat=gamma,
                       mode="continuous", duration=float(n - 1)), q


def test_continuous_fit_recovers_exact_wave_and_stops_at_noise_floor():
    sig, q = synthetic_chain(0.5, 1.0, noise=1e-13)
    fit = ContinuousDriveFit(sig).run().results
    assert fit.status == "ok"
    # Noise-free part of the signal: the fit is exact to ~1e-7 relative.
    assert fit.k_hat == pytest.approx(q.real, rel=1e-6)
    assert fit.alpha_hat == pytest.approx(q.imag, rel=1e-6)
    # The window ends where the amplitude meets the noise floor (SNR 1e4 at 1e-13 noise).
    amp_end = 1e-4 * math.exp(-q.imag * fit.j_last)
    assert 1e-10 < amp_end < 1e-7


def test_continuous_fit_excludes_the_unsteady_front():
    sig, q = synthetic_chain(0.5, 0.1, front=120)
    fit = ContinuousDriveFit(sig).run().results
    assert fit.j_last == 119
    assert fit.k_hat == pytest.approx(q.real, rel=1e-9)


def test_too_few_grains_gives_no_number():
    sig, _ = synthetic_chain(0.5, 0.1, front=5)
    fit = ContinuousDriveFit(sig).run().results
    assert fit.status.startswith("only") and math.isnan(fit.k_hat)


def _write(path):
    sig, q = synthetic_chain(0.5, 1.0)
    fit = ContinuousDriveFit(sig).run().results
    params = {"run_id": "x", "mode": "continuous", "omega_hat": 0.5, "gamma_hat": 1.0, "n_grains": 200}
    write_run(path, signal=sig, fit=fit, parameters=params, plan={"dt_hat": 0.01, "integrator_error": 0.0},
              deck_text="# deck", theory={"k_hat_lattice": q.real}, run_info={}, prov={"git_commit": "abc"})
    return fit


def test_result_round_trip(tmp_path):
    fit = _write(tmp_path / "r.h5")
    back = load_run(tmp_path / "r.h5")
    assert back.fit["k_hat"] == fit.k_hat and back.deck == "# deck"
    assert back.signal().displacement.dtype == np.float64
    assert set(WaveFit().scalars()) <= set(back.fit)


def test_incomplete_truncated_or_corrupt_results_are_refused(tmp_path):
    _write(tmp_path / "r.h5")
    with h5py.File(tmp_path / "r.h5", "a") as h5:
        h5.attrs["complete"] = False
    with pytest.raises(IncompleteResult, match="not a complete"):
        load_run(tmp_path / "r.h5")
    _write(tmp_path / "t.h5")
    data = (tmp_path / "t.h5").read_bytes()
    (tmp_path / "t.h5").write_bytes(data[: len(data) // 2])
    with pytest.raises(IncompleteResult):
        load_run(tmp_path / "t.h5")
    (tmp_path / "g.h5").write_bytes(b"garbage" * 100)
    with pytest.raises(IncompleteResult):
        load_run(tmp_path / "g.h5")
    with pytest.raises(IncompleteResult):
        load_run(tmp_path / "missing.h5")
