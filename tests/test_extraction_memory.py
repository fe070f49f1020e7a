"""Extraction (docs/performance.md): the block-wise dump reader and lock-in are the plain ones to rounding, and the
lock-in extraction holds no second copy of the signal (speed: scripts/benchmarks/extraction.py)."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest

import analysis.signals as signals
from analysis.chain_fit import ContinuousDriveFit
from analysis.signals import ChainSignal, lockin, read_dump_positions
from tests.test_signals_and_results import write_dump


@pytest.mark.parametrize("block_lines", [7, 1000, 1 << 20])
def test_block_reader_is_exact_for_any_block_size(tmp_path, monkeypatch, block_lines):
    """Blocks that split frames (7 lines), a few frames per block, and one block: bit-for-bit the
    written doubles, and a truncated last frame is refused whichever block it falls in."""
    rng = np.random.default_rng(3)
    x = np.arange(40) * 0.9 + 1e-9 * rng.standard_normal((9, 40))
    write_dump(tmp_path / "d.dump", list(range(0, 90, 10)), x)
    monkeypatch.setattr(signals, "DUMP_BLOCK_LINES", block_lines)
    steps, ids, back = read_dump_positions(tmp_path / "d.dump")
    assert steps.tolist() == list(range(0, 90, 10)) and ids.tolist() == list(range(1, 41))
    assert np.array_equal(back, x)
    lines = (tmp_path / "d.dump").read_text().splitlines()
    (tmp_path / "t.dump").write_text("\n".join(lines[:-3]) + "\n")
    with pytest.raises(ValueError, match="truncated"):
        read_dump_positions(tmp_path / "t.dump")


def _reference_lockin(t, u, w):
    basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t), t - t.mean()])
    coef, *_ = np.linalg.lstsq(basis, u, rcond=None)
    return coef[0] + 1j * coef[1], np.sqrt(np.mean((u - basis @ coef) ** 2, axis=0))


def test_blockwise_lockin_is_the_least_squares_lockin():
    """Against np.linalg.lstsq on a decaying wave plus noise at the float64 floor (200 grains, more
    than three blocks).  Amplitudes: both solve the same well-conditioned 4-column problem, 1e-12
    relative.  Residual rms: it is ~1e-11 of the signal, so the rounding of the coefficients (1e-16
    of the signal) moves it by ~1e-5 relative; 1e-3 is far below what the SNR threshold (1e4)
    resolves."""
    rng = np.random.default_rng(1)
    w, j = 0.5, np.arange(200)
    t = 100.0 + np.arange(4 * 32) * (2 * math.pi / w / 32)
    u = (1e-4 * np.exp(-0.02 * j) * np.sin(w * t[:, None] - 0.3 * j) + 1e-9 * j * 1e-3
         + rng.normal(0, 1e-15, (len(t), len(j))))
    z_ref, r_ref = _reference_lockin(t, u, w)
    out = lockin(t, u, w)
    assert np.max(np.abs(out.amplitude - z_ref) / np.abs(z_ref)) < 1e-12
    assert np.max(np.abs(out.residual_rms / r_ref - 1)) < 1e-3
    assert out.n_samples == len(t)


def test_extraction_holds_no_second_copy_of_the_signal():
    """ContinuousDriveFit on 2000 grains × 1281 frames (20 MB): the extraction's own allocations
    (tracemalloc peak; the signal is allocated before tracing starts) stay below a quarter of the
    signal, and below what the block-wise lock-in needs by construction: 4 temporaries of
    n_frames × LOCKIN_BLOCK doubles plus 100 numbers per grain (profiles, masks).  The old lstsq
    lock-in allocated ≥ 2 copies (LAPACK's work copy of u and the residual)."""
    w, n_grains, per_period, periods = 0.5, 2000, 32, 40
    t = 200.0 + np.arange(periods * per_period + 1) * (2 * math.pi / w / per_period)
    j = np.arange(n_grains)
    u = 1e-4 * np.exp(-0.002 * j) * np.sin(w * t[:, None] - 0.3 * j)
    signal = ChainSignal(time=t, displacement=u, x0=0.9 * j, spacing=0.9, omega_hat=w, gamma_hat=0.1,
                         mode="continuous", duration=float(t[-1]))
    tracemalloc.start()
    fit = ContinuousDriveFit(signal).run().results
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert fit.status == "ok" and abs(fit.k_hat - 0.3) < 1e-9
    budget = 4 * len(t) * signals.LOCKIN_BLOCK * 8 + 100 * 8 * n_grains
    assert peak < min(0.25 * u.nbytes, budget), f"extraction allocated {peak / u.nbytes:.2f} signal copies"


def test_windows_in_one_pass_are_the_separate_lockins():
    """The steadiness test's halves from :func:`lockin_windows` are the lock-ins of the halves (1e-12)."""
    from analysis.signals import lockin_windows
    rng = np.random.default_rng(2)
    w = 0.7
    t = np.arange(8 * 32) * (2 * math.pi / w / 32)
    u = np.sin(w * t[:, None] - 0.2 * np.arange(150)) * (1 + 1e-3 * t[:, None]) + rng.normal(0, 1e-6, (len(t), 150))
    full, a, b = lockin_windows(t, u, w, [slice(0, len(t)), slice(0, 128), slice(128, 256)])
    for got, sl in ((full, slice(0, len(t))), (a, slice(0, 128)), (b, slice(128, 256))):
        z_ref, r_ref = _reference_lockin(t[sl], u[sl], w)
        assert np.max(np.abs(got.amplitude - z_ref)) < 1e-12 and got.n_samples == sl.stop - sl.start
    assert np.allclose(full.residual_rms, _reference_lockin(t, u, w)[1], rtol=1e-9)
    assert np.isnan(a.residual_rms).all()
