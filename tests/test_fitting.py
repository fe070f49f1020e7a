"""χ² fit of the long-wave granular model (c0, f*) to sediment data."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.fitting import fit_csv, fit_granular, load_sediment_csv
from analysis.physical import granular_curves

ROOT = Path(__file__).resolve().parents[1]

C0_TRUE = 1650.0  # m/s, a sandy-sediment value (c/c_w = 1.1)
FSTAR_TRUE = 5.0e3  # Hz, inside the thesis's 1–10 kHz window
FREQ = np.logspace(2.0, 5.7, 25)  # 100 Hz – 500 kHz, 25 frequencies
SIGMA_RATIO = 0.005  # 1σ of c/c_w (≈ 0.5 %, typical of in-situ speed data)
SIGMA_ATT_FRAC = 0.05  # 1σ of the attenuation, 5 % of the value


def synthetic(seed: int, blank_every: int = 0) -> pd.DataFrame:
    """Model (C0_TRUE, FSTAR_TRUE) plus Gaussian noise of the stated σ."""
    rng = np.random.default_rng(seed)
    cur = granular_curves(FREQ, C0_TRUE, FSTAR_TRUE)
    s_c = np.full(FREQ.size, SIGMA_RATIO)
    s_a = SIGMA_ATT_FRAC * cur.attenuation_db_per_m
    df = pd.DataFrame(
        {
            "frequency_hz": FREQ,
            "speed_ratio": cur.speed_ratio + s_c * rng.standard_normal(FREQ.size),
            "attenuation_db_per_m": cur.attenuation_db_per_m + s_a * rng.standard_normal(FREQ.size),
            "speed_ratio_err": s_c,
            "attenuation_db_per_m_err": s_a,
        }
    )
    return df


def pulls(res):
    return (res.c0_m_s - C0_TRUE) / res.c0_m_s_err, (res.f_star_hz - FSTAR_TRUE) / res.f_star_hz_err


def test_noise_free_data_recovers_parameters_exactly():
    cur = granular_curves(FREQ, C0_TRUE, FSTAR_TRUE)
    df = pd.DataFrame({"frequency_hz": FREQ, "speed_ratio": cur.speed_ratio, "attenuation_db_per_m": cur.attenuation_db_per_m})
    res = fit_granular(df)
    # optimiser tolerance 1e-14; 1e-8 leaves room for the starting-grid path
    assert res.c0_m_s == pytest.approx(C0_TRUE, rel=1e-8)
    assert res.f_star_hz == pytest.approx(FSTAR_TRUE, rel=1e-8)
    assert res.chi2 < 1e-16


def test_recovery_within_3_sigma_for_20_seeds():
    # 20 fixed seeds: each pull (fit − truth)/σ_fit must be below 3.
    p = np.array([pulls(fit_granular(synthetic(seed))) for seed in range(20)])
    assert np.all(np.abs(p) < 3.0), p
    # Errors are from the stated σ, not scaled.
    res = fit_granular(synthetic(0))
    assert res.errors_given and not res.errors_scaled
    assert res.n_points == 50 and res.dof == 48


def test_pull_distribution_over_200_seeds():
    # With correct errors the pulls are N(0, 1).  Over N = 200 seeds:
    # mean pull² has standard error sqrt(2/N) = 0.10, mean pull 1/sqrt(N) = 0.071,
    # the fraction with |pull| < 1 has binomial σ = sqrt(0.683·0.317/N) = 0.033,
    # and mean χ²/dof (dof = 48) has σ = sqrt(2/48/N) = 0.014.  Each is checked
    # at 3 of its standard errors.
    n = 200
    fits = [fit_granular(synthetic(seed)) for seed in range(n)]
    p = np.array([pulls(r) for r in fits])
    for column in p.T:
        assert np.mean(column**2) == pytest.approx(1.0, abs=3 * math.sqrt(2 / n))
        assert np.mean(column) == pytest.approx(0.0, abs=3 / math.sqrt(n))
        assert np.mean(np.abs(column) < 1) == pytest.approx(0.683, abs=3 * math.sqrt(0.683 * 0.317 / n))
    red = np.array([r.chi2 / r.dof for r in fits])
    assert red.mean() == pytest.approx(1.0, abs=3 * math.sqrt(2 / 48 / n))


def test_errors_scaled_by_reduced_chi2_without_uncertainties():
    # No error columns: fractional weights, covariance scaled by χ²/dof.
    # Data with 2 % fractional noise: χ²/dof estimates 0.02² and the pulls
    # of the scaled errors are ~N(0, 1); 100 seeds, mean pull² within 3·sqrt(2/100).
    cur = granular_curves(FREQ, C0_TRUE, FSTAR_TRUE)
    n, frac = 100, 0.02
    p, red = [], []
    for seed in range(n):
        rng = np.random.default_rng(1000 + seed)
        df = pd.DataFrame(
            {
                "frequency_hz": FREQ,
                "speed_ratio": cur.speed_ratio * (1 + frac * rng.standard_normal(FREQ.size)),
                "attenuation_db_per_m": cur.attenuation_db_per_m * (1 + frac * rng.standard_normal(FREQ.size)),
            }
        )
        res = fit_granular(df)
        assert res.errors_scaled and not res.errors_given
        p.append(pulls(res))
        red.append(res.chi2 / res.dof)
    p = np.array(p)
    assert np.mean(p**2, axis=0) == pytest.approx([1.0, 1.0], abs=3 * math.sqrt(2 / n))
    # sqrt(mean χ²/dof) estimates the 2 % noise; σ of that estimate ≈ 2%/sqrt(2·48·n) relative → 1 %;
    # the data-based weights bias it by O(frac²), so allow 5 %.
    assert math.sqrt(np.mean(red)) == pytest.approx(frac, rel=0.05)


def test_hold_c0_fixed():
    df = synthetic(3)
    free = fit_granular(df)
    held = fit_granular(df, c0=C0_TRUE, fix_c0=True)
    assert held.c0_m_s == C0_TRUE and held.c0_m_s_err == 0.0
    assert held.dof == held.n_points - 1
    assert held.fixed == {"c0_m_s": True, "f_star_hz": False}
    assert abs(held.f_star_hz - FSTAR_TRUE) < 3 * held.f_star_hz_err
    # c0 and f* are strongly correlated here (ρ > 0.9), so knowing c0 shrinks σ(f*).
    assert free.correlation > 0.9
    assert held.f_star_hz_err < free.f_star_hz_err


def test_hold_f_star_fixed():
    df = synthetic(4)
    held = fit_granular(df, f_star_hz=FSTAR_TRUE, fix_f_star=True)
    assert held.f_star_hz == FSTAR_TRUE and held.f_star_hz_err == 0.0
    assert abs(held.c0_m_s - C0_TRUE) < 3 * held.c0_m_s_err
    with pytest.raises(ValueError, match="needs a value"):
        fit_granular(df, fix_c0=True)
    with pytest.raises(ValueError, match="both"):
        fit_granular(df, c0=1600.0, f_star_hz=5e3, fix_c0=True, fix_f_star=True)


def test_csv_with_blank_cells_and_absent_column(tmp_path):
    df = synthetic(5)
    # Blank speed on even rows, blank attenuation on rows 1, 5, 9, ... (errors too).
    df.loc[df.index % 2 == 0, ["speed_ratio", "speed_ratio_err"]] = np.nan
    df.loc[df.index % 4 == 1, ["attenuation_db_per_m", "attenuation_db_per_m_err"]] = np.nan
    path = tmp_path / "blanks.csv"
    df.to_csv(path, index=False, na_rep="")
    assert ",," in path.read_text()  # really blank cells in the file
    res = fit_csv(path)
    n_expected = int((df.index % 2 == 1).sum() + (df.index % 4 != 1).sum())
    assert res.n_points == n_expected
    assert abs(res.c0_m_s - C0_TRUE) < 3 * res.c0_m_s_err
    assert abs(res.f_star_hz - FSTAR_TRUE) < 3 * res.f_star_hz_err

    # Attenuation only: no speed columns at all.
    only = synthetic(6)[["frequency_hz", "attenuation_db_per_m", "attenuation_db_per_m_err"]]
    path2 = tmp_path / "att_only.csv"
    only.to_csv(path2, index=False)
    loaded = load_sediment_csv(path2)
    assert loaded["speed_ratio"].isna().all()
    # Attenuation alone fixes only a combination of (c0, f*) at low f; hold c0.
    res2 = fit_csv(path2, c0=C0_TRUE, fix_c0=True)
    assert res2.n_points == 25
    assert abs(res2.f_star_hz - FSTAR_TRUE) < 3 * res2.f_star_hz_err


def test_partial_uncertainties_rejected():
    df = synthetic(7)
    df.loc[3, "attenuation_db_per_m_err"] = np.nan
    with pytest.raises(ValueError, match="attenuation_db_per_m_err"):
        fit_granular(df)


def test_missing_frequency_column_error_names_it(tmp_path):
    path = tmp_path / "nofreq.csv"
    path.write_text("freq,speed_ratio\n1000,1.1\n2000,1.11\n")
    with pytest.raises(ValueError, match="frequency_hz"):
        load_sediment_csv(path)
    with pytest.raises(ValueError, match="frequency_hz"):
        fit_csv(path)


def test_json_and_plot(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    res = fit_granular(synthetic(8))
    out = tmp_path / "sub" / "fit.json"
    text = res.to_json(out)
    loaded = json.loads(out.read_text())
    assert loaded == json.loads(text)
    for key in ("f_star_hz", "f_star_hz_err", "c0_m_s", "c0_m_s_err", "chi2", "n_points", "dof"):
        assert loaded[key] == pytest.approx(getattr(res, key))
    assert [p.name for p in out.parent.iterdir()] == ["fit.json"]  # no temp file left
    fig = res.plot()
    assert len(fig.axes) == 2
    assert fig.axes[0].get_xscale() == "log"
    # each panel: fit line + error-bar data
    assert len(fig.axes[0].lines) >= 2 and len(fig.axes[1].lines) >= 2
    fig.savefig(tmp_path / "fit.png")


def test_script_fit_data(tmp_path):
    csv = tmp_path / "data.csv"
    synthetic(9).to_csv(csv, index=False)
    out_json = tmp_path / "fit.json"
    stem = tmp_path / "fig" / "fit"
    subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "tools" / "fit_data.py"), str(csv), str(out_json), str(stem), "1500"],
        check=True,
        cwd=ROOT,
    )
    result = json.loads(out_json.read_text())
    assert abs(result["c0_m_s"] - C0_TRUE) < 3 * result["c0_m_s_err"]
    assert (tmp_path / "fig" / "fit.png").stat().st_size > 0


def test_shipped_data_parse_and_fit(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    z09 = ROOT / "data" / "sediment" / "zhou2009_sandy_lf.csv"
    df = load_sediment_csv(z09)
    # The rows must reproduce the published relations they were derived from
    # (Zhou et al. 2009 abstract): α = 0.37 (f/1 kHz)^1.80 dB/m, c/c_w = 1.061;
    # values are stored to 4 significant digits, hence rel 5e-4.
    att = df.dropna(subset=["attenuation_db_per_m"])
    np.testing.assert_allclose(att["attenuation_db_per_m"], 0.37 * (att["frequency_hz"] / 1e3) ** 1.80, rtol=5e-4)
    assert df["speed_ratio"].dropna().tolist() == [1.061]
    res = fit_csv(z09, c_water=1500.0)
    assert res.errors_given and res.n_points == 6 and res.dof == 4
    # c0 is pinned by the one speed ratio: within 3σ of 1.061 × 1500 m/s
    assert abs(res.c0_m_s - 1.061 * 1500.0) < 3 * 0.009 * 1500.0
    assert math.isfinite(res.f_star_hz_err) and res.f_star_hz_err > 0
    res.plot().savefig(tmp_path / "z09.png")

    z85 = ROOT / "data" / "sediment" / "zhou1985_yellow_sea.csv"
    res85 = fit_csv(z85, c0=1.061 * 1500.0, fix_c0=True)
    assert res85.errors_scaled and res85.n_points == 4 and res85.dof == 3
