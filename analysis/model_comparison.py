"""One figure: sediment data, the granular fit and the continuum models (c/c_w and dB/m vs f).

Used by the ``system: fit`` pipeline (``scripts/fit_sediment_data.py`` writes
``results/<name>/figures/models_vs_data.{png,pdf}``) and by
``scripts/studies/compare_models.py`` (writes ``docs/figures/models_vs_data.*``).
"""

from __future__ import annotations

import numpy as np

from analysis import continuum
from analysis.fitting import ATTEN, ATTEN_ERR, FREQUENCY, SPEED, SPEED_ERR, FitResult
from analysis.physical import default_frequencies, granular_curves

__all__ = ["DEFAULT_MODELS", "model_curves", "plot_models_vs_data"]

#: (label, preset name, style) of the curves drawn by default; EDF uses the SAX99 Biot set
#: with its frame moduli dropped, so Biot-Stoll and EDF differ only by the frame.
DEFAULT_MODELS = (
    ("Biot–Stoll, SAX99 (Williams et al. 2002)", "sax99_biot", dict(color="C2", ls="-")),
    ("EDF, SAX99 (Williams 2001 model)", "sax99_biot:edf", dict(color="C2", ls="--")),
    ("GS reference (Buckingham 2005)", "buckingham2005_gs", dict(color="C4", ls=":")),
    ("VGS(λ), SAX99 (Buckingham 2010)", "buckingham2010_vgs_sax99", dict(color="C4", ls="-.")),
)


def _params(name: str):
    base, _, variant = name.partition(":")
    p = continuum.preset(base)
    return p.edf() if variant == "edf" else p


def model_curves(frequency_hz=None, models=DEFAULT_MODELS) -> dict:
    """{label: PhysicalCurves} of the continuum models (c/c_w against each model's own pore water)."""
    f = default_frequencies(301, 30.0, 1.0e6) if frequency_hz is None else np.asarray(frequency_hz, float)
    return {label: continuum.curves(f, _params(name)) for label, name, _ in models}


def plot_models_vs_data(fit: FitResult, models=DEFAULT_MODELS, frequency_hz=None, data_label="data",
                        speed_ratio_limits=(0.98, 1.32)):
    """Two panels (c/c_w, α in dB/m) over 30 Hz – 1 MHz, log frequency axis.

    Parameters
    ----------
    fit : FitResult
        The granular fit; its ``data`` are drawn with their 1σ error bars and its
        (c₀, f*) as the granular curve (ratio against ``fit.c_water``).
    models : sequence of (label, preset, style)
        Continuum curves to draw (default :data:`DEFAULT_MODELS`); ``"name:edf"``
        draws the EDF of a Biot–Stoll preset.
    frequency_hz : array_like, optional
        Model frequencies (default 301 log-spaced points, 30 Hz – 1 MHz, so
        that the 50 Hz rows of the shipped data show).
    data_label : str
        Legend entry of the data.
    speed_ratio_limits : (float, float) or None
        y range of the speed panel (the 1D granular speed grows as √(f/f*) above
        f* and leaves it; the models' 1–25 % dispersion would be invisible on
        its full range).  None: automatic.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    f = default_frequencies(301, 30.0, 1.0e6) if frequency_hz is None else np.asarray(frequency_hz, float)
    fig, (ax_c, ax_a) = plt.subplots(2, 1, figsize=(7.0, 8.0), sharex=True)
    for (label, name, style), cur in zip(models, model_curves(f, models).values()):
        ax_c.plot(cur.frequency_hz, cur.speed_ratio, label=label, **style)
        ax_a.plot(cur.frequency_hz, cur.attenuation_db_per_m, label=label, **style)
    g = granular_curves(f, fit.c0_m_s, fit.f_star_hz, fit.c_water)
    glabel = f"granular fit: c₀ = {fit.c0_m_s:.4g} m/s, f* = {fit.f_star_hz / 1e3:.3g} kHz"
    ax_c.plot(f, g.speed_ratio, color="C1", lw=2, label=glabel)
    ax_a.plot(f, g.attenuation_db_per_m, color="C1", lw=2, label="granular fit")
    data = fit.data
    if data is not None:
        for ax, col, err in ((ax_c, SPEED, SPEED_ERR), (ax_a, ATTEN, ATTEN_ERR)):
            m = data[col].notna()
            if m.any():
                ax.errorbar(data[FREQUENCY][m], data[col][m], yerr=data[err][m].fillna(0.0), fmt="o", ms=4,
                            color="k", capsize=2, label=data_label, zorder=5)
    ax_a.set_xscale("log")
    ax_a.set_yscale("log")
    ax_a.set_xlim(f.min(), f.max())
    if speed_ratio_limits is not None:
        ax_c.set_ylim(*speed_ratio_limits)
    ax_c.set_ylabel("sound speed ratio c/c_w")
    ax_a.set_ylabel("attenuation (dB/m)")
    ax_a.set_xlabel("frequency (Hz)")
    ax_c.set_title(f"granular fit χ²/dof = {fit.chi2:.3g}/{fit.dof}; models: c_w = own pore water, "
                   f"fit: c_w = {fit.c_water:g} m/s", fontsize="small")
    ax_c.legend(fontsize="x-small", loc="upper left")
    ax_a.legend(fontsize="x-small", loc="upper left")
    for ax in (ax_c, ax_a):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig
