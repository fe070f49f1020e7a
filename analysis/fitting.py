"""Weighted least-squares fit of the long-wave granular model to sediment data.

Model
-----
The long-wavelength granular relation in physical units (thesis eqs. 2.4/2.5,
:func:`analysis.physical.granular_wavenumber`),

    q(f) = (ω / c₀) / √(1 − i f / f*),     ω = 2π f,

gives the phase speed c = ω / Re q and the attenuation 8.686 Im q (dB/m).
The parameters are c₀ (m/s, the low-frequency speed) and f* (Hz, the
crossover); either can be held fixed.  The speed is compared to the data as
c / c_water with c_water given (default 1500 m/s).

Data
----
A CSV with the columns

* ``frequency_hz`` (required), f in Hz;
* ``speed_ratio``, c / c_water (dimensionless);
* ``attenuation_db_per_m``, α in dB/m;
* optional ``speed_ratio_err`` and ``attenuation_db_per_m_err``, 1σ
  uncertainties in the same units.

Either measured column may be absent or blank on a row; a row contributes one
residual per non-blank measurement.  Extra columns are ignored.

Weights and uncertainties
-------------------------
χ² = Σ ((model − data) / σ)² over all used measurements.

* **Uncertainties given** (every used measurement has a positive σ): the
  weights are 1/σ² and the parameter covariance is (JᵀJ)⁻¹ with J the
  Jacobian of the weighted residuals at the optimum, **not scaled** by the
  reduced χ².  The reported errors then trust the stated σ, and χ²/dof is a
  goodness-of-fit test of model plus σ.
* **No uncertainties given** (no error column, or all blank): a constant
  *fractional* error is assumed for every measurement, σᵢ = s·|dataᵢ| with s
  unknown (attenuation spans decades, so absolute unit weights would be
  dominated by the highest frequencies).  The covariance (JᵀJ)⁻¹ is then
  **scaled by χ²/dof**, which is the least-squares estimate of s².
* A mixture (σ on some used measurements but not others) is ambiguous and
  raises ``ValueError``.

The errors are 1σ from the linearised model at the optimum; for a held
parameter the error is 0 and it does not count in the degrees of freedom,
dof = n_points − (number of free parameters).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from analysis.atomic import atomic_write_text
from analysis.physical import C_WATER_M_S, granular_curves

__all__ = ["FitResult", "load_sediment_csv", "fit_granular", "fit_csv", "FREQUENCY", "SPEED", "ATTEN"]

FREQUENCY = "frequency_hz"
SPEED = "speed_ratio"
ATTEN = "attenuation_db_per_m"
SPEED_ERR = SPEED + "_err"
ATTEN_ERR = ATTEN + "_err"
#: The columns of a loaded data table, in order.
DATA_COLUMNS = (FREQUENCY, SPEED, ATTEN, SPEED_ERR, ATTEN_ERR)


def load_sediment_csv(path) -> pd.DataFrame:
    """Read a sediment data CSV into a frame with all five columns (NaN = blank).

    Parameters
    ----------
    path : str or path-like
        CSV file with at least ``frequency_hz`` and one of ``speed_ratio`` /
        ``attenuation_db_per_m`` (lines starting with ``#`` are comments).

    Returns
    -------
    pandas.DataFrame
        Columns frequency_hz, speed_ratio, attenuation_db_per_m,
        speed_ratio_err, attenuation_db_per_m_err (float, NaN where blank).

    Raises
    ------
    ValueError
        If ``frequency_hz`` is missing, if neither measured column is present,
        or if a frequency is blank / not positive.
    """
    raw = pd.read_csv(path, comment="#", skipinitialspace=True)
    raw.columns = [str(c).strip() for c in raw.columns]
    return _normalise(raw, source=str(path))


def _normalise(raw: pd.DataFrame, source: str = "data") -> pd.DataFrame:
    if FREQUENCY not in raw.columns:
        raise ValueError(
            f"{source}: required column '{FREQUENCY}' is missing (columns found: {list(raw.columns)})"
        )
    if SPEED not in raw.columns and ATTEN not in raw.columns:
        raise ValueError(f"{source}: need at least one of the columns '{SPEED}' or '{ATTEN}'")
    out = pd.DataFrame(index=raw.index)
    for col in DATA_COLUMNS:
        if col in raw.columns:
            out[col] = pd.to_numeric(raw[col], errors="raise").astype(float)
        else:
            out[col] = np.nan
    f = out[FREQUENCY].to_numpy()
    if np.any(~np.isfinite(f)) or np.any(f <= 0):
        bad = np.flatnonzero(~(np.isfinite(f) & (f > 0))).tolist()
        raise ValueError(f"{source}: '{FREQUENCY}' must be positive on every row (bad rows: {bad})")
    for col in (SPEED_ERR, ATTEN_ERR):
        err = out[col].to_numpy()
        if np.any(np.isfinite(err) & (err <= 0)):
            raise ValueError(f"{source}: '{col}' must be positive where given")
    return out


@dataclass
class FitResult:
    """Result of :func:`fit_granular` (all SI units; errors are 1σ).

    Attributes
    ----------
    f_star_hz, f_star_hz_err : float
        Crossover frequency f* and its error (Hz); error 0 if held fixed.
    c0_m_s, c0_m_s_err : float
        Long-wave speed c₀ and its error (m/s); error 0 if held fixed.
    chi2 : float
        χ² at the optimum (with the weights described in the module docs;
        for fractional weights it is Σ((model − data)/data)²).
    n_points : int
        Number of measurements used (speed plus attenuation values).
    dof : int
        n_points − number of free parameters.
    c_water : float
        Water sound speed (m/s) of the speed ratio.
    errors_given : bool
        Whether the data carried 1σ uncertainties.
    errors_scaled : bool
        Whether the parameter errors were scaled by √(χ²/dof).
    correlation : float
        Correlation coefficient of (c₀, f*) (NaN if one is fixed).
    fixed : dict
        Which parameters were held fixed.
    """

    f_star_hz: float
    f_star_hz_err: float
    c0_m_s: float
    c0_m_s_err: float
    chi2: float
    n_points: int
    dof: int
    c_water: float = C_WATER_M_S
    errors_given: bool = True
    errors_scaled: bool = False
    correlation: float = float("nan")
    fixed: dict = field(default_factory=dict)
    data: pd.DataFrame | None = field(default=None, repr=False, compare=False)

    @property
    def reduced_chi2(self) -> float:
        """χ² / dof (NaN if dof = 0)."""
        return self.chi2 / self.dof if self.dof > 0 else float("nan")

    def as_dict(self) -> dict:
        """JSON-ready dictionary of the scalars (no data)."""
        out = {k: v for k, v in asdict(self).items() if k != "data"}
        out["reduced_chi2"] = self.reduced_chi2
        out["model"] = "q = (omega/c0)/sqrt(1 - i f/f_star)"
        for k, v in list(out.items()):
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
        return out

    def to_json(self, path=None, indent: int = 2) -> str:
        """Serialise :meth:`as_dict` and the fitted data; if ``path`` is given, write it atomically.

        ``data`` holds the five columns of :func:`load_sediment_csv` (one list each, null where
        blank), so the file alone reproduces the fit and its figure (:meth:`from_json`) wherever
        it is moved.  The file is written to a temporary sibling and moved into place
        (:func:`analysis.atomic.atomic_write_text`), so a reader never sees a half-written file.
        """
        out = self.as_dict()
        if self.data is not None:
            out["data"] = {col: [None if not math.isfinite(v) else float(v) for v in self.data[col]]
                           for col in DATA_COLUMNS}
        text = json.dumps(out, indent=indent, sort_keys=True) + "\n"
        if path is not None:
            atomic_write_text(path, text)
        return text

    @classmethod
    def from_json(cls, path) -> "FitResult":
        """The result written by :meth:`to_json` (``data`` None if the file has none)."""
        stored = json.loads(Path(path).read_text())
        names = {f.name for f in fields(cls)} - {"data"}
        values = {k: (math.nan if v is None else v) for k, v in stored.items() if k in names}
        data = stored.get("data")
        frame = None if data is None else pd.DataFrame({col: np.array(data[col], dtype=float)
                                                        for col in DATA_COLUMNS})
        return cls(**values, data=frame)

    def plot(self, ax=None, frequency_hz=None):
        """Data with error bars and the fitted curve (thesis Figs. 2.3/2.4 style).

        Parameters
        ----------
        ax : sequence of two matplotlib Axes, optional
            (speed-ratio axes, attenuation axes); a new 2-panel figure if None.
        frequency_hz : array_like, optional
            Frequencies of the model line; default spans the data ×/÷ 3.

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(2, 1, figsize=(6.0, 7.0), sharex=True, constrained_layout=True)
        ax_c, ax_a = ax
        fig = ax_c.figure
        data = self.data
        if frequency_hz is None:
            if data is not None and len(data):
                lo, hi = data[FREQUENCY].min() / 3.0, data[FREQUENCY].max() * 3.0
            else:
                lo, hi = 10.0, 1e6
            frequency_hz = np.logspace(math.log10(lo), math.log10(hi), 300)
        model = granular_curves(frequency_hz, self.c0_m_s, self.f_star_hz, self.c_water)
        label = (
            f"granular fit: $c_0$ = {self.c0_m_s:.4g} ± {self.c0_m_s_err:.2g} m/s, "
            f"$f^*$ = {self.f_star_hz / 1e3:.3g} ± {self.f_star_hz_err / 1e3:.2g} kHz"
        )
        ax_c.plot(model.frequency_hz, model.speed_ratio, "-", color="C1", label=label)
        ax_a.plot(model.frequency_hz, model.attenuation_db_per_m, "-", color="C1", label="granular fit")
        if data is not None:
            m = data[SPEED].notna()
            if m.any():
                ax_c.errorbar(data[FREQUENCY][m], data[SPEED][m], yerr=data[SPEED_ERR][m].fillna(0.0),
                              fmt="o", ms=4, color="C0", capsize=2, label="data")
            m = data[ATTEN].notna()
            if m.any():
                ax_a.errorbar(data[FREQUENCY][m], data[ATTEN][m], yerr=data[ATTEN_ERR][m].fillna(0.0),
                              fmt="o", ms=4, color="C0", capsize=2, label="data")
        ax_c.set_xscale("log")
        ax_a.set_xscale("log")
        ax_a.set_yscale("log")
        ax_c.set_ylabel(f"sound speed ratio $c/c_w$ ($c_w$ = {self.c_water:g} m/s)")
        ax_a.set_ylabel("attenuation (dB/m)")
        ax_a.set_xlabel("frequency (Hz)")
        ax_c.legend(fontsize="small")
        ax_a.legend(fontsize="small")
        ax_c.set_title(f"χ²/dof = {self.chi2:.3g}/{self.dof}" + (" (errors scaled)" if self.errors_scaled else ""))
        return fig




def _model(f, c0, f_star, c_water):
    cur = granular_curves(f, c0, f_star, c_water)
    return cur.speed_ratio, cur.attenuation_db_per_m


def fit_granular(
    data,
    c_water: float = C_WATER_M_S,
    c0: float | None = None,
    f_star_hz: float | None = None,
    fix_c0: bool = False,
    fix_f_star: bool = False,
) -> FitResult:
    """Fit (c₀, f*) of the long-wave granular model by weighted least squares.

    Parameters
    ----------
    data : pandas.DataFrame or str or path-like
        Data frame with the CSV columns (see module docs) or a CSV path.
    c_water : float
        Water sound speed in m/s for c/c_water (default 1500).
    c0 : float, optional
        Starting value of c₀ (m/s), or its value if ``fix_c0``.  Default: the
        lowest-frequency speed ratio × c_water, or 1600 m/s without speeds.
    f_star_hz : float, optional
        Starting value of f* (Hz), or its value if ``fix_f_star``.  Default: the
        best of a log grid from 1 Hz to 10 MHz.
    fix_c0, fix_f_star : bool
        Hold that parameter at the given value (which is then required).

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        Bad data (see :func:`load_sediment_csv`), a fixed parameter without a
        value, both parameters fixed, mixed given/missing uncertainties, or
        fewer measurements than free parameters.
    """
    if not isinstance(data, pd.DataFrame):
        data = load_sediment_csv(data)
    else:
        data = _normalise(data.copy())
    if not (c_water > 0 and math.isfinite(c_water)):
        raise ValueError(f"c_water must be positive, got {c_water!r}")
    if fix_c0 and c0 is None:
        raise ValueError("fix_c0=True needs a value for c0")
    if fix_f_star and f_star_hz is None:
        raise ValueError("fix_f_star=True needs a value for f_star_hz")
    if fix_c0 and fix_f_star:
        raise ValueError("nothing to fit: both c0 and f_star_hz are fixed")

    f = data[FREQUENCY].to_numpy()
    use_c = data[SPEED].notna().to_numpy()
    use_a = data[ATTEN].notna().to_numpy()
    y_c = data[SPEED].to_numpy()[use_c]
    y_a = data[ATTEN].to_numpy()[use_a]
    s_c = data[SPEED_ERR].to_numpy()[use_c]
    s_a = data[ATTEN_ERR].to_numpy()[use_a]
    sigma = np.concatenate([s_c, s_a])
    n_points = int(use_c.sum() + use_a.sum())
    n_free = 2 - int(fix_c0) - int(fix_f_star)
    if n_points < n_free:
        raise ValueError(f"only {n_points} measurements for {n_free} free parameters")

    have = np.isfinite(sigma)
    if have.all() and n_points:
        errors_given = True
    elif not have.any():
        errors_given = False
        sigma = np.abs(np.concatenate([y_c, y_a]))
        if np.any(sigma == 0):
            raise ValueError("a measured value is 0: fractional weights need non-zero data; give uncertainties")
    else:
        missing = []
        if not np.isfinite(s_c).all():
            missing.append(SPEED_ERR)
        if not np.isfinite(s_a).all():
            missing.append(ATTEN_ERR)
        raise ValueError(
            f"uncertainties are given for some measurements but {missing} is blank or absent where its "
            "measurement is present; give a 1σ for every measurement or for none"
        )
    y = np.concatenate([y_c, y_a])
    f_c, f_a = f[use_c], f[use_a]

    def residuals_full(c0_value, fs_value):
        ratio_c, _ = _model(f_c, c0_value, fs_value, c_water) if len(f_c) else (np.empty(0), None)
        _, att_a = _model(f_a, c0_value, fs_value, c_water) if len(f_a) else (None, np.empty(0))
        return (np.concatenate([ratio_c, att_a]) - y) / sigma

    # starting values
    if c0 is None:
        if use_c.any():
            c0 = float(y_c[np.argmin(f_c)] * c_water)
        else:
            c0 = 1600.0
    if f_star_hz is None:
        grid = np.logspace(0.0, 7.0, 71)
        chi = [np.sum(residuals_full(c0, g) ** 2) for g in grid]
        f_star_hz = float(grid[int(np.argmin(chi))])
    c0 = float(c0)
    f_star_hz = float(f_star_hz)

    # Fit in log parameters (keeps them positive, well scaled); the covariance
    # is then transformed back exactly for the linearised errors: σ_p = p σ_ln p.
    names = [n for n, fixed in (("c0", fix_c0), ("f_star", fix_f_star)) if not fixed]
    start = {"c0": c0, "f_star": f_star_hz}

    def unpack(x):
        vals = dict(start)
        for name, xi in zip(names, x):
            vals[name] = math.exp(xi)
        return vals

    def fun(x):
        v = unpack(x)
        return residuals_full(v["c0"], v["f_star"])

    x0 = np.log([start[n] for n in names])
    sol = least_squares(fun, x0, method="lm", xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000)
    if not sol.success:
        raise RuntimeError(f"least_squares did not converge: {sol.message}")
    best = unpack(sol.x)
    chi2 = float(np.sum(sol.fun**2))
    dof = n_points - n_free

    jac = np.asarray(sol.jac, dtype=float)
    cov_log = np.linalg.inv(jac.T @ jac)
    errors_scaled = not errors_given
    if errors_scaled:
        if dof <= 0:
            cov_log = np.full_like(cov_log, np.nan)
        else:
            cov_log = cov_log * (chi2 / dof)
    values = np.array([best[n] for n in names])
    cov = cov_log * np.outer(values, values)
    err = dict.fromkeys(("c0", "f_star"), 0.0)
    for i, name in enumerate(names):
        err[name] = float(math.sqrt(cov[i, i])) if np.isfinite(cov[i, i]) else float("nan")
    corr = float(cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1])) if n_free == 2 else float("nan")

    return FitResult(
        f_star_hz=float(best["f_star"]),
        f_star_hz_err=err["f_star"],
        c0_m_s=float(best["c0"]),
        c0_m_s_err=err["c0"],
        chi2=chi2,
        n_points=n_points,
        dof=int(dof),
        c_water=float(c_water),
        errors_given=errors_given,
        errors_scaled=errors_scaled,
        correlation=corr,
        fixed={"c0_m_s": bool(fix_c0), "f_star_hz": bool(fix_f_star)},
        data=data,
    )


def fit_csv(path, c_water: float = C_WATER_M_S, **kwargs) -> FitResult:
    """:func:`fit_granular` on a CSV file path (keyword arguments passed on)."""
    return fit_granular(load_sediment_csv(path), c_water=c_water, **kwargs)
