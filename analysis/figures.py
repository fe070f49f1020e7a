"""Figures of a sweep: dispersion vs theory (thesis Figs. 4.4/4.5), snapshots (3.4), profiles (4.1)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import matplotlib

# the workflow draws off-screen; a backend chosen explicitly (MPLBACKEND: Jupyter's inline one) is kept
if not os.environ.get("MPLBACKEND"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

from analysis.packing import JAMMING_PHI, jamming_scaling  # noqa: E402
from analysis.theory import q_hat_continuum, q_hat_lattice  # noqa: E402

__all__ = ["plot_dispersion", "plot_snapshots", "plot_profiles", "save_figure", "save_figure_files", "figure_provenance",
           "plot_waves_dispersion", "waves_dispersion_figure", "plot_waves_displacement", "plot_waves_amplitude",
           "waves_field_figure", "plot_grain_motion", "waves_grain_motion_figure", "plot_coherent_attenuation",
           "plot_coherent_speed", "plot_coherent_fraction", "coherent_campaign_figure"]


def figure_provenance(png: str | Path) -> dict:
    """The provenance JSON embedded in a PNG written by :func:`save_figure` ({} if none)."""
    import json

    from PIL import Image

    with Image.open(png) as image:
        return json.loads(image.text.get("grainsound_provenance", "{}"))


def save_figure(fig, stem: str | Path, provenance: dict | None = None) -> list[Path]:
    """Save ``fig`` as ``stem.png`` (150 dpi) and ``stem.pdf``; return both paths.

    ``provenance`` (versions, git commit) is embedded as JSON: PNG text chunk
    ``grainsound_provenance``, PDF ``Subject``; read it back with :func:`figure_provenance`.
    """
    stem = Path(stem)
    # append, don't use with_suffix: stems such as "packing_d2_p0.001_s1" contain dots
    return save_figure_files(fig, stem.with_name(stem.name + ".png"), stem.with_name(stem.name + ".pdf"), provenance)


def save_figure_files(fig, png: str | Path, pdf: str | Path, provenance: dict | None = None) -> list[Path]:
    """Save ``fig`` to the given ``png`` (150 dpi) and ``pdf`` paths (a rule's declared outputs);
    return both.  ``provenance`` is embedded as in :func:`save_figure`."""
    import json

    out = [Path(png), Path(pdf)]
    for path in out:
        path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(provenance or {}, sort_keys=True)
    fig.savefig(out[0], dpi=150, bbox_inches="tight",
                metadata={"Software": "grainsound", "grainsound_provenance": text})
    fig.savefig(out[1], bbox_inches="tight", metadata={"Creator": "grainsound", "Subject": text})
    plt.close(fig)
    return out


def _gamma_colours(gammas):
    gammas = np.asarray(sorted(set(gammas)), dtype=float)
    positive = gammas[gammas > 0]
    lo, hi = (positive.min(), positive.max()) if len(positive) else (1e-2, 1e2)
    if lo == hi:
        lo, hi = lo / 10, hi * 10
    norm = LogNorm(vmin=lo, vmax=hi)
    return norm, plt.get_cmap("viridis")


def plot_dispersion(summary, title: str = "", axes=None):
    """α̂ and c/c₀ against ω̂γ̂, measured points coloured by γ̂, with both theory lines.

    Solid lines: exact lattice dispersion for each γ̂ of the sweep; dashed:
    the long-wavelength (continuum) form, eqs. 2.4/2.5.

    Parameters
    ----------
    summary : pandas.DataFrame
        Rows of ``summary.csv``.
    axes : (Axes, Axes), optional
        The attenuation and phase-speed panels to draw on; a new figure if None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    ok = summary[summary["fit_status"] == "ok"]
    if "valid" in ok:  # runs flagged by the health checks are not plotted as measurements
        ok = ok[ok["valid"].astype(bool)]
    norm, cmap = _gamma_colours(summary["gamma_hat"])
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 4.3), constrained_layout=True)
    ax_a, ax_c = axes
    fig = ax_a.figure
    x_lo = float(summary.loc[summary["omega_gamma"] > 0, "omega_gamma"].min()) / 3
    x_hi = float(summary["omega_gamma"].max()) * 3
    w_max = float(summary["omega_hat"].max()) * 1.3
    for gamma in sorted(set(summary["gamma_hat"])):
        if gamma <= 0:
            continue
        colour = cmap(norm(gamma))
        w = np.logspace(np.log10(x_lo / gamma), np.log10(min(w_max, 1.99, x_hi / gamma)), 300)
        lat, cont = q_hat_lattice(w, gamma), q_hat_continuum(w, gamma)
        x = w * gamma
        ax_a.loglog(x, lat.imag, "-", color=colour, lw=1.2)
        ax_a.loglog(x, cont.imag, "--", color=colour, lw=1.0, alpha=0.8)
        ax_c.semilogx(x, w / lat.real, "-", color=colour, lw=1.2)
    x = np.logspace(np.log10(x_lo), np.log10(x_hi), 300)
    ax_c.semilogx(x, 1 / np.real(q_hat_continuum(1.0, x)), "k--", lw=1.0)  # ĉ depends on ω̂γ̂ only
    for mode, marker in (("continuous", "o"), ("pulse", "s")):
        sub = ok[ok["mode"] == mode]
        if len(sub):
            ax_a.scatter(sub["omega_gamma"], sub["alpha_hat"], c=sub["gamma_hat"], cmap=cmap, norm=norm,
                         marker=marker, edgecolor="k", zorder=3, label=f"LAMMPS, {mode}")
            ax_c.scatter(sub["omega_gamma"], sub["c_hat"], c=sub["gamma_hat"], cmap=cmap, norm=norm,
                         marker=marker, edgecolor="k", zorder=3)
    ax_a.plot([], [], "k-", label="exact lattice")
    ax_a.plot([], [], "k--", label="long-wavelength (eq. 2.4)")
    ax_a.set(xlabel=r"$\hat\omega\hat\gamma = f/f^*$", ylabel=r"attenuation $\hat\alpha = \alpha a$")
    ax_c.set(xlabel=r"$\hat\omega\hat\gamma = f/f^*$", ylabel=r"phase speed $c/c_0$")
    ax_a.legend(fontsize=8)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=[ax_a, ax_c], label=r"$\hat\gamma$")
    if title:
        fig.suptitle(title)
    return fig


def plot_snapshots(signals, title: str = ""):
    """Displacement u_j/A against position at the last recorded frame, one line per run (Fig. 3.4).

    Parameters
    ----------
    signals : list of (label, x0, u, amplitude)
        Rest positions and displacements (``RunResult.snapshot()``), and the drive amplitude.
    """
    fig, ax = plt.subplots(figsize=(9, 4), constrained_layout=True)
    for label, x0, u, amplitude in signals:
        ax.plot(x0, np.asarray(u) / amplitude, lw=0.9, label=label)
    ax.set(xlabel="rest position $x$ (grain diameters)", ylabel=r"displacement $u/A$")
    ax.legend(fontsize=7, ncol=3)
    ax.set_title(title or "displacement snapshot at the end of each run")
    return fig


def plot_profiles(profiles, title: str = ""):
    """Log amplitude against grain index with the fit window and fitted decay (Fig. 4.1).

    Parameters
    ----------
    profiles : list of (label, profile dict, fit dict)
    """
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    for label, prof, fit in profiles:
        amp = np.asarray(prof["amplitude"], dtype=float)
        used = np.asarray(prof["used"], dtype=bool)
        j = np.arange(len(amp))
        ref = amp[used][0] if used.any() else amp[2]
        line, = ax.semilogy(j, amp / ref, lw=0.8, alpha=0.5, label=None)
        ax.semilogy(j[used], amp[used] / ref, ".", ms=3, color=line.get_color(),
                    label=f"{label} (α̂={fit['alpha_hat']:.3g}, {int(fit['n_fit'])} grains)")
    ax.set(xlabel="grain index $j$", ylabel="amplitude (relative)")
    ax.set_ylim(bottom=1e-12)  # below this the record is round-off (float64 x of order 10²)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title or "amplitude profiles; dots mark the grains used in the fit")
    return fig


# ---- packings ------------------------------------------------------------------------

def plot_packing(packing, title: str = "", max_grains_drawn: int = 20000, x_window=None, ax=None):
    """A 2D packing coloured by grain size, with the contact-force network on top.

    Line width ∝ normal force (the force chains of thesis Fig. 1.7); rattlers are drawn
    hollow and wall grains grey.  For 3D packings the projection on the x-y plane of a
    slab |z - z_mid| < d is drawn.

    Parameters
    ----------
    packing : analysis.results.PackingResult
    x_window : (float, float), optional
        Only draw grains with x in this range (long channels are unreadable whole).
    ax : matplotlib Axes, optional
        Draw on it; a new figure sized to the drawn box if None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    g, c = packing.grains, packing.contacts
    pos = g["positions"] - packing.box_lo
    d = g["diameters"]
    keep = np.ones(len(d), bool)
    if packing.dimension == 3:
        zmid = packing.box_lengths[2] / 2
        keep &= np.abs(pos[:, 2] - zmid) < 0.5 * d.max()
    if x_window is not None:
        keep &= (pos[:, 0] >= x_window[0]) & (pos[:, 0] <= x_window[1])
    idx = np.flatnonzero(keep)[:max_grains_drawn]
    lx, ly = packing.box_lengths[0], packing.box_lengths[1]
    span_x = (x_window[1] - x_window[0]) if x_window is not None else lx
    width = float(np.clip(span_x / ly * 2.2, 6, 16))
    own_figure = ax is None
    if own_figure:
        _, ax = plt.subplots(figsize=(width, min(width * ly / span_x + 1.2, 9)))
    fig = ax.figure
    # species boundary: the geometric mean of the two base diameters (robust to polydispersity)
    small = d[idx] < np.sqrt(float(packing.parameters.get("diameter_ratio", 1.4)))
    colours = np.where(small[:, None], np.array([[0.55, 0.75, 0.95]]), np.array([[0.98, 0.75, 0.45]]))
    colours = np.where((g["walls"][idx] != 0)[:, None], np.array([[0.75, 0.75, 0.75]]), colours)
    patches = [Circle((pos[i, 0], pos[i, 1]), d[i] / 2) for i in idx]
    faces = [tuple(col) + ((0.25,) if g["rattler"][i] else (1.0,)) for col, i in zip(colours, idx)]
    ax.add_collection(PatchCollection(patches, facecolors=faces, edgecolors="0.4", linewidths=0.3))
    pairs, force = c["pairs"], c["force"]
    both = keep[pairs[:, 0]] & keep[pairs[:, 1]]
    branch = pos[pairs[:, 1], :2] - pos[pairs[:, 0], :2]
    periodic_ok = np.all(np.abs(branch) < 0.5 * packing.box_lengths[:2], axis=1)  # skip wrapped contacts
    sel = both & periodic_ok
    segs = np.stack([pos[pairs[sel, 0], :2], pos[pairs[sel, 1], :2]], axis=1)
    mean_f = force.mean() if len(force) else 1.0
    ax.add_collection(LineCollection(segs, linewidths=np.clip(1.0 * force[sel] / mean_f, 0.1, 4.0),
                                    colors="k", alpha=0.8))
    ax.set_xlim(*(x_window if x_window is not None else (0, lx)))
    ax.set_ylim(0, ly)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d")
    ax.set_ylabel("y / d")
    s = packing.stats
    ax.set_title(title or (f"{packing.parameters['run_id']}: P̂ = {s['pressure']:.3g}, φ = {s['phi']:.4f}, "
                           f"Z_nr = {s['z_no_rattlers']:.3f}, rattlers {100 * s['rattler_fraction']:.1f} %  "
                           "(line width ∝ contact force)"), fontsize=9)
    if own_figure:
        fig.tight_layout()
    return fig




def plot_packing_sweep(table, title: str = "", axes=None):
    """φ, excess coordination Z_nr − 2D and measured P̂ against the target P̂.

    The reference lines are the jamming point (φ_J, Z_iso = 2D) and the harmonic-contact
    scalings φ − φ_J ∝ P̂ and Z − Z_iso ∝ P̂^(1/2) (O'Hern et al. 2003).  ``axes``: three Axes to
    draw on (a new figure if None); returns the Figure.
    """
    own_figure = axes is None
    if own_figure:
        _, axes = plt.subplots(1, 3, figsize=(13, 4))
    fig = axes[0].figure
    for dim, sub in table.groupby("dimension"):
        z_iso = 2.0 * dim
        p = sub["pressure_target"].to_numpy()
        axes[0].semilogx(p, sub["phi"], "o", label=f"{dim}D")
        axes[0].axhline(JAMMING_PHI[int(dim)], ls="--", color="0.5", lw=0.8)
        dz = sub["z_no_rattlers"].to_numpy() - z_iso
        axes[1].loglog(p, np.clip(dz, 1e-3, None), "o", label=f"{dim}D")
        pp = np.geomspace(p.min(), p.max(), 20)
        mean = sub.groupby("pressure_target")["z_no_rattlers"].mean() - z_iso
        if len(mean) >= 4 and (mean > 0).all():  # the fit (and window) of docs/packings.md
            fit = jamming_scaling(sub, int(dim), int(sub["n_grains"].iloc[0]))
            window = np.geomspace(min(fit["fit_pressures"]), max(fit["fit_pressures"]), 20)
            axes[1].loglog(window, fit["z0"] * window ** fit["z_exponent"], "-", lw=1,
                           label=f"{dim}D fit: β = {fit['z_exponent']:.2f}")
        axes[1].loglog(pp, mean.iloc[-1] * (pp / pp[-1]) ** 0.5,
                       ":", color="0.4", lw=1, label="slope 1/2" if dim == table["dimension"].min() else None)
        axes[2].semilogx(p, 100 * (sub["pressure"] / p - 1), "o", label=f"{dim}D, end of protocol")
        axes[2].semilogx(p, 100 * (sub["pressure_after_check"] / p - 1), "x",
                         label=f"{dim}D, after free run (no barostat)")
    axes[2].axhspan(-1, 1, color="0.9", zorder=0, label="±1 % (requirement)")
    axes[0].set(xlabel="target P̂", ylabel="φ", title="packing fraction (dashed: φ_J)")
    axes[1].set(xlabel="target P̂", ylabel="Z_nr − 2D", title="excess coordination (rattlers removed)")
    axes[2].set(xlabel="target P̂", ylabel="P̂ / P̂_target − 1  (%)", title="virial pressure vs target",
                ylim=(-1.5, 1.5))
    for ax in axes:
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, which="both")
    if title:
        fig.suptitle(title)
    if own_figure:
        fig.tight_layout()
    return fig


# ---- sound through packings (system waves) --------------------------------------------

def _pressure_colours(pressures):
    pressures = np.asarray(sorted(set(float(p) for p in pressures)), dtype=float)
    lo, hi = float(pressures.min()), float(pressures.max())
    if lo == hi:
        lo, hi = lo / 10, hi * 10
    return LogNorm(vmin=lo, vmax=hi), plt.get_cmap("plasma_r")


_GAMMA_MARKERS = "os^DvP*X"

#: ``quantity`` of :func:`plot_waves_dispersion`: (column, axis label, log y)
WAVES_QUANTITIES = {
    "alpha_hat": ("alpha_hat", r"attenuation $\hat\alpha$ (per $d_{small}$)", True),
    "c_hat": ("c_hat", r"phase speed $\hat c = \hat\omega/\hat k$", False),
    "c_over_cL": ("c_over_cL", r"$\hat c / \hat c_L$", False),
}


def plot_waves_dispersion(by_pressure, summary=None, quantity: str = "alpha_hat", ax=None, reference: bool = True):
    """One panel of thesis Figs. 4.8/4.9: a quantity against ω̂γ̂, coloured by P̂, marker by γ̂.

    Reliable (P̂, ω̂, γ̂) points of ``by_pressure`` (:func:`analysis.results.waves_by_pressure`) are
    drawn as filled markers with the std over seeds as error bars.  Every seed of a point that is
    not reliable is drawn from ``summary`` as a hollow grey marker (a flag, never data).  The
    reference is the 1D chain of unit grains (spacing 1, κ = m = 1, exact lattice dispersion,
    :func:`analysis.theory.q_hat_lattice`), one grey line per γ̂: α̂ = Im q̂, ĉ = ω̂/Re q̂ (its
    c/c₀ in the ĉ/c_L panel).

    Parameters
    ----------
    by_pressure : pandas.DataFrame
    summary : pandas.DataFrame, optional
        The per-seed ``summary.csv`` (for the flagged points).
    quantity : ``alpha_hat``, ``c_hat`` or ``c_over_cL``
    ax : matplotlib Axes, optional
    """
    column, label, log_y = WAVES_QUANTITIES[quantity]
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    norm, cmap = _pressure_colours(by_pressure["pressure"])
    gammas = sorted(set(by_pressure["gamma_hat"]))
    markers = {g: _GAMMA_MARKERS[i % len(_GAMMA_MARKERS)] for i, g in enumerate(gammas)}
    if reference:
        for g in gammas:
            w = np.geomspace(by_pressure["omega_hat"].min() / 1.5, min(by_pressure["omega_hat"].max() * 1.2, 1.99), 200)
            q = q_hat_lattice(w, g) if g > 0 else np.asarray(w, complex)
            y = {"alpha_hat": q.imag, "c_hat": w / q.real, "c_over_cL": w / q.real}[quantity]
            ax.plot(w * g, y, "-", color="0.6", lw=0.9, zorder=1)
        ax.plot([], [], "-", color="0.6", label="1D chain (exact lattice), per γ̂")
    good = by_pressure[by_pressure["reliable"].astype(bool)]
    for (p, g), sub in good.groupby(["pressure", "gamma_hat"]):
        sub = sub.sort_values("omega_gamma")
        colour = cmap(norm(p))
        std = sub[f"{column}_std"].to_numpy(float)
        ax.errorbar(sub["omega_gamma"], sub[column], yerr=np.where(np.isfinite(std), std, 0.0), fmt=markers[g] + "-",
                    color=colour, mec="k", mew=0.4, ms=5, lw=0.8, capsize=2, zorder=3)
    if summary is not None:
        frame = summary.copy()
        frame["c_over_cL"] = frame["c_hat"] / frame["c_L_hat"]
        flagged_keys = by_pressure.loc[~by_pressure["reliable"].astype(bool), ["pressure", "omega_hat", "gamma_hat"]]
        flagged = frame.merge(flagged_keys, on=["pressure", "omega_hat", "gamma_hat"])
        flagged = flagged[np.isfinite(flagged[column]) & ((flagged[column] > 0) if log_y else True)]
        for g, sub in flagged.groupby("gamma_hat"):
            ax.scatter(sub["omega_gamma"], sub[column], marker=markers.get(g, "o"), facecolors="none",
                       edgecolors="0.55", s=22, lw=0.8, zorder=2)
        if len(flagged):
            ax.scatter([], [], marker="o", facecolors="none", edgecolors="0.55", label="unreliable fit (flag, per seed)")
    for g in gammas:
        ax.plot([], [], markers[g], color="0.3", ls="none", label=f"γ̂ = {g:g}")
    ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    elif len(good):  # flagged values can be anywhere: the axis follows the data (flags beyond are clipped)
        ax.set_ylim(min(0.9 * float(good[column].min()), 0.9), 1.25 * float(good[column].max()))
    ax.set(xlabel=r"$\hat\omega\hat\gamma$", ylabel=label)
    ax.grid(alpha=0.3, which="both")
    return ax


def waves_dispersion_figure(by_pressure, summary=None, title: str = "", axes=None):
    """Thesis Figs. 4.8/4.9 for a waves sweep: α̂, ĉ and ĉ/c_L against ω̂γ̂ (three panels, on
    ``axes`` if given, else a new figure); returns the Figure."""
    if axes is None:
        _, axes = plt.subplots(1, 3, figsize=(16, 4.6), constrained_layout=True)
    fig = axes[0].figure
    for ax, quantity in zip(axes, ("alpha_hat", "c_hat", "c_over_cL")):
        plot_waves_dispersion(by_pressure, summary, quantity, ax=ax)
    axes[2].axhline(1.0, color="k", lw=0.6, ls=":")
    axes[0].legend(fontsize=7, loc="lower right")
    norm, cmap = _pressure_colours(by_pressure["pressure"])
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=list(axes), label=r"$\hat P$")
    fig.suptitle(title or "mean ± std over seeds; hollow grey: unreliable fits (flags, not data)", fontsize=10)
    return fig


# ---- the ensemble-coherent campaign (analysis.coherent, analysis.coherent_campaign) ----------

def _gamma_palette(gammas):
    """One colour per γ̂ (viridis, low γ̂ dark)."""
    gammas = sorted(set(float(g) for g in gammas))
    cmap = plt.get_cmap("viridis")
    return {g: cmap(0.1 + 0.75 * i / max(len(gammas) - 1, 1)) for i, g in enumerate(gammas)}


def _coherent_points(ax, sub, column, err_column, colour, label):
    """Reliable points filled with error bars, the rest hollow (flags) at their fitted values."""
    sub = sub.sort_values("omega_hat")
    good = sub[sub["reliable"].astype(bool)]
    bad = sub[~sub["reliable"].astype(bool) & np.isfinite(sub[column]) & (sub[column] > 0)]
    ax.errorbar(good["omega_hat"], good[column], yerr=good[err_column].fillna(0.0).to_numpy(float), fmt="o-",
                color=colour, ms=4.5, lw=0.9, capsize=2, label=label, zorder=3)
    ax.scatter(bad["omega_hat"], bad[column], marker="o", facecolors="none", edgecolors=colour, s=22, lw=0.8, zorder=2)


def plot_coherent_attenuation(coherent, pressure: float, crossover=None, ax=None):
    """Thesis Fig. 4.8 from the ensemble-coherent wave: α̂(ω̂) at one P̂ for every γ̂, with guide lines.

    Reliable points of ``waves_coherent.csv`` (``coherent``) are filled with their jackknife errors,
    the others hollow (flags, not data).  Guide lines: α̂ ∝ ω̂² through the lowest reliable point of
    the largest γ̂ and α̂ ∝ ω̂^½ through its highest.  The crossover ω̂* of each γ̂ that has one
    (``crossover``: :func:`analysis.coherent_campaign.crossover_table`) is a vertical line with its
    ± error band.

    Parameters
    ----------
    coherent : pandas.DataFrame
    pressure : float
        P̂ of the panel.
    crossover : pandas.DataFrame, optional
    ax : matplotlib Axes, optional
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(5.2, 4.2), constrained_layout=True)
    table = coherent[np.isclose(coherent["pressure"], pressure)]
    colours = _gamma_palette(table["gamma_hat"])
    for g, sub in table.groupby("gamma_hat"):
        _coherent_points(ax, sub, "alpha_hat", "alpha_hat_err", colours[g], f"γ̂ = {g:g}")
    good = table[table["reliable"].astype(bool)]
    if len(good):
        top = good[good["gamma_hat"] == good["gamma_hat"].max()].sort_values("omega_hat")
        w = np.geomspace(table["omega_hat"].min(), table["omega_hat"].max(), 50)
        w0, a0 = float(top["omega_hat"].iloc[0]), float(top["alpha_hat"].iloc[0])
        w1, a1 = float(top["omega_hat"].iloc[-1]), float(top["alpha_hat"].iloc[-1])
        ax.plot(w, a0 * (w / w0) ** 2, "k--", lw=0.7, label=r"$\propto\hat\omega^2$")
        ax.plot(w, a1 * (w / w1) ** 0.5, "k:", lw=0.9, label=r"$\propto\hat\omega^{1/2}$")
    if crossover is not None:
        rows = crossover[np.isclose(crossover["pressure"], pressure)]
        for r in rows.itertuples():
            if not np.isfinite(r.omega_star):
                continue
            colour = colours.get(float(r.gamma_hat), "k")
            ax.axvline(r.omega_star, color=colour, lw=1.0, ls="-.")
            if np.isfinite(r.omega_star_err):
                ax.axvspan(r.omega_star - r.omega_star_err, r.omega_star + r.omega_star_err, color=colour, alpha=0.15)
            ax.plot([], [], "-.", color=colour, label=f"ω̂γ̂* = {_plain(r.omega_gamma_star, r.omega_gamma_star_err)}"
                                                        f" (γ̂ = {r.gamma_hat:g})")
    ax.set(xscale="log", yscale="log", xlabel=r"$\hat\omega$", ylabel=r"coherent $\hat\alpha$ (per $d_{small}$)",
           title=f"P̂ = {pressure:g}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left")
    return ax


def _plain(value, err):
    return f"{value:.3g} ± {err:.2g}" if np.isfinite(err) else f"{value:.3g}"


def plot_coherent_speed(coherent, c_l: dict, pressure: float, ax=None):
    """Thesis Fig. 4.9 from the ensemble-coherent wave: ĉ(ω̂)/c_L at one P̂ for every γ̂.

    ``c_l`` maps P̂ to the packings' mean static longitudinal speed ĉ_L (``summary.csv``'s
    ``c_L_hat``, :mod:`analysis.elastic`); error bars are ĉ's jackknife errors over c_L (its own
    seed-to-seed spread is not added).  Reliable points filled, the rest hollow.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(5.2, 4.2), constrained_layout=True)
    table = coherent[np.isclose(coherent["pressure"], pressure)].copy()
    c_ref = float(c_l[pressure])
    table["c_over_cL"] = table["c_hat"] / c_ref
    table["c_over_cL_err"] = table["c_hat_err"] / c_ref
    colours = _gamma_palette(table["gamma_hat"])
    for g, sub in table.groupby("gamma_hat"):
        _coherent_points(ax, sub, "c_over_cL", "c_over_cL_err", colours[g], f"γ̂ = {g:g}")
    ax.axhline(1.0, color="k", lw=0.6, ls=":")
    good = table[table["reliable"].astype(bool)]
    if len(good):
        ax.set_ylim(min(0.9 * float(good["c_over_cL"].min()), 0.9), 1.15 * float(good["c_over_cL"].max()))
    ax.set(xscale="log", xlabel=r"$\hat\omega$", ylabel=r"coherent $\hat c/\hat c_L$",
           title=f"P̂ = {pressure:g} (ĉ_L = {c_ref:.3f})")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return ax


def plot_coherent_fraction(profiles, point: dict, ax=None):
    """The coherent-intensity fraction |⟨Z⟩|²/⟨|Z|²⟩ along x at one point, and where the window ends.

    From ``waves_coherent_profiles.csv`` (``profiles``); ``point`` gives ``pressure``, ``omega_hat``,
    ``gamma_hat``.  Also drawn: the incoherent remainder of the n-seed mean over ⟨|Z|²⟩ (what the
    coherent intensity must dominate, :func:`analysis.coherent.coherent_extent`), and the window's slabs.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    sub = profiles[np.isclose(profiles["pressure"], point["pressure"])
                   & np.isclose(profiles["omega_hat"], point["omega_hat"])
                   & np.isclose(profiles["gamma_hat"], point["gamma_hat"])].sort_values("x")
    total = sub["total_intensity"].to_numpy(float)
    ax.semilogy(sub["x"], sub["coherent_intensity"] / total, "-", color="C0", lw=1.1,
                label=r"$|\langle Z\rangle|^2/\langle|Z|^2\rangle$ (coherent fraction)")
    ax.semilogy(sub["x"], sub["incoherent_of_mean"] / total, "-", color="C3", lw=0.8,
                label="incoherent remainder of the n-seed mean")
    inside = sub[sub["in_window"].astype(bool)]
    if len(inside):
        ax.axvspan(float(inside["x_lo"].min()), float(inside["x_lo"].max()) + 1.0, color="C2", alpha=0.12,
                   label="fit window (coherent dominates 4×)")
    ax.set(xlabel=r"$x$ from the driven face ($d_{small}$)", ylabel="fraction of the total intensity",
           title=f"P̂ = {point['pressure']:g}, ω̂ = {point['omega_hat']:g}, γ̂ = {point['gamma_hat']:g}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return ax


def coherent_campaign_figure(coherent, crossover=None, c_l: dict | None = None, quantity: str = "alpha"):
    """One panel per P̂ (highest first): :func:`plot_coherent_attenuation` (``quantity="alpha"``) or
    :func:`plot_coherent_speed` (``"speed"``, needs ``c_l``); returns the Figure."""
    pressures = sorted(set(coherent["pressure"]), reverse=True)
    fig, axes = plt.subplots(1, len(pressures), figsize=(5.2 * len(pressures), 4.4), constrained_layout=True,
                             sharey=quantity == "alpha", squeeze=False)
    for ax, p in zip(axes[0], pressures):
        if quantity == "alpha":
            plot_coherent_attenuation(coherent, p, crossover, ax=ax)
        else:
            plot_coherent_speed(coherent, c_l, p, ax=ax)
    fig.suptitle("ensemble-coherent wave: jackknife errors over seeds; hollow: not reliable (flags, not data)",
                 fontsize=10)
    return fig


def _bulk_field(result):
    g = result.grains()
    keep = (np.asarray(g["walls"]) == 0) & ~np.asarray(g["rattler"], bool)
    z = g["amplitude"] / result.parameters["amplitude"]
    return g["x0"][keep], z[keep], np.asarray(g["used"], bool)[keep]


def plot_waves_displacement(result, ax=None, title: str = ""):
    """Thesis Figs. 4.6/4.7: the in-phase displacement Re Z/A of every bulk grain against x₀.

    Re Z/A is the x-displacement at the drive's phase t̂ = 0 of a period in steady state
    (u = Re(Z e^{−iω̂t̂})), a snapshot of the wave; rattlers and walls are left out, the fit
    window's grains are dark.  The x axis ends where |Z| has fallen below 1 % of its largest value.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 3.2), constrained_layout=True)
    x, z, used = _bulk_field(result)
    ax.plot(x[~used], z.real[~used], ".", ms=2, color="0.7", label="outside the fit window")
    ax.plot(x[used], z.real[used], ".", ms=2, color="C0", label="fit window")
    visible = np.abs(z) > 1e-2 * np.abs(z).max()  # the axis ends where the wave has decayed to 1 %
    if visible.any():
        ax.set_xlim(float(x.min()) - 1.0, min(float(x.max()) + 1.0, float(np.percentile(x[visible], 99)) + 10.0))
    p = result.parameters
    ax.set(xlabel=r"initial position $x_0$ ($d_{small}$)", ylabel=r"Re $Z/A$",
           title=title or f"P̂ = {p['pressure']:g}, seed {p['seed']}, ω̂ = {p['omega_hat']:g}, γ̂ = {p['gamma_hat']:g} "
                          f"({p['engine']})")
    ax.title.set_fontsize(9)
    return ax


def plot_waves_amplitude(result, ax=None, title: str = ""):
    """Thesis Fig. 5.2: |Z|/A of every bulk grain against x₀, the slab medians and the fitted decay.

    The line is exp(b − α̂x) over the fit window, b the least-squares intercept of ln|Z| of the
    used slabs with the fitted slope.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 3.2), constrained_layout=True)
    x, z, used = _bulk_field(result)
    amplitude = np.abs(z)
    ax.semilogy(x, amplitude, ".", ms=2, color="0.65", label="grains")
    slabs = result.slabs()
    f = result.fit
    log_amp = np.asarray(slabs["log_amplitude"], float) - math.log(result.parameters["amplitude"])  # of |Z|/A
    ax.semilogy(slabs["x"], np.exp(log_amp), "o", ms=3, mfc="none", color="C1", label="slab medians")
    keep = np.asarray(slabs["used"], bool) if "used" in slabs else np.ones(len(slabs["x"]), bool)
    alpha = float(f.get("alpha_hat", math.nan))
    if keep.any() and math.isfinite(alpha):
        b = float(np.mean(log_amp[keep] + alpha * slabs["x"][keep]))
        xs = np.array([f["fit_x_min"], f["fit_x_max"]])
        ax.semilogy(xs, np.exp(b - alpha * xs), "k-", lw=1.5,
                    label=f"fit: α̂ = {alpha:.4g} ± {f.get('alpha_hat_err', math.nan):.2g}"
                          f"{'' if f.get('reliable', False) else ' (unreliable)'}")
    floor = amplitude[amplitude > 0]
    if len(floor):
        ax.set_ylim(bottom=max(floor.min(), amplitude.max() * 1e-12))
    p = result.parameters
    ax.set(xlabel=r"initial position $x_0$ ($d_{small}$)", ylabel=r"$|Z|/A$",
           title=title or f"P̂ = {p['pressure']:g}, seed {p['seed']}, ω̂ = {p['omega_hat']:g}, γ̂ = {p['gamma_hat']:g}")
    ax.title.set_fontsize(9)
    ax.legend(fontsize=7)
    return ax


def waves_field_figure(results, kind: str = "displacement", title: str = ""):
    """One panel per run (e.g. high and low pressure) of :func:`plot_waves_displacement`
    (``kind="displacement"``, Figs. 4.6/4.7) or :func:`plot_waves_amplitude` (``"amplitude"``, Fig. 5.2)."""
    plot = {"displacement": plot_waves_displacement, "amplitude": plot_waves_amplitude}[kind]
    fig, axes = plt.subplots(len(results), 1, figsize=(10, 2.9 * len(results)), constrained_layout=True,
                             squeeze=False)
    for ax, result in zip(axes[:, 0], results):
        plot(result, ax=ax)
    if kind == "displacement":
        axes[0, 0].legend(fontsize=7, markerscale=4)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_grain_motion(time: np.ndarray, displacement: np.ndarray, depths, axes, title: str = "",
                      drive_period: float | None = None) -> None:
    """Thesis Fig. 5.1: x-displacement against t̂ of a few grains, one per axis, deepest last.

    Parameters
    ----------
    time : (n_frames,) array
        t̂.
    displacement : (n_frames, n_grains) array
        u_x of each grain (any unit; the y label says "u/A" when the caller scales by A).
    depths : sequence of float
        Each grain's initial distance from the driven face, d_small (the panel label).
    axes : sequence of matplotlib axes, one per grain
    title : str
        Drawn above the first axis.
    drive_period : float, optional
        If given, the x label also gives t̂ in drive periods.
    """
    for k, ax in enumerate(axes):
        ax.plot(time, displacement[:, k], lw=0.5, color="C0")
        ax.set_ylabel("u/A")
        ax.text(0.01, 0.85, f"x₀ − x_wall = {depths[k]:.0f} d", transform=ax.transAxes, fontsize=8)
    if title:
        axes[0].set_title(title, fontsize=9)
    label = "t̂"
    if drive_period:
        label += f" (drive period {drive_period:.3g})"
    axes[-1].set_xlabel(label)


#: Depths (fractions of the fit window, from its start) of the grains drawn by :func:`waves_grain_motion_figure`.
GRAIN_MOTION_FRACTIONS = (0.0, 0.33, 0.67, 1.0)


def waves_grain_motion_figure(results, title: str = ""):
    """Thesis Fig. 5.1 from waves runs: x(t)/A of four backbone grains at depths spread over each
    run's fit window (:data:`GRAIN_MOTION_FRACTIONS`), one column per run.

    A LAMMPS run with ``waves.record: run`` shows the whole run from t̂ = 0 (start-up, transit,
    lock-in); with the default ``lockin`` only the recorded lock-in periods.  A run without a time
    signal (``engine: linear``) gets a panel saying so.
    """
    results = list(results)
    rows = len(GRAIN_MOTION_FRACTIONS)
    fig, axes = plt.subplots(rows, max(1, len(results)), figsize=(5.5 * max(1, len(results)), 1.8 * rows),
                             squeeze=False, constrained_layout=True)
    for col, result in enumerate(results):
        p, f = result.parameters, result.fit
        time, displacement = result.signal()
        head = (f"P̂ = {p['pressure']:g}, seed {p['seed']}, ω̂ = {p['omega_hat']:g}, γ̂ = {p['gamma_hat']:g}, "
                f"ramp {p['ramp_periods']} periods, absorber {p['absorber_length']:g} d")
        if len(time) == 0:
            axes[0, col].text(0.5, 0.5, f"{head}\nno time signal (engine {p.get('engine', 'linear')})",
                              ha="center", va="center", fontsize=8, transform=axes[0, col].transAxes)
            for ax in axes[:, col]:
                ax.set_axis_off()
            continue
        g = result.grains()
        x0, used = np.asarray(g["x0"], float), np.asarray(g["used"], bool)
        candidates = np.flatnonzero(used) if used.any() else np.flatnonzero(np.asarray(g["walls"]) == 0)
        lo, hi = float(f.get("fit_x_min", x0[candidates].min())), float(f.get("fit_x_max", x0[candidates].max()))
        if not (math.isfinite(lo) and math.isfinite(hi)):
            lo, hi = float(x0[candidates].min()), float(x0[candidates].max())
        picks = [int(candidates[np.argmin(np.abs(x0[candidates] - (lo + q * (hi - lo))))])
                 for q in GRAIN_MOTION_FRACTIONS]
        x_wall = float(result.plan.get("packing_x_left", x0.min()))
        plot_grain_motion(time, displacement[:, picks] / p["amplitude"], x0[picks] - x_wall, axes[:, col],
                          title=f"{head}; recorded: {p.get('record', 'lockin')}",
                          drive_period=2 * math.pi / p["omega_hat"])
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
