"""The over-seed table and the figures of a waves sweep (docs/waves.md, 'Over seeds and figures'), on synthetic
summaries and fields (no LAMMPS, < 10 s)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from analysis.figures import plot_waves_dispersion, save_figure, waves_dispersion_figure  # noqa: E402
from analysis.results import WAVES_BY_PRESSURE_COLUMNS, WAVES_COLUMNS, waves_by_pressure  # noqa: E402


def _summary():
    rows = []
    for p, c_l in ((0.1, 0.8), (0.01, 0.7)):
        for seed in (1, 2, 3):
            for w in (0.1, 0.5):
                row = {key: np.nan for key in WAVES_COLUMNS}
                c = c_l * (1 + 0.01 * seed)
                row.update(dimension=2, engine="linear", pressure=p, seed=seed, omega_hat=w, gamma_hat=1.0,
                           omega_gamma=w, k_hat=w / c, k_hat_err=1e-3, alpha_hat=0.1 * w * seed,
                           alpha_hat_err=1e-3, c_hat=c, c_L_hat=c_l, reliable=True)
                rows.append(row)
    frame = pd.DataFrame(rows, columns=WAVES_COLUMNS)
    # one seed of one point fails: the point is flagged as a whole, its mean uses the reliable seeds
    bad = (frame.pressure == 0.01) & (frame.seed == 2) & (frame.omega_hat == 0.5)
    frame.loc[bad, "reliable"] = False
    frame.loc[bad, "c_hat"] = 5.0
    return frame


def test_by_pressure_is_mean_and_std_over_reliable_seeds():
    table = waves_by_pressure(_summary())
    assert list(table.columns) == WAVES_BY_PRESSURE_COLUMNS and len(table) == 4
    row = table[(table.pressure == 0.1) & (table.omega_hat == 0.1)].iloc[0]
    assert row.n_seeds == 3 and row.n_reliable == 3 and row.reliable
    assert row.alpha_hat == pytest.approx(0.1 * 0.1 * 2)  # mean of seeds 1, 2, 3
    assert row.alpha_hat_std == pytest.approx(0.01, rel=1e-12)  # sample std (ddof = 1) of 0.01, 0.02, 0.03
    assert row.c_over_cL == pytest.approx(1.02)
    flagged = table[(table.pressure == 0.01) & (table.omega_hat == 0.5)].iloc[0]
    assert not flagged.reliable and flagged.n_reliable == 2 and flagged.seeds_unreliable == "2"
    assert flagged.c_hat == pytest.approx(0.7 * (1.01 + 1.03) / 2)  # the failed seed's 5.0 is not averaged in


def test_dispersion_panels_draw_flagged_points_hollow_and_reuse_an_axis(tmp_path):
    summary = _summary()
    table = waves_by_pressure(summary)
    fig, ax = plt.subplots()
    assert plot_waves_dispersion(table, summary, "c_hat", ax=ax) is ax
    from matplotlib.collections import PathCollection

    scatters = [c for c in ax.collections if isinstance(c, PathCollection) and len(c.get_offsets())]
    hollow = [c for c in scatters if len(c.get_facecolors()) == 0 or np.allclose(c.get_facecolors()[:, 3], 0)]
    # the three seeds of the flagged point, all hollow (never drawn as data)
    assert sum(len(c.get_offsets()) for c in hollow) == 3
    plt.close(fig)
    out = save_figure(waves_dispersion_figure(table, summary), tmp_path / "waves_dispersion", {"sweep": "t"})
    assert all(p.exists() and p.stat().st_size > 0 for p in out)


def test_figure_runs_and_targets():
    from grainsound.common.config import validate_config
    from grainsound.waves.plan import figure_runs, targets

    config = validate_config({"name": "t", "system": "waves", "engine": "linear", "dimension": 2, "n_grains": 400,
                              "packing": {"width_factor": 5}, "waves": {"absorber_length": 15.0},
                              "sweep": {"pressure": [0.1, 0.01, 0.001], "seed": [2, 1], "omega_hat": [0.5, 1.0, 0.2],
                                        "gamma_hat": [1.0]}})
    runs = figure_runs(config)
    assert runs == ["results/t/waves/d2_p0.1_s2_w0.5_g1_linear/linear.h5",
                    "results/t/waves/d2_p0.001_s2_w0.5_g1_linear/linear.h5"]
    wanted = targets(config)
    assert "results/t/waves_by_pressure.csv" in wanted
    for stem in ("waves_dispersion", "waves_displacement", "waves_amplitude"):
        assert f"results/t/figures/{stem}.png" in wanted and f"results/t/figures/{stem}.pdf" in wanted
