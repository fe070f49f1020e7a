"""System ``chain``: the driven 1D grain chain of thesis ch. 2-4.

What this module owns (see ``docs/architecture.md``):

* the expansion of a validated config into :class:`~grainsound.common.specs.ChainRun` specs
  (:func:`expand`), ω̂ outer, γ̂ inner;
* the physics checks the schema cannot express (:func:`check`): an undamped chain
  driven above its cut-off, an amplitude that would open contacts, a chain too short
  for the drive schedule and the fit;
* the plan of a run, i.e. its timestep, duration and sampling as concrete deck
  variables (:func:`plan_chain_run`, :func:`deck_variables`);
* the sweep's targets (:func:`targets`) and the result files guarded against
  corruption (:func:`result_files`).

Its rules are ``workflow/rules/chain.smk``; its jobs (render, run, extract,
aggregate, figures) are :mod:`grainsound.chain.jobs`.

The run lasts at most N − 1 time units (t̂ = t√(κ/m)).  No disturbance in the
chain travels faster than one spacing per time unit (the largest group speed of
the lattice is c₀), so nothing the drive emits can reach the fixed far end and
return to any grain: the records are free of the far-end reflection by
construction.  Extraction still checks this from the signal.

Per-point size (continuous drive, docs/performance.md, 'Per-point size'): the configured ``n_grains`` is an
upper bound.  Each run simulates the N that its fit needs, from the exact lattice
q̂ = k̂ + iα̂ (:func:`sized_chain`): the grains until the wave reaches the
extraction's noise floor (float64 round-off of the positions against the drive
amplitude, at the lock-in's SNR threshold) plus ``FLOOR_HEADROOM_EFOLDS``, a far-end
margin over which a reflection loses ``REFLECTION_MARGIN`` (exp(−2α̂·margin)), and
the grains the light cone needs for the ramp, the transit of the steady state to the
floor at min(v_g, c₀) and the lock-in.  The light-cone rule T = N − 1 is kept for
every run: because the transit to the noise floor is part of the schedule, T set by
the schedule alone would save ≤ 3 % of the 9-point sweep's atom-steps
(docs/performance.md), and the rule keeps the slow DC part of the start-up
transient, which the dashpots barely attenuate, from ever returning.  The chosen N,
and which of these limits set it, are in the plan (``n_grains``, ``n_grains_reason``).
"""

from __future__ import annotations

import cmath
import itertools
import math
from dataclasses import dataclass

from analysis.chain_fit import MIN_SNR
from analysis.theory import LATTICE_CUTOFF_OMEGA_HAT, group_speed_hat_lattice, q_hat_lattice
from analysis import layout
from grainsound.chain.spec import ChainRun
from grainsound.common.specs import ConfigError, unique_runs
from grainsound.common.timestep import TimestepPlan, plan_timestep

__all__ = ["SYSTEM", "ChainPlan", "expand", "check", "check_config", "targets", "result_files",
           "plan_chain_run", "deck_variables", "sized_chain", "MIN_PULSE_GRAINS", "AMPLITUDE_OVERLAP_FRACTION",
           "POSITION_ROUNDOFF", "FLOOR_HEADROOM_EFOLDS", "REFLECTION_MARGIN", "SETTLING_PERIODS", "CONTACT_MODEL", "CONSUMES", "cost_jobs",
           "HEALTH_SAMPLES_PER_PERIOD", "health_stride"]

SYSTEM = "chain"
#: Systems this one consumes (none).
CONSUMES: tuple[str, ...] = ()
#: Pulse: it must have fully passed at least this many grains inside the record.
MIN_PULSE_GRAINS = 20
#: Largest relative compression of the driven contact, as a fraction of the overlap δ0, that
#: keeps every contact closed and the Hookean response linear.
AMPLITUDE_OVERLAP_FRACTION = 0.1
#: ``drive.amplitude: auto`` for a chain: 10⁻⁴ d, 1000× below the default overlap 0.1 (the value the
#: chain's validation and demo have always used).
CHAIN_AMPLITUDE = 1.0e-4
#: Sizing: rms round-off of a recorded float64 position, relative to |x| (half an ulp is 1.1e-16;
#: taken smaller, so the sized chain reaches past the floor the extraction actually sees).
POSITION_ROUNDOFF = 5.0e-17
#: Sizing: e-folds of decay simulated beyond the estimated noise floor.
FLOOR_HEADROOM_EFOLDS = 2.0
#: Sizing: a far-end reflection arrives at the noise-floor grain at most this fraction of the local wave
#: (100x below the extraction's MAX_REFLECTION = 1e-4).
REFLECTION_MARGIN = 1.0e-6
#: Continuous drive: health samples (W^n, D^n) per drive period, at least, whatever the frames per period.
#: At 32 the sampled sums match the every-step ones within 1.6e-7 on the nine-point sweep (the
#: end-state boundary term of analysis.health.strided_sum_correction; docs/performance.md); with 8 or 16
#: (what a run of drive.samples_per_period 8 or 16 had when the health stride was the frame stride) they
#: missed by up to 8e-6 and 1.1e-6, above energy_ok's 1e-6, from the ramp's start and end.
HEALTH_SAMPLES_PER_PERIOD = 32
#: Continuous drive: periods between the ramp and the lock-in (as before: 2).
SETTLING_PERIODS = 2
#: The LAMMPS pair style of the chain's contacts.  Every grain has mass m, so ``gran/hooke`` with
#: γ_n = 2γ/m is the same law as ``granular hooke ... damping velocity`` (same trajectory to rounding,
#: tests/test_engine.py) and the faster one (docs/performance.md, scripts/benchmarks/engine.py).
CONTACT_MODEL = "gran/hooke"


def expand(config: dict) -> list[ChainRun]:
    """All runs of a validated config, in a stable order (ω̂ outer, γ̂ inner)."""
    if config.get("system") != SYSTEM:
        return []
    return unique_runs(_sweep_points(config))


def _sweep_points(config: dict):
    """Each (ω̂, γ̂) of the sweep as the config spells it, with its run."""
    drive, sweep = config["drive"], config["sweep"]
    for omega_hat, gamma_hat in itertools.product(sweep["omega_hat"], sweep["gamma_hat"]):
        yield f"ω̂={omega_hat}, γ̂={gamma_hat}", ChainRun(
            name=config["name"], n_grains=int(config["n_grains"]), overlap=float(config["overlap"]),
            omega_hat=float(omega_hat), gamma_hat=float(gamma_hat), mode=drive["mode"],
            amplitude=CHAIN_AMPLITUDE if drive["amplitude"] == "auto" else float(drive["amplitude"]),
            ramp_periods=int(drive["ramp_periods"]),
            lockin_periods=int(drive["lockin_periods"]), pulse_cycles=float(drive["pulse_cycles"]),
            pulse_peak_factor=float(drive["pulse_peak_factor"]),
            samples_per_period=int(drive["samples_per_period"]),
            tolerance=float(config["timestep"]["tolerance"]), engine=config["engine"],
            dashpot_correction=bool(config["timestep"].get("dashpot_correction", True)),
        )


def check_config(config: dict) -> None:
    """Config-level checks of a chain sweep: every run passes :func:`check`."""
    for run in expand(config):
        check(run)


def check(run: ChainRun) -> None:
    """Physical checks on one run; raise :class:`ConfigError` naming the key and the range."""
    w, g = run.omega_hat, run.gamma_hat
    if g == 0 and w >= LATTICE_CUTOFF_OMEGA_HAT:
        raise ConfigError(
            f"sweep.omega_hat = {w} with sweep.gamma_hat = 0: an undamped chain carries no wave at or "
            f"above its cut-off ω̂ = 2 (the disturbance is evanescent). Allowed: 0 < omega_hat < 2 "
            "when gamma_hat = 0.")
    # Contacts stay closed if the largest relative displacement of neighbours, |1 - e^{iq̂}|·A
    # for a wave e^{iq̂j}, stays below the static overlap (with a factor 10 of margin).
    q = complex(q_hat_lattice(w, g))
    strain_per_amplitude = abs(1 - cmath.exp(1j * q))
    strain = strain_per_amplitude * run.amplitude
    if strain >= AMPLITUDE_OVERLAP_FRACTION * run.overlap:
        limit = AMPLITUDE_OVERLAP_FRACTION * run.overlap / strain_per_amplitude
        raise ConfigError(
            f"drive.amplitude = {run.amplitude} would compress the first contact by {strain:.3g} d, more "
            f"than 10 % of the overlap {run.overlap} d, so contacts would open or turn nonlinear at "
            f"ω̂={w}, γ̂={g}. Allowed: amplitude < {limit:.3g} for this run.")
    if run.engine == "linear":
        if run.mode != "continuous":
            raise ConfigError(f"drive.mode = {run.mode!r} with engine = 'linear': the linear solve is one "
                              "frequency's steady state. Allowed: drive.mode = 'continuous' with engine linear")
        return  # no time-domain schedule to fit into the chain
    plan_chain_run(run)  # raises ConfigError if the chain is too short for the drive and the fit


def targets(config: dict) -> list[str]:
    """Everything ``rule all`` builds for a chain sweep."""
    name = config["name"]
    figures = [layout.figure(fig, ext).format(name=name) for fig in layout.CHAIN_FIGURE_NAMES for ext in ("png", "pdf")]
    # Every run result is a target too: one moved aside as corrupted is rebuilt even though the
    # summary built from it earlier still exists.
    return [layout.SUMMARY.format(name=name), *figures, *result_files(config)]


def result_files(config: dict) -> list[str]:
    """The per-run HDF5 results of the sweep (the files the corruption guard checks)."""
    file_name = layout.LINEAR_H5 if config.get("engine") == "linear" else layout.RESULT_H5
    return [layout.CHAIN_RUN.path(file_name, config["name"], run.run_id) for run in expand(config)]


@dataclass(frozen=True)
class ChainPlan:
    """Derived schedule of one chain run (steps are LAMMPS timesteps)."""

    timestep: TimestepPlan
    n_periods: int
    n_steps: int
    sample_start: int
    thermo_every: int
    n_grains: int = 0
    n_grains_reason: str = ""
    health_every: int = 1

    @property
    def duration(self) -> float:
        """Simulated time t̂ of the whole run."""
        return self.n_steps * self.timestep.dt_hat

    def as_dict(self) -> dict:
        """The plan as recorded in ``params.json`` and the result file."""
        t = self.timestep
        return {"dt_hat": t.dt_hat, "steps_per_period": t.steps_per_period, "sample_every": t.sample_every,
                "samples_per_period": t.samples_per_period, "integrator_error": t.error_estimate,
                "limited_by": t.limited_by, "dashpot_correction": t.dashpot_correction,
                "kappa_deck": t.kappa_deck, "gamma_deck": t.gamma_deck, "n_periods": self.n_periods, "n_steps": self.n_steps,
                "sample_start": self.sample_start, "thermo_every": self.thermo_every,
                "duration": self.duration, "n_grains": self.n_grains, "n_grains_reason": self.n_grains_reason,
                "health_every": self.health_every}


def sized_chain(run: ChainRun) -> tuple[int, str]:
    """Grains a continuous run needs, capped at ``run.n_grains``; ``(N, reason)``.

    N = max(decay, schedule), capped: *decay* is the noise-floor grain j_f of the exact lattice
    wave A·e^{−α̂j} (where it falls to MIN_SNR·√(2/n)·POSITION_ROUNDOFF·(j a), n the lock-in
    frames) plus FLOOR_HEADROOM_EFOLDS/α̂, plus the margin ln(1/REFLECTION_MARGIN)/(2α̂);
    *schedule* is 1 + the time of the ramp, the settling, the lock-in and the transit to j_f at
    min(v_g, 1) (the run lasts N − 1).  Undamped or pulse runs keep the configured N.
    """
    cap = int(run.n_grains)
    if run.mode != "continuous":
        return cap, "configured (pulse)"
    alpha = complex(q_hat_lattice(run.omega_hat, run.gamma_hat)).imag
    if not alpha > 0:
        return cap, "configured (no decay: light cone)"
    spacing = 1.0 - run.overlap
    n_frames = run.lockin_periods * run.samples_per_period
    noise = MIN_SNR * math.sqrt(2.0 / n_frames) * POSITION_ROUNDOFF
    j_floor = 1.0
    for _ in range(50):  # fixed point of A e^{-α j} = noise · max(j a, 1)
        j_floor = max(1.0, math.log(run.amplitude / (noise * max(j_floor * spacing, 1.0))) / alpha)
    j_floor += FLOOR_HEADROOM_EFOLDS / alpha
    decay = j_floor + math.log(1.0 / REFLECTION_MARGIN) / (2.0 * alpha) + FIRST_GRAIN_MARGIN
    period = 2 * math.pi / run.omega_hat
    v_transit = min(float(group_speed_hat_lattice(run.omega_hat, run.gamma_hat)), 1.0)
    schedule = (run.ramp_periods + SETTLING_PERIODS + run.lockin_periods + 1) * period + j_floor / v_transit + 1
    need = int(math.ceil(max(decay, schedule)))
    reason = "decay (noise floor + reflection margin)" if decay >= schedule else \
        "schedule (ramp + transit + lock-in)"
    if need >= cap:
        return cap, f"cap (n_grains; {reason} needs {need})"
    return need, reason


#: Grains kept beyond the decay estimate for the driven end (the fit starts at j = 2).
FIRST_GRAIN_MARGIN = 10


def plan_chain_run(run: ChainRun) -> ChainPlan:
    """Timestep and schedule for ``run``; raise :class:`ConfigError` if N is too small."""
    # The correction is exact at the drive frequency only: a pulse (broadband) runs uncorrected.
    tplan = plan_timestep(run.omega_hat, run.gamma_hat, run.tolerance, run.samples_per_period,
                          corrected=run.dashpot_correction and run.mode == "continuous")
    period = 2 * math.pi / run.omega_hat
    n_grains, reason = sized_chain(run)
    budget = n_grains - 1.0
    n_periods = int(math.floor(budget / period + 1e-9))
    if run.mode == "continuous":
        needed = run.ramp_periods + run.lockin_periods + 2
        if n_periods < needed:
            raise ConfigError(
                f"n_grains = {run.n_grains} is too small for the continuous drive at ω̂={run.omega_hat}: "
                f"the run may last only N-1 = {budget:g} time units = {n_periods} periods, but the ramp, two "
                f"settling periods and the lock-in need {needed}. Allowed: n_grains >= "
                f"{math.ceil(needed * period) + 1} (or fewer ramp_periods/lockin_periods).")
        sample_start = (n_periods - run.lockin_periods) * tplan.steps_per_period
    else:
        tau = run.pulse_cycles * period
        v_group = float(group_speed_hat_lattice(run.omega_hat, run.gamma_hat))
        needed_time = 2 * run.pulse_peak_factor * tau + MIN_PULSE_GRAINS / max(v_group, 1e-12)
        if budget < needed_time:
            raise ConfigError(
                f"n_grains = {run.n_grains} is too small for a pulse at ω̂={run.omega_hat}: the pulse lasts "
                f"{2 * run.pulse_peak_factor * tau:.4g} time units and must pass {MIN_PULSE_GRAINS} grains at "
                f"group speed {v_group:.3g} within N-1 time units. Allowed: n_grains >= "
                f"{math.ceil(needed_time) + 1}.")
        sample_start = 0
    n_steps = n_periods * tplan.steps_per_period
    thermo_every = max(tplan.sample_every, (n_steps // 20) // tplan.sample_every * tplan.sample_every)
    # Health sums at 32 samples per period (continuous drive; the frame stride at the default 32 frames
    # per period): the strided sum plus the periodic end-state correction of
    # analysis.health.strided_sum_correction; a pulse's end state is not periodic, so pulses keep
    # summing every step.
    return ChainPlan(timestep=tplan, n_periods=n_periods, n_steps=n_steps, sample_start=sample_start,
                     thermo_every=thermo_every, n_grains=n_grains, n_grains_reason=reason,
                     health_every=health_stride(tplan.steps_per_period) if run.mode == "continuous" else 1)


def health_stride(steps_per_period: int) -> int:
    """Steps k between health samples of a continuous run: the largest divisor of the period P (in
    steps) that leaves at least :data:`HEALTH_SAMPLES_PER_PERIOD` samples per period (1, every step,
    when P has fewer steps).  k divides P, so a run of whole periods ends on a sample, as the boundary
    term requires; with the default 32 frames per period it is the frame stride."""
    period = int(steps_per_period)
    return max((k for k in range(1, period + 1) if period % k == 0 and period // k >= HEALTH_SAMPLES_PER_PERIOD),
               default=1)


def deck_variables(run: ChainRun, plan: ChainPlan | None = None) -> dict:
    """The value of every ``index`` variable of ``lammps_inputs/chain.lmp`` for this run.

    ``kappa`` and ``gamma`` are the deck's coefficients κ̂', γ̂' (the corrected ones unless
    ``dashpot_correction`` is off or the drive is a pulse); the physical γ̂ is the run's.
    """
    plan = plan_chain_run(run) if plan is None else plan
    return {
        "n_grains": plan.n_grains,
        "overlap": run.overlap,
        "kappa": plan.timestep.kappa_deck,
        "gamma": plan.timestep.gamma_deck,
        "mass": 1.0,
        "omega": run.omega_hat,
        "amplitude": run.amplitude,
        "drive_mode": run.mode,
        "ramp_periods": run.ramp_periods,
        "pulse_cycles": run.pulse_cycles,
        "pulse_peak_factor": run.pulse_peak_factor,
        "dt": plan.timestep.dt_hat,
        "n_steps": plan.n_steps,
        "sample_start": plan.sample_start,
        "sample_every": plan.timestep.sample_every,
        "thermo_every": plan.thermo_every,
        "health_every": plan.health_every,
        "contact_model": CONTACT_MODEL,
    }


def cost_jobs(runs: list[ChainRun], config: dict, results_root) -> list[tuple[str, str, float, dict]]:
    """``(rule, job, work, disk work)`` of every job that computes ``runs`` (for
    :mod:`grainsound.common.cost`): work is atom-steps for LAMMPS, grain-frames for extraction; the disk
    work of a run is its grain-frames and grains, priced by the calibration's ``chain_run`` entry."""
    out = []
    for run in runs:
        if run.engine == "linear":
            out.append(("solve_chain_linear", run.run_id, 0.0, {}))
            continue
        plan = plan_chain_run(run)
        frames = (plan.n_steps - plan.sample_start) // plan.timestep.sample_every + 1
        grains = plan.n_grains
        out += [("render_chain_deck", run.run_id, 0.0, {}),
                ("run_chain", run.run_id, float(grains * plan.n_steps),
                 {"chain_run": {"grain_frame": grains * frames, "grain": grains}}),
                ("extract_chain", run.run_id, float(grains * frames), {})]
    out += [("aggregate", config["name"], 0.0, {}), ("chain_figures", config["name"], 0.0, {})]
    return out
