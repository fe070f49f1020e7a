"""Numerical health of one chain run: energy balance, finiteness, contact openings.

Energy balance
--------------
The deck (``lammps_inputs/chain.lmp``, "numerical health") sums over every step
n = 1..N, independently of each other,

* the drive work  W = Σ_n F^n (u^{n+1} − u^{n−1})/2, F the force of the driven
  grain on grain 2, u the imposed displacement;
* the dashpot loss D = Σ_n Δt γ Σ_c a_c(a_c + b_c)/2, a_c and b_c the compression
  rates of contact c at the half steps n−½ and n+½ (LAMMPS sums the full-step form
  Δt γ Σ_c c_c², c = (a + b)/2, which differs from it only by the end term
  −Δtγ/4 Σ_c (b_N² − a_1²) added here; contact 1 is summed exactly in the deck).

LAMMPS' velocity Verlet is a leapfrog for the half-step velocities: for every
integrated grain ½m(v^{n+½})² − ½m(v^{n−½})² = f^n·(x^{n+1} − x^{n−1})/2 exactly,
and for a Hookean contact Σ_n κδ^n(δ^{n+1} − δ^{n−1})/2 telescopes to
Ũ^{N+½} − Ũ^{½} with Ũ^{n+½} = ½κ Σ_c δ_c^n δ_c^{n+1}.  The dashpot force at step n
uses v^{n−½}, so its work is exactly −D.  Hence, in exact arithmetic,

    W = D + (K^{N+½} − K^{½}) + (Ũ^{N+½} − Ũ^{½}),   K^{n+½} = Σ_mobile ½m(v^{n+½})²,

with no O(Δt) error: the residual is round-off.  The end states come from
``initial.dump`` (x) and ``final.dump`` (x, v, f at full precision); v^{N+½} =
v^N + Δt f^N/(2m), x^{N+1} = x^N + Δt v^{N+½}, and the driven grain's u^1, u^{N+1}
are printed by the deck.

Sampled sums (continuous drive)
-------------------------------
Evaluating W^n and D^n every step costs 1.6–2× the run (docs/performance.md), so the deck
samples them every k = ``health_every`` steps (32 per drive period, ``grainsound.chain.plan.health_stride``) and
writes the samples to ``health.txt``.  The rectangle rule R = k Σ_m g(mk) differs from the
step sum S = Σ_{n=1..N} g(n) by a boundary term only: the run starts from rest with a smooth
ramp (g and its first derivatives vanish at n = 0) and ends after whole periods in the
discrete steady state, which is exactly periodic (P steps) because the integrated chain is a
linear time-invariant map driven with a whole number of steps per period.  For the periodic
end state g(n) = Σ_h c_h e^{iθ_h n}, θ_h = 2πh/P, the boundary term is (Euler–Maclaurin
summed per harmonic)

    S − R = Σ_h c_h C(θ_h),  C(θ) = e^{iθ}/(e^{iθ} − 1) − k e^{ikθ}/(e^{ikθ} − 1),  C(0) = (1 − k)/2,

with c_h fitted to the last periods' samples together with a quadratic drift q for the part
that is not yet periodic, which adds (1 − k)/2 q(N) + (1 − k²)/12 q'(N)
(:func:`strided_sum_correction`).  It is exact for every harmonic below the samples' Nyquist
frequency (W and D of a linear chain driven at ω̂ hold the harmonics 0 and 2ω̂); what remains is
the part of g that is not yet periodic at the end (transients still in the chain) and the
kink of the ramp's second derivative.  Measured against every-step sums on the 9-point
performance sweep (docs/performance.md): D within 7·10⁻⁹, W within 1.6·10⁻⁷ (γ̂ = 40, where W is
mostly dashpot work and the kink matters most), so ``energy_ok`` keeps its 10⁻⁶.  W's preload share
κδ0 Σ_n (u^{n+1} − u^{n−1})/2 telescopes and is taken exactly, never through this term.  With k = 1
(pulses, which end in no periodic state) C vanishes and the sums are the every-step sums.
``contacts_opened`` counts (contact, step) events at every step (the deck's own every-step
average, whatever the stride of W and D): an opening between samples is not caught by the energy
balance (with γ̂ = 0 it dissipates nothing), so it is counted directly.

Tolerance: ``energy_ok`` requires |residual| ≤ ENERGY_RTOL·max(|W|, D) +
ROUNDOFF_ULPS·ε·(Ũ^{½} + Ũ^{N+½}).  The second term is the round-off floor of the
elastic sums, which carry the static preload ½κδ0² per contact (≈ 0.6 for the demo,
against W ≈ 10⁻⁷); measured residuals are 2·10⁻¹⁶ absolute, 3·10⁻¹⁰–10⁻⁹ relative for
A = 10⁻⁴ (``scripts/studies/energy_balance.py``).  ENERGY_RTOL = 10⁻⁶ sits three decades
above that and far below any physical error (an O(Δt) bookkeeping slip, a missed
contact, an opened contact whose dashpot stops working, is 10⁻⁴–10⁻²).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from analysis.signals import ChainSignal, lockin

__all__ = ["Health", "ENERGY_RTOL", "ROUNDOFF_ULPS", "read_dump_frame", "read_energy", "read_health_samples",
           "strided_sum_correction", "energy_balance",
           "open_contacts_in_signal", "signal_is_finite", "assess", "WAVES_ENERGY_RTOL", "read_wall_force",
           "waves_energy_balance"]

#: Relative tolerance of the energy balance (see the module docstring).
ENERGY_RTOL = 1.0e-6
#: Round-off allowance, in units of ε·(elastic energy including the preload).
ROUNDOFF_ULPS = 1.0e3
_EPS = float(np.finfo(float).eps)


@dataclass
class Health:
    """Health of one run (all scalars; stored in the run HDF5 ``/health`` and in summary.csv).

    Attributes
    ----------
    drive_work, dashpot_loss : float
        W and D summed by LAMMPS (every step, or every k steps plus the exact boundary term of the
        rectangle rule; D with the end term added).
    kinetic_start, kinetic_end, elastic_start, elastic_end : float
        Half-step kinetic energy of the integrated grains and elastic energy Ũ.
    energy_residual_abs : float
        W − D − ΔK − ΔŨ.
    energy_residual : float
        |W − D − ΔK − ΔŨ| / max(|W|, D).
    energy_tolerance : float
        The allowed absolute residual.
    energy_ok : bool
        Residual within tolerance (False if anything is non-finite).
    finite_ok : bool
        Signal, end state and fitted values all finite.
    contacts_opened : int
        (contact, step) events with overlap ≤ 0, counted by LAMMPS every k = ``health_every`` steps.
    contacts_opened_recorded : int
        The same count over the recorded frames only, from the signal.
    valid : bool
        ``energy_ok and finite_ok and contacts_opened == 0``.
    """

    drive_work: float = math.nan
    dashpot_loss: float = math.nan
    kinetic_start: float = math.nan
    kinetic_end: float = math.nan
    elastic_start: float = math.nan
    elastic_end: float = math.nan
    energy_residual_abs: float = math.nan
    energy_residual: float = math.nan
    energy_tolerance: float = math.nan
    energy_ok: bool = False
    finite_ok: bool = False
    contacts_opened: int = -1
    contacts_opened_recorded: int = -1
    valid: bool = False

    def as_dict(self) -> dict:
        return asdict(self)


def read_dump_frame(path: str | Path) -> np.ndarray:
    """The atom rows of the first frame of a text dump, sorted by id, as float64 (n_atoms, n_cols)."""
    lines = Path(path).read_text().splitlines()
    n_atoms = int(lines[3])
    rows = np.array([[float(tok) for tok in line.split()] for line in lines[9:9 + n_atoms]])
    if rows.shape[0] != n_atoms:
        raise ValueError(f"{path}: truncated dump frame")
    return rows[np.argsort(rows[:, 0])]


def read_energy(path: str | Path) -> dict:
    """``key value`` lines of the deck's ``energy.txt`` as floats."""
    out = {}
    for line in Path(path).read_text().splitlines():
        parts = line.split()
        if len(parts) == 2:
            out[parts[0]] = float(parts[1])
    return out


def read_health_samples(path: str | Path) -> np.ndarray:
    """Rows ``step w_step d_step open_step`` of the deck's ``health.txt`` (steps > 0, one per step)."""
    rows = np.loadtxt(path, comments="#", ndmin=2)
    rows = rows[rows[:, 0] > 0]
    _, keep = np.unique(rows[:, 0], return_index=True)
    return rows[np.sort(keep)]


#: Sampled sums: the end model is fitted over at most this many drive periods.
END_FIT_PERIODS = 4


def strided_sum_correction(steps: np.ndarray, values: np.ndarray, stride: int, steps_per_period: int,
                           periods: int = END_FIT_PERIODS) -> float:
    """S − R of the module docstring: the step sum minus the stride-``k`` rectangle sum of g.

    ``steps``, ``values`` are the samples g(mk), m ≥ 1, ending at the last step N (a whole number of
    periods P).  Over the last ``periods`` periods g is fitted by every harmonic of P that the samples
    resolve plus a quadratic drift q (what is not yet periodic); the boundary term at N is then
    Σ_h c_h C(θ_h) + (1 − k)/2 q(N) + (1 − k²)/12 q'(N) (Euler–Maclaurin; the start adds nothing,
    g vanishes smoothly there).
    """
    k, period = int(stride), int(steps_per_period)
    if k == 1:
        return 0.0
    per = period // k
    n_use = min(len(values), periods * per)
    n = np.asarray(steps[-n_use:], dtype=float)
    g = np.asarray(values[-n_use:], dtype=float)
    last = n[-1]
    x = (n - last) / period
    harmonics = range(1, (per + 1) // 2)  # the Nyquist harmonic (per even) is aliased: left out
    columns = [np.ones_like(x), x, x**2]
    for h in harmonics:
        theta = 2 * np.pi * h / period
        columns += [np.cos(theta * (n - last)), np.sin(theta * (n - last))]
    design = np.column_stack(columns)
    coef, *_ = np.linalg.lstsq(design, g, rcond=None)
    total = (1 - k) / 2 * coef[0] + (1 - k**2) / 12 * coef[1] / period
    for i, h in enumerate(harmonics):
        theta = 2 * np.pi * h / period
        c_h = 0.5 * (coef[3 + 2 * i] - 1j * coef[4 + 2 * i])   # g ⊃ c_h e^{iθ(n−N)} + c.c.
        z1, zk = np.exp(1j * theta), np.exp(1j * k * theta)
        total += 2 * float((c_h * (z1 / (z1 - 1) - k * zk / (zk - 1))).real)
    return float(total)


def _elastic(x_now: np.ndarray, x_next: np.ndarray, kappa: float) -> float:
    """Ũ = ½κ Σ_c δ_c(now) δ_c(next) with δ = d − (x_{c+1} − x_c), d = 1."""
    return float(0.5 * kappa * np.sum((1.0 - np.diff(x_now)) * (1.0 - np.diff(x_next))))


def energy_balance(initial: np.ndarray, final: np.ndarray, energy: dict, dt: float, gamma: float,
                   kappa: float = 1.0, mass: float = 1.0, samples: np.ndarray | None = None,
                   stride: int = 1, steps_per_period: int = 0, overlap: float = 0.1) -> dict:
    """Close W = D + ΔK + ΔŨ for a chain (grain 1 driven, grain N fixed).

    Parameters
    ----------
    initial : ndarray
        Rows ``id type x y z`` of ``initial.dump`` (x is column 2).
    final : ndarray
        Rows ``id type x vx fx`` of ``final.dump``.
    energy : dict
        ``energy.txt``: drive_work, dashpot_loss, u_next_0, u_next.
    dt, gamma, kappa, mass : float
        Timestep and the contact constants the deck integrated (with the corrected dashpot, the
        rendered κ̂', γ̂', not the physical ones: the identity is that of the simulated system).
    samples, stride, steps_per_period
        Sampled sums (``stride`` > 1): the ``health.txt`` rows, the stride k and the period P in
        steps.  W's preload share κδ0 Σ_n (u^{n+1} − u^{n−1})/2 telescopes to
        κδ0 (u^{N+1} + u^N − u^1 − u^0)/2 and is taken exactly (``overlap`` = δ0); the rest of W
        and D are the sampled sums plus the boundary term of :func:`strided_sum_correction`.
    """
    x0 = initial[:, 2]
    n = len(x0)
    mob = slice(1, n - 1)
    # start: v^0 = 0, f^0 the spring forces of the initial positions (the setup force).
    d0 = 1.0 - np.diff(x0)
    f0 = np.zeros(n)
    f0[mob] = kappa * (d0[:-1] - d0[1:])
    vh0 = np.zeros(n)
    vh0[mob] = 0.5 * dt * f0[mob] / mass
    x1 = x0.copy()
    x1[mob] = x0[mob] + dt * vh0[mob]
    x1[0] = x0[0] + energy["u_next_0"]
    # end: v^{N+1/2} = v^N + Δt f^N / 2m, x^{N+1} = x^N + Δt v^{N+1/2}; the anchor never moves.
    x, v, f = final[:, 2], final[:, 3], final[:, 4]
    vh = np.zeros(n)
    vh[mob] = v[mob] + 0.5 * dt * f[mob] / mass
    xn = x.copy()
    xn[mob] = x[mob] + dt * vh[mob]
    xn[0] = x0[0] + energy["u_next"]
    k_start = float(0.5 * mass * np.sum(vh0**2))
    k_end = float(0.5 * mass * np.sum(vh**2))
    u_start, u_end = _elastic(x0, x1, kappa), _elastic(x, xn, kappa)
    # end term of the dashpot sum, contacts 2..N-1 (contact 1 is exact in the deck)
    b_end = (vh[:-1] - vh[1:])[1:]
    a_start = (vh0[:-1] - vh0[1:])[1:]
    work, dashpot_sum = energy["drive_work"], energy["dashpot_loss"]
    if stride > 1:  # sampled sums: the preload's share of W exactly, the rest with its boundary term
        preload = kappa * overlap
        w_dyn = samples[:, 1] - preload * samples[:, 4]
        work = (preload * 0.5 * (energy["u_next"] + energy["u_last"] - energy["u_next_0"])
                + stride * float(np.sum(w_dyn))
                + strided_sum_correction(samples[:, 0], w_dyn, stride, steps_per_period))
        dashpot_sum = (stride * float(np.sum(samples[:, 2]))
                       + strided_sum_correction(samples[:, 0], samples[:, 2], stride, steps_per_period))
    dashpot = dashpot_sum - gamma * dt / 4.0 * float(np.sum(b_end**2) - np.sum(a_start**2))
    residual = work - dashpot - (k_end - k_start) - (u_end - u_start)
    scale = max(abs(work), dashpot)
    tolerance = ENERGY_RTOL * scale + ROUNDOFF_ULPS * _EPS * (abs(u_start) + abs(u_end))
    relative = abs(residual) / scale if scale > 0 else (0.0 if residual == 0 else math.inf)
    ok = bool(np.isfinite([work, dashpot, k_end, u_end, residual]).all() and abs(residual) <= tolerance)
    return {"drive_work": work, "dashpot_loss": dashpot, "kinetic_start": k_start, "kinetic_end": k_end,
            "elastic_start": u_start, "elastic_end": u_end, "energy_residual_abs": residual,
            "energy_residual": relative, "energy_tolerance": tolerance, "energy_ok": ok}


def open_contacts_in_signal(signal: ChainSignal, diameter: float = 1.0) -> int:
    """(contact, frame) pairs of the recorded signal whose overlap d − (x_{j+1} − x_j) is ≤ 0."""
    x = signal.x0[None, :] + signal.displacement
    return int(np.count_nonzero(np.diff(x, axis=1) >= diameter))


def signal_is_finite(signal: ChainSignal) -> bool:
    """True if every time and displacement value is finite."""
    return bool(np.isfinite(signal.time).all() and np.isfinite(signal.displacement).all())


def assess(signal: ChainSignal, fit_scalars: dict, parameters: dict, plan: dict, *, initial: str | Path,
           final: str | Path, energy: str | Path, health: str | Path) -> Health:
    """Health of a finished chain run from the files its deck wrote.

    ``initial`` and ``final`` are its first and last dumps, ``energy`` the energy terms and
    ``health`` the sampled power terms (read only when ``plan["health_every"]`` > 1).
    ``fit_scalars`` are the fit's scalar values; a fit reported ``ok`` with a non-finite k̂, α̂
    or ĉ makes the run non-finite.
    """
    result = Health()
    energy_terms = read_energy(energy)
    final_frame = read_dump_frame(final)
    stride = int(plan.get("health_every", 1))
    samples = read_health_samples(health) if stride > 1 else None
    # The balance checks the simulation, so it uses the coefficients LAMMPS integrated (the deck's
    # κ̂', γ̂' of a corrected run; plans written before the correction carry neither: κ = 1, γ̂).
    gamma_deck = plan.get("gamma_deck", parameters["gamma_hat"])
    balance = energy_balance(read_dump_frame(initial), final_frame, energy_terms, plan["dt_hat"],
                             gamma_deck, kappa=plan.get("kappa_deck", 1.0), samples=samples, stride=stride,
                             steps_per_period=int(plan["steps_per_period"]), overlap=parameters["overlap"])
    for key, value in balance.items():
        setattr(result, key, value)
    fitted = [fit_scalars.get(k, math.nan) for k in ("k_hat", "alpha_hat", "c_hat")]
    fit_finite = fit_scalars.get("status") != "ok" or bool(np.isfinite(fitted).all())
    result.finite_ok = bool(signal_is_finite(signal) and np.isfinite(final_frame[:, 2:]).all() and fit_finite
                            and math.isfinite(balance["energy_residual_abs"]))
    result.contacts_opened = int(energy_terms.get("contacts_opened", -1))
    result.contacts_opened_recorded = open_contacts_in_signal(signal) if signal_is_finite(signal) else -1
    result.energy_ok = bool(result.energy_ok and result.finite_ok)
    result.valid = bool(result.energy_ok and result.finite_ok and result.contacts_opened == 0)
    return result


# ------------------------------------------------------------------------------------------
# Waves runs (packings): the power budget over the lock-in window
# ------------------------------------------------------------------------------------------
#: ``waves_energy_ok`` requires |P_in − D − D_abs − dE/dt| ≤ WAVES_ENERGY_RTOL · P_in (see
#: :func:`waves_energy_balance` for what is left and the measured values).
WAVES_ENERGY_RTOL = 1.0e-3


def read_wall_force(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``wall_force.txt`` of ``waves.lmp`` (fix ave/time): steps and the x force of the grains on the driven wall."""
    rows = np.loadtxt(path, comments="#", ndmin=2)
    return rows[:, 0].astype(np.int64), rows[:, 1]


def _whole_periods(time: np.ndarray, omega_hat: float) -> int:
    """Frames covering the largest whole number of periods from the first frame."""
    period = 2 * math.pi / omega_hat
    n_periods = int(round((time[-1] - time[0]) / period))
    per_period = int(round((len(time) - 1) / max(n_periods, 1)))
    return n_periods * per_period, n_periods, per_period


def waves_energy_balance(time: np.ndarray, displacement: np.ndarray, force_steps: np.ndarray,
                         wall_force: np.ndarray, steps: np.ndarray, *, omega_hat: float, dt_hat: float,
                         gamma_hat: float, masses: np.ndarray, walls: np.ndarray, pairs: np.ndarray,
                         normals: np.ndarray, eta: np.ndarray, stiffness) -> dict:
    """Wall power in = dashpot loss + absorber loss + dE/dt over the recorded window of a waves run.

    Everything comes from the frames LAMMPS recorded every k = ``sample_every`` steps (32 per
    period), never from per-step sums: the lock-in Ẑ_i (all components) of every grain and F̂ of the
    wall force over the whole periods of the window.  The deck's velocity Verlet with the dashpot and
    ``fix viscous`` on the half-step velocity v^{n−½} = (u^n − u^{n−1})/Δt has, per step, the exact
    work identity of :func:`energy_balance` (the chain's): the agent's work −F^n (u^{n+1} − u^{n−1})/2,
    each dashpot's loss Δt γ a(a + b)/2 (a, b = n·Δv at n ∓ ½; each absorber grain's Δt η v·(v + v')/2
    with v, v' its velocities at n ∓ ½).  For
    a field u = Re(Ẑ e^{−iω̂t̂}) their time averages are, exactly,

        P_in  = −½ Re(F̂ · conj(ĉ Û_wall)),     ĉ = −i sin(ω̂Δt̂)/Δt̂,
        D     = Σ_c γ̂ ¼|ŝ|² (1 + cos ω̂Δt̂) |n_c·(Ẑ_j − Ẑ_i)|²,   ŝ = (1 − e^{iω̂Δt̂})/Δt̂,
        D_abs = Σ_i η_i ¼|ŝ|² (1 + cos ω̂Δt̂) |Ẑ_i|²,

    (Δt̂ → 0: ½ω̂²γ̂|Δû_n|², the continuous balance of ``analysis.linear_response.energy_balance``).
    dE/dt is the change of the cycle-averaged energy E = ¼Σ_mobile m_i|ŝ|²|Ẑ_i|² + ¼ Re(Ẑᴴ K Ẑ)
    between the lock-ins of the window's two halves, over half the window.

    The samples resolve every harmonic below 16ω̂ exactly (the lock-in is orthogonal to the others over
    whole periods), so what is left is physics, not the sampling: the part of the field that is not
    yet periodic beyond a linear amplitude drift, the geometric nonlinearity O(A/r) of the fixed
    normals n_c and K, and contacts that open or close (which this balance is meant to catch).

    Parameters
    ----------
    time : (n_frames,)  t̂ of the frames; ``steps`` their step numbers.
    displacement : (n_frames, N, D)  displacements of every grain from the initial state.
    force_steps, wall_force : the wall-force samples (:func:`read_wall_force`).
    omega_hat, dt_hat, gamma_hat : float
    masses, walls : (N,)  masses, wall flags (−1 driven, +1 held, 0 bulk).
    pairs, normals : (C, 2), (C, D)  every pair whose dashpot acts (overlap > 0), unit normal i → j.
    eta : (N,)  ``fix viscous`` coefficient per grain (the absorber).
    stiffness : (N·D, N·D) sparse  K of the run's network (for E only).
    """
    n_use, n_periods, per_period = _whole_periods(np.asarray(time, float), omega_hat)
    t = np.asarray(time, float)[:n_use]
    n_frames, n, dim = displacement.shape
    u = np.asarray(displacement, float)[:n_use].reshape(n_use, n * dim)
    lookup = {int(s): k for k, s in enumerate(force_steps)}
    missing = [int(s) for s in steps[:n_use] if int(s) not in lookup]
    if missing:
        raise ValueError(f"wall force not sampled at steps {missing[:3]}…")
    force = np.asarray(wall_force, float)[[lookup[int(s)] for s in steps[:n_use]]]
    half = (n_periods // 2) * per_period
    z = lockin(t, u, omega_hat).amplitude.reshape(n, dim)
    z_halves = [lockin(t[a:b], u[a:b], omega_hat).amplitude.reshape(n, dim) for a, b in ((0, half), (half, 2 * half))]
    f_hat = complex(lockin(t, force[:, None], omega_hat).amplitude[0])
    w, dt = float(omega_hat), float(dt_hat)
    c_hat = -1j * math.sin(w * dt) / dt
    s_hat = (1.0 - np.exp(1j * w * dt)) / dt
    loss_factor = 0.25 * abs(s_hat) ** 2 * (1.0 + math.cos(w * dt))
    u_wall = complex(np.mean(z[walls == -1, 0]))
    power_in = -0.5 * float(np.real(f_hat * np.conj(c_hat * u_wall)))
    rel = np.einsum("cd,cd->c", z[pairs[:, 1]] - z[pairs[:, 0]], normals)
    dashpot = gamma_hat * loss_factor * float(np.sum(np.abs(rel) ** 2))
    absorber = loss_factor * float(np.sum(np.asarray(eta, float) * np.sum(np.abs(z) ** 2, axis=1)))
    mobile = np.asarray(walls) == 0

    def energy(zz):
        flat = zz.ravel()
        kinetic = 0.25 * abs(s_hat) ** 2 * float(np.sum(masses[mobile] * np.sum(np.abs(zz[mobile]) ** 2, axis=1)))
        return kinetic + 0.25 * float(np.real(np.conj(flat) @ (stiffness @ flat)))

    e1, e2 = energy(z_halves[0]), energy(z_halves[1])
    d_energy = (e2 - e1) / (t[half] - t[0])
    residual = power_in - dashpot - absorber - d_energy
    relative = residual / power_in if power_in != 0 else math.nan
    ok = bool(np.isfinite([power_in, dashpot, absorber, d_energy]).all() and abs(relative) <= WAVES_ENERGY_RTOL)
    return {"power_in": power_in, "dashpot_loss": dashpot, "absorber_loss": absorber, "energy_rate": d_energy,
            "energy_mean": 0.5 * (e1 + e2), "energy_residual": relative, "energy_tolerance": WAVES_ENERGY_RTOL,
            "energy_ok": ok}


#: A waves run whose contacts changed is still valid while its field departs from the linear one by at
#: most this, per slab of the fit window (:func:`linear_departure`): a relative departure δ moves ln|Z|
#: and the phase of a slab by ≲ δ, so the fitted α̂ and k̂ of a window of length L by ≲ 2δ/L, which for
#: the shortest window the reliability rule admits (α̂L ≥ 1 or k̂L ≥ 2π) is ≤ 2δ of α̂ and ≤ δ/π of k̂:
#: 5e-3 keeps it at 1 % of α̂, a tenth of the 10 % the reliability rule allows.
MAX_LINEAR_DEPARTURE = 5.0e-3


def linear_departure(z: np.ndarray, z_linear: np.ndarray, x0: np.ndarray, use: np.ndarray, x_min: float,
                     x_max: float, slab_width: float = 1.0) -> float:
    """The largest relative departure of a run's field from the linear model's, per slab of its window.

    Per slab of width ``slab_width`` in [x_min, x_max): the rms over its grains of |Z − Z_lin| over the
    rms of |Z_lin| (so each slab is judged at its own amplitude, however far the wave has decayed); the
    largest over the slabs.  Z_lin is the steady state of the linearised packing as the run integrates
    it (the time-discrete solve at the run's Δt̂ with the deck's coefficients): a run whose contacts
    open, close or slide but whose field stays this close to Z_lin measures what the linear model of
    its packing predicts, and the contact changes do not matter to its fit.

    Parameters
    ----------
    z, z_linear : (N,) complex
        The run's lock-in amplitudes and the linear model's, same convention.
    x0 : (N,) float
        Initial x (d_small).
    use : (N,) bool
        Grains that count (bulk, not rattlers).
    x_min, x_max : float
        The fit window (d_small).
    slab_width : float
        d_small.

    Returns
    -------
    float
        The departure; NaN when no slab of the window has grains or the window is not finite.
    """
    if not (math.isfinite(x_min) and math.isfinite(x_max) and x_max > x_min):
        return math.nan
    z, z_linear, x0 = np.asarray(z, complex), np.asarray(z_linear, complex), np.asarray(x0, float)
    inside = np.asarray(use, bool) & (x0 >= x_min) & (x0 < x_max) & np.isfinite(z) & np.isfinite(z_linear)
    if not inside.any():
        return math.nan
    index = np.floor((x0[inside] - x_min) / slab_width).astype(int)
    n = int(index.max()) + 1
    diff = np.bincount(index, np.abs(z[inside] - z_linear[inside]) ** 2, n)
    norm = np.bincount(index, np.abs(z_linear[inside]) ** 2, n)
    ok = norm > 0
    return float(np.sqrt(diff[ok] / norm[ok]).max()) if ok.any() else math.nan


def changed_force_share(pairs: np.ndarray, force: np.ndarray, changed: np.ndarray) -> float:
    """The share of the packing's contact force that grains whose contact count changed carry.

    Σ over the contacts touching a changed grain of |f_c| over Σ_c |f_c| (the static network's normal
    forces κδ): how much of the load-bearing network the changes touch.

    Parameters
    ----------
    pairs : (n_c, 2) int
        Contact pairs (grain indices).
    force : (n_c,) float
        Normal force of each contact.
    changed : (N,) bool
        Grains whose contact count changed during the run.
    """
    pairs, force, changed = np.asarray(pairs, int), np.abs(np.asarray(force, float)), np.asarray(changed, bool)
    total = float(force.sum())
    if total <= 0 or len(pairs) == 0:
        return math.nan
    return float(force[changed[pairs[:, 0]] | changed[pairs[:, 1]]].sum() / total)
