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
