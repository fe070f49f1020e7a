"""waves.slab_average: the coherent (cross-section mean) slabs reach the extraction of both engines."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.waves import fit_field
from grainsound.common.config import validate_config
from grainsound.common.specs import ConfigError
from grainsound.waves.plan import expand

BASE = {"name": "t", "system": "waves", "engine": "linear", "dimension": 2, "n_grains": 400,
        "packing": {"width_factor": 5}, "waves": {"absorber_length": 15.0},
        "sweep": {"pressure": [0.1], "seed": [1], "omega_hat": [0.5], "gamma_hat": [1.0]}}


def test_config_key_reaches_the_run_and_is_checked():
    assert expand(validate_config(BASE))[0].slab_average == "median"  # the default: unchanged behaviour
    coherent = {**BASE, "waves": {**BASE["waves"], "slab_average": "coherent"}}
    assert expand(validate_config(coherent))[0].slab_average == "coherent"
    with pytest.raises((ConfigError, Exception), match="slab_average|mean"):
        validate_config({**BASE, "waves": {**BASE["waves"], "slab_average": "mean"}})


def test_fit_field_passes_the_average_to_the_slabs():
    """14 grains per 1 d slab, a damped plane wave times per-grain complex factors (static disorder
    of the local response): coherent slabs are ln|mean Z|, median slabs the median ln|Z|; both fit
    the plane wave's k̂ = 0.4, α̂ = 0.05 to 2 % here (the factors are mean-one, random phase ±0.5 rad)."""
    rng = np.random.default_rng(7)
    x = np.repeat(np.arange(0.5, 80.5, 1.0), 14) + rng.uniform(-0.45, 0.45, 80 * 14)
    z = np.exp(1j * (0.4 + 0.05j) * x) * (1 + 0.3 * rng.standard_normal(len(x))) * np.exp(0.5j * rng.uniform(-1, 1, len(x)))
    bulk = np.ones(len(x), bool)
    rattler = np.zeros(len(x), bool)
    kw = dict(x_left=-2.0, x_right=85.0, d_max=1.0, slab_width=1.0)
    med = fit_field(z, x, bulk, rattler, 0.5, **kw)
    coh = fit_field(z, x, bulk, rattler, 0.5, average="coherent", **kw)
    first = (x >= med.fit.fit_x_min) & (x < med.fit.fit_x_min + 1.0)
    assert coh.fit.slabs["log_amplitude"][0] == pytest.approx(np.log(abs(z[first].mean())), rel=1e-12)
    assert med.fit.slabs["log_amplitude"][0] == pytest.approx(np.median(np.log(np.abs(z[first]))), rel=1e-12)
    for f in (med, coh):
        assert f.reliable
        assert f.fit.k_hat == pytest.approx(0.4, rel=0.02) and f.fit.alpha_hat == pytest.approx(0.05, rel=0.02)


def _steady_end_by_loop(x0, use, unsteady, snr, x_min, x_hi, width):
    """The window's steady end as the slab-by-slab loop takes it: the first slab whose median
    unsteadiness or SNR fails ends it; empty slabs pass."""
    from analysis.waves import MAX_UNSTEADINESS, MIN_SNR

    n_bins = max(int(np.floor((x_hi - x_min) / width)), 0)
    index = np.floor((x0 - x_min) / width).astype(int)
    end = x_min
    for b in range(n_bins):
        members = use & (index == b)
        if members.any() and not (np.median(unsteady[members]) < MAX_UNSTEADINESS
                                  and np.median(snr[members]) > MIN_SNR):
            break
        end = x_min + (b + 1) * width
    return end


def test_the_steady_window_end_is_the_slab_loops_to_the_bit():
    """The one-sort steadiness test (``analysis.waves._first_bad_slab``) against the slab-by-slab loop
    with ``np.median`` on 300 random channels: unsteadiness and SNR drawn around their limits, some
    grains NaN, infinite SNR (a steady-state solve), empty slabs, odd and even slab counts."""
    from analysis.waves import MAX_UNSTEADINESS, MIN_SNR, _first_bad_slab

    rng = np.random.default_rng(5)
    for case in range(300):
        n = int(rng.integers(1, 400))
        x0 = rng.uniform(0.0, 60.0, n)
        use = rng.random(n) > 0.1
        unsteady = MAX_UNSTEADINESS * rng.lognormal(-1.0, 1.0, n)
        snr = MIN_SNR * rng.lognormal(1.0, 1.0, n)
        if case % 3 == 0:
            snr[rng.random(n) < 0.5] = np.inf
        if case % 5 == 0:
            unsteady[rng.integers(0, n)] = np.nan
        x_min, x_hi, width = 2.0, float(rng.uniform(10.0, 62.0)), float(rng.choice([0.5, 1.0, 2.0]))
        expected = _steady_end_by_loop(x0, use, unsteady, snr, x_min, x_hi, width)
        got = x_min + _first_bad_slab(x0, use, unsteady, snr, x_min, x_hi, width) * width
        assert got == expected, case
