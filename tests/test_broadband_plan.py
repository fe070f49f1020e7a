"""The broadband plan of grainsound.chain.broadband (scripts/benchmarks/broadband.py runs it): one pulse
per decade, each sized for its own band, cheaper than the continuous runs of the same curve.  No LAMMPS."""

from __future__ import annotations

import math

import numpy as np
import pytest

from grainsound.chain.broadband import (CARRIER_FRACTION, RECORD_PERIODS, atom_steps, continuous_runs,
                                        curve_frequencies, pulse_runs)
from grainsound.chain.plan import plan_chain_run

# the curve of docs/performance.md: γ̂ = 1, ω̂ = 1.5e-3 … 1.5, 20 points
OMEGA_MIN, OMEGA_MAX, GAMMA = 1.5e-3, 1.5, 1.0


def test_curve_points_are_log_spaced_between_the_ends():
    w = curve_frequencies(OMEGA_MIN, OMEGA_MAX, 20)
    assert len(w) == 20 and w[0] == pytest.approx(OMEGA_MIN) and w[-1] == pytest.approx(OMEGA_MAX)
    assert np.allclose(np.diff(np.log(w)), np.log(w[1] / w[0]))


def test_one_pulse_per_decade_covers_the_curve_each_sized_for_its_band():
    bands = pulse_runs(OMEGA_MIN, OMEGA_MAX, GAMMA)
    assert len(bands) == 3  # three decades
    assert bands[0].omega_lo == pytest.approx(OMEGA_MIN) and bands[-1].omega_hi == pytest.approx(OMEGA_MAX)
    for below, above in zip(bands, bands[1:]):
        assert below.omega_hi == pytest.approx(above.omega_lo)  # contiguous, no gap
    for band in bands:
        run = band.run
        assert run.mode == "pulse" and run.gamma_hat == GAMMA
        assert band.omega_hi / band.omega_lo == pytest.approx(10.0)
        assert run.omega_hat == pytest.approx(CARRIER_FRACTION * band.omega_hi)
        # the record (N − 1 time units) lasts RECORD_PERIODS periods of the band's lowest frequency
        assert run.n_grains - 1 >= RECORD_PERIODS * 2 * math.pi / band.omega_lo
        assert run.n_grains - 2 < RECORD_PERIODS * 2 * math.pi / band.omega_lo
        assert plan_chain_run(run).n_grains == run.n_grains  # the plan keeps the record's chain
    # the lowest decade needs the longest record, so the most grains
    assert [b.run.n_grains for b in bands] == sorted((b.run.n_grains for b in bands), reverse=True)


def test_pulses_cost_less_than_the_continuous_runs_of_the_same_curve():
    continuous = continuous_runs(curve_frequencies(OMEGA_MIN, OMEGA_MAX, 20), GAMMA)
    assert len(continuous) == 20 and all(r.mode == "continuous" for r in continuous)
    pulses = pulse_runs(OMEGA_MIN, OMEGA_MAX, GAMMA)
    for run in continuous + [b.run for b in pulses]:
        plan = plan_chain_run(run)
        assert atom_steps(run) == plan.n_grains * plan.n_steps
    # the target of docs/performance.md's broadband row: at least 5x fewer
    assert sum(map(atom_steps, continuous)) >= 5 * sum(atom_steps(b.run) for b in pulses)
