"""System ``waves``: sound through a jammed 2D/3D packing, driven by its left wall.

What this module owns (see ``docs/architecture.md`` and ``docs/waves.md``):

* the expansion of a validated config into :class:`~grainsound.common.specs.WavesRun` specs
  (:func:`expand`): the packings of :func:`grainsound.packing.plan.packings_of` (pressure outer,
  seed inner) × ω̂ × γ̂; each packing is built once (by ``packing.smk``) for all its runs;
* the config-level checks (:func:`check_config`); the checks that need the packing itself
  (the drive amplitude against its mean overlap, the channel long enough for the schedule)
  run in the render job, before LAMMPS starts (:func:`check_against_packing`);
* the plan of a run from its packing (:func:`plan_waves_run`): the timestep (the chain's rule
  capped by a Gershgorin bound on the packing's stiffest mode), the duration (ramp, transit of
  the fit window at a lower bound of the sound speed, lock-in) and the reflection guard (an
  upper bound of the signal speed), and the deck variables (:func:`deck_variables`);
* the targets and the guarded result files.

Units: κ = m_small = d_small = 1; ω̂ = ω√(m_small/κ), γ̂ = γ/√(κ m_small); lengths in d_small.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from analysis.absorber import AbsorberDesign, design_absorber, slab_damping
from analysis.elastic import longitudinal_modulus
from analysis.linear_response import LinearSystem
from analysis.results import IncompleteResult, PackingResult, load_packing, read_packing_parameters
from analysis import layout
from grainsound.packing.plan import check as check_packing
from grainsound.packing.plan import initial_configuration, packing_sweep, packings_of, reuses_packings
from grainsound.common.specs import ConfigError, spec_from_dict, unique_runs
from grainsound.packing.spec import PackingRun
from grainsound.waves.crop import CropPlan, plan_crop
from grainsound.waves.spec import WavesRun
from grainsound.common.timestep import (DT_HAT_CEILING, DT_HAT_CEILING_CORRECTED, STABILITY_SAFETY, TimestepPlan, deck_coefficients, integrator_error,
                                 jury_limit, timestep_from_limit)

__all__ = ["SYSTEM", "CONSUMES", "consumed_runs", "cost_jobs", "estimate_inputs", "ENGINES", "MODES", "expand", "check_config", "check_reused_packings",
           "packing_sweep", "check_against_packing", "targets", "result_files",
           "run_results", "figure_runs", "figure_files", "absorber_damping", "LinearBatch", "linear_batches",
           "linear_batch_outputs",
           "PackingBounds", "packing_bounds", "AUTO", "is_resolved", "resolve_run", "absorber_design",
           "absorber_record", "WavesPlan",
           "plan_waves_run", "plan_on_packing", "deck_variables", "prestress_residual", "AMPLITUDE_OVERLAP_FRACTION",
           "AUTO_AMPLITUDE_FRACTION", "ABSORBER_MAX_FRACTION", "MIN_FIT_LENGTH", "WALL_SKIP"]

SYSTEM = "waves"
#: Systems this one consumes: its runs drive packings, which ``packing.smk`` builds once for all
#: the runs that use them (the registry asks :func:`consumed_runs` which).
CONSUMES: tuple[str, ...] = ("packing",)
#: Engines a waves run may use: LAMMPS (waves.lmp) or the frequency-domain solve of the same packing.
ENGINES = ("lammps", "linear")
#: Drive modes of waves.lmp: the ramped sine (lock-in extraction) or a Gaussian-enveloped carrier
#: (one broadband record, :mod:`analysis.spectral`).
MODES = ("continuous", "pulse")
#: How a continuous LAMMPS run starts: from rest with the ramped drive, or on the packing's time-discrete
#: linear steady state with the drive at full amplitude (``WavesRun.start``).
STARTS = ("rest", "linear")
#: Pulse width τ in carrier periods: 1 is broadband (σ_ω/ω̂ ≈ 0.27, about two decades of band on the
#: chain); above 10 the band is narrower than a continuous sweep's spacing and a pulse saves nothing.
PULSE_CYCLES_RANGE = (1.0, 10.0)
#: Envelope peak at t_max = factor·τ: from 2 (the envelope starts at 2^(−8) of its peak) to 6.
PULSE_PEAK_RANGE = (2.0, 6.0)
#: Largest relative displacement of neighbouring grains (bounded by 2A) as a fraction of the
#: packing's mean contact overlap (as for the chain: contacts stay closed and linear).
AMPLITUDE_OVERLAP_FRACTION = 0.1
#: ``drive.amplitude: auto``: 2A = this fraction of the packing's mean contact overlap, a hundredth of
#: the limit above.  The contact law's geometric nonlinearity is O(A/δ̄) (LAMMPS against the linear
#: solve: 1–3·10⁻⁴ A rms at A/δ̄ = 10⁻⁴, docs/waves.md), and LAMMPS flagged 2–4 weak backbone contacts
#: at 2A/δ̄ = 2·10⁻³ (P̂ = 10⁻³, A = 10⁻⁶); the round-off of positions (~10⁻¹⁴ d) stays 10⁷ below A.
AUTO_AMPLITUDE_FRACTION = 1.0e-3
#: The value that lets the system choose (``drive.amplitude``, ``waves.absorber_*``).
AUTO = "auto"
#: A designed absorber takes at most this fraction of the channel (the rest is the fit's; the same
#: bound as an explicit ``waves.absorber_length`` in :func:`check_config`).
ABSORBER_MAX_FRACTION = 0.5
#: The planned fit window must be at least this long (d_small).
MIN_FIT_LENGTH = 5.0
#: Skip this many large diameters next to the driven wall (its layering) in the fit.
WALL_SKIP = 2.0
#: Extra periods between the end of the ramp and the lock-in (as the chain's two settling periods).
SETTLE_PERIODS = 2
#: Corrected dashpot, pre-stress residual (:func:`prestress_residual`): the wave's transverse against
#: longitudinal relative contact motion.  The slab-fitted residual of the time-discrete solve against
#: the continuous one on the 600-disc P̂ = 10⁻² packing is 0.8–4.2 × the estimate without it
#: (tests/test_waves_vs_linear.py); 10 keeps the estimate an upper bound with margin.
PRESTRESS_FACTOR = 10.0
#: The affine estimate of the longitudinal speed over-estimates the relaxed one (non-affine
#: relaxation lowers the modulus); half of it is the lower bound used for the transit time.
C_LOW_FRACTION = 0.5


def expand(config: dict) -> list[WavesRun]:
    """All runs of a validated config, in a stable order (packing outer, then ω̂, then γ̂)."""
    if config.get("system") != SYSTEM:
        return []
    return unique_runs(_sweep_points(config))


def _sweep_points(config: dict):
    """Each (packing, ω̂, γ̂) of the sweep as the config spells it, with its run."""
    drive, sweep, block = config["drive"], config["sweep"], config["waves"]
    for packing, omega_hat, gamma_hat in itertools.product(packings_of(config), sweep["omega_hat"],
                                                           sweep["gamma_hat"]):
        yield f"ω̂={omega_hat}, γ̂={gamma_hat} for packing {packing.run_id}", WavesRun(
            name=config["name"], packing_id=packing.run_id, dimension=packing.dimension,
            pressure=packing.pressure_target, seed=packing.seed, omega_hat=float(omega_hat),
            gamma_hat=float(gamma_hat), mode=drive["mode"], amplitude=_number_or_auto(drive["amplitude"], float),
            ramp_periods=int(drive["ramp_periods"]), lockin_periods=int(drive["lockin_periods"]),
            samples_per_period=int(drive["samples_per_period"]), tolerance=float(config["timestep"]["tolerance"]),
            dashpot_correction=bool(config["timestep"].get("dashpot_correction", True)),
            pulse_cycles=float(drive["pulse_cycles"]), pulse_peak_factor=float(drive["pulse_peak_factor"]),
            absorber_length=_number_or_auto(block["absorber_length"], float),
            absorber_strength=_number_or_auto(block["absorber_strength"], float),
            absorber_slabs=_number_or_auto(block["absorber_slabs"], int), slab_width=float(block["slab_width"]),
            slab_average=str(block["slab_average"]), record=str(block["record"]),
            engine=config["engine"], network=str(block["network"]), start=str(drive.get("start", "rest")),
            crop=str(block.get("crop", "auto")),
        )


def _number_or_auto(value, kind):
    """A config value that may be ``auto`` (kept as the string: resolved when the packing exists)."""
    return AUTO if value == AUTO else kind(value)


def check_config(config: dict) -> None:
    """Config-level checks (no packing needed yet); each error names the key and the range."""
    if config.get("system") != SYSTEM:
        return
    drive = config["drive"]
    if drive["mode"] not in MODES:
        raise ConfigError(f"drive.mode = {drive['mode']!r} is not available for system waves. "
                          f"Allowed: {', '.join(MODES)}")
    if drive["mode"] == "pulse" and config["engine"] == "linear":
        raise ConfigError("drive.mode = 'pulse' with engine = 'linear': the linear solve is one frequency's "
                          "steady state, it has no pulse. Allowed: drive.mode = 'continuous' with engine linear "
                          "(or engine lammps for a pulse)")
    if drive["mode"] == "pulse":
        for key, lo, hi in (("pulse_cycles", *PULSE_CYCLES_RANGE), ("pulse_peak_factor", *PULSE_PEAK_RANGE)):
            if not lo <= float(drive[key]) <= hi:
                raise ConfigError(f"drive.{key} = {drive[key]}: outside the range of a waves pulse. "
                                  f"Allowed: {lo} <= {key} <= {hi}")
    if config["engine"] not in ENGINES:
        raise ConfigError(f"engine = {config['engine']!r} is not available for system waves. "
                          f"Allowed: {', '.join(ENGINES)}")
    block = config["waves"]
    length, strength = block["absorber_length"], block["absorber_strength"]
    has_layer = length == AUTO or length > 0
    if config["engine"] == "linear" and not has_layer:
        # Without a layer the steady state is that of a closed cavity: the right wall's reflection
        # is in the whole field, whereas a LAMMPS run fits only the outgoing wave before it returns.
        raise ConfigError(
            f"engine = 'linear' with waves.absorber_length = {block['absorber_length']} and "
            f"waves.absorber_strength = {block['absorber_strength']}: the steady state of a channel with a "
            "reflecting far wall is a standing wave, not the outgoing wave the fit measures. Allowed: "
            "waves.absorber_length auto (the default) or > 0 with engine linear")
    _check_start(drive.get("start", "rest"), drive["mode"], config["engine"], length)
    if has_layer and strength != AUTO and not strength > 0:
        raise ConfigError(f"waves.absorber_strength = {strength}: must be > 0 (or auto) when waves.absorber_length "
                          f"= {length} (or set absorber_length: 0 to disable the absorber)")
    if config["packing"]["geometry"] != "channel":
        raise ConfigError(
            f"packing.geometry = {config['packing']['geometry']!r}: a waves run drives the left wall of a "
            "channel packing and fits the wave between its walls; a fully periodic packing has no walls. "
            "Allowed: packing.geometry = 'channel' for system waves")
    for packing in packings_of(config):
        check_packing(packing)
        channel = float(initial_configuration(packing)["box"][0])  # the final box is within a few %
        if length != AUTO and length > ABSORBER_MAX_FRACTION * channel:
            raise ConfigError(
                f"waves.absorber_length = {length} d is more than half the channel "
                f"(about {channel:.3g} d long for packing {packing.run_id}). Allowed: absorber_length <= "
                f"{ABSORBER_MAX_FRACTION * channel:.3g}, or auto (or more grains)")
    check_reused_packings(config)
    for omega_hat in config["sweep"]["omega_hat"]:
        period = 2 * math.pi / float(omega_hat)
        if period * (config["drive"]["ramp_periods"] + config["drive"]["lockin_periods"]) > 1e5:
            raise ConfigError(f"sweep.omega_hat = {omega_hat}: ramp and lock-in alone last more than 1e5 "
                              "time units. Allowed: a larger omega_hat or fewer periods")


#: Packing parameters that are not its identity: the sweep it was built for.
_NOT_IDENTITY = ("name",)


def check_reused_packings(config: dict) -> None:
    """``packings_from``: every packing this config defines must already exist in that sweep's folder
    (``packing.h5`` and ``packing.data``), built with exactly this config's identity (dimension,
    n_grains, the ``packing`` block, pressure, seed).  Runs before any LAMMPS time; relative to the
    working directory, as every results path; :class:`ConfigError` naming the key otherwise."""
    if not reuses_packings(config):
        return
    source = packing_sweep(config)
    if source == config["name"]:
        raise ConfigError(f"packings_from = {source!r} names this sweep itself. Allowed: the name of another "
                          "sweep whose results folder holds the packings, or null to build them here")
    for packing in packings_of(config):
        h5 = layout.PACKING_RUN.path(layout.PACKING_H5, source, packing.run_id)
        data = layout.PACKING_RUN.path(layout.PACKING_DATA, source, packing.run_id)
        missing = [p for p in (h5, data) if not os.path.exists(p)]
        if missing:
            raise ConfigError(
                f"packings_from = {source!r}: packing {packing.run_id} (P̂ = {packing.pressure_target:g}, seed "
                f"{packing.seed}) is not in that sweep: {', '.join(missing)} missing (in {os.getcwd()}). Allowed: "
                f"a sweep that built every packing of sweep.pressure × sweep.seed with these packing values, "
                "or packings_from: null to build them here")
        try:
            stored = read_packing_parameters(h5)
        except IncompleteResult as exc:
            raise ConfigError(f"packings_from = {source!r}: {exc}. Rebuild it in sweep {source!r}, or "
                              "packings_from: null") from None
        wanted = packing.as_dict()
        differ = sorted(k for k in set(wanted) | set(stored) if k not in _NOT_IDENTITY
                        and stored.get(k, "<absent>") != wanted.get(k, "<absent>"))
        if differ:
            detail = ", ".join(f"{k} = {stored.get(k, '<absent>')!r} there, {wanted.get(k, '<absent>')!r} here"
                               for k in differ)
            raise ConfigError(
                f"packings_from = {source!r}: packing {packing.run_id} in {h5} was built with other values "
                f"({detail}). Allowed: the same dimension, n_grains, packing block, pressure and seed as "
                "that sweep, or packings_from: null to build these packings here")


def targets(config: dict) -> list[str]:
    """Everything ``rule all`` builds for a waves sweep: the summary, the over-seed table, the
    ensemble-coherent table and its profiles, the figures and every run result."""
    name = config["name"]
    return [layout.SUMMARY.format(name=name), layout.WAVES_BY_PRESSURE.format(name=name),
            layout.WAVES_COHERENT.format(name=name), layout.WAVES_COHERENT_PROFILES.format(name=name),
            *figure_files(config), *result_files(config)]


def figure_files(config: dict) -> list[str]:
    """The sweep's figures, PNG and PDF (``layout.WAVES_FIGURE_NAMES``)."""
    return [layout.figure(stem, ext).format(name=config["name"]) for stem in layout.WAVES_FIGURE_NAMES
            for ext in ("png", "pdf")]


def figure_runs(config: dict) -> list[str]:
    """The runs drawn grain by grain (Figs. 4.6/4.7, 5.2): the highest and the lowest pressure
    (one if the sweep has one), first seed, the middle ω̂ and γ̂ of the sorted sweep lists."""
    runs = expand(config)
    if not runs:
        return []
    sweep = config["sweep"]
    omega = sorted(float(w) for w in sweep["omega_hat"])[len(sweep["omega_hat"]) // 2]
    gamma = sorted(float(g) for g in sweep["gamma_hat"])[len(sweep["gamma_hat"]) // 2]
    seed = sweep["seed"][0]
    pressures = sorted({run.pressure for run in runs}, reverse=True)
    file_name = layout.LINEAR_H5 if config.get("engine") == "linear" else layout.RESULT_H5
    chosen = []
    for p in dict.fromkeys([pressures[0], pressures[-1]]):
        run = next(r for r in runs if r.pressure == p and r.seed == seed and r.omega_hat == omega
                   and r.gamma_hat == gamma)
        chosen.append(layout.WAVES_RUN.path(file_name, config["name"], run.run_id))
    return chosen


def result_files(config: dict) -> list[str]:
    """The per-run HDF5 results of the sweep and the packings it builds (corruption guard; another
    sweep's packings, ``packings_from``, are never moved aside from here: check_config refuses them)."""
    if reuses_packings(config):
        return run_results(config)
    name = config["name"]
    packings = sorted({run.packing_id for run in expand(config)})
    return run_results(config) + [layout.PACKING_RUN.path(layout.PACKING_H5, name, pid) for pid in packings]


def run_results(config: dict) -> list[str]:
    """The per-run result files of the sweep, of its engine (what summary.csv is built from)."""
    file_name = layout.LINEAR_H5 if config.get("engine") == "linear" else layout.RESULT_H5
    return [layout.WAVES_RUN.path(file_name, config["name"], run.run_id) for run in expand(config)]


@dataclass(frozen=True)
class LinearBatch:
    """``engine: linear``: every run of one packing, solved in one job (rule ``solve_waves_linear``).

    A solve takes milliseconds to a second; a Snakemake job per run would spend seconds starting
    Python and importing the stack for each.  One job per packing pays that once per packing.

    Attributes
    ----------
    packing_id : str
        Run id of the packing the runs drive.
    runs : tuple of WavesRun
        Its runs, in :func:`expand` order.
    """

    packing_id: str
    runs: tuple[WavesRun, ...]

    @property
    def run_id(self) -> str:
        """The batch's id: its packing's (the rule's wildcard)."""
        return self.packing_id

    def as_dict(self) -> dict:
        return {"packing_id": self.packing_id, "runs": [run.as_dict() for run in self.runs]}


def linear_batches(config: dict) -> list[LinearBatch]:
    """The runs of a waves sweep with ``engine: linear``, one batch per packing (none otherwise)."""
    if config.get("engine") != "linear":
        return []
    by_packing: dict[str, list[WavesRun]] = {}
    for run in expand(config):
        by_packing.setdefault(run.packing_id, []).append(run)
    return [LinearBatch(packing_id, tuple(runs)) for packing_id, runs in by_packing.items()]


def linear_batch_outputs(config: dict, wildcard: str) -> list[str]:
    """The result file of every run of one batch, as patterns in ``{name}`` and ``{<wildcard>}``
    (the packing id): every packing of a sweep has the same (ω̂, γ̂) runs, and a run's id is its
    packing's id followed by what names the point (:attr:`WavesRun.run_id`)."""
    batches = linear_batches(config)
    if not batches:
        return []
    suffixes = [run.run_id[len(batches[0].packing_id):] for run in batches[0].runs]
    for batch in batches:
        if [run.run_id for run in batch.runs] != [batch.packing_id + suffix for suffix in suffixes]:
            raise ConfigError(f"packing {batch.packing_id}: its runs are not the sweep's (ω̂, γ̂) points")
    pattern = layout.WAVES_RUN.file(layout.LINEAR_H5)
    return [pattern.replace("{waves_id}", "{" + wildcard + "}" + suffix) for suffix in suffixes]


# ----------------------------------------------------------------------------------------------
#  What the packing sets: the stiffest mode, the speeds, the geometry
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PackingBounds:
    """Bounds read off one packing (κ = m_small = d_small = 1).

    Attributes
    ----------
    mu_max : float
        Gershgorin bound on the largest eigenvalue of M^(-1/2) K M^(-1/2), K the contact
        stiffness matrix (normal springs plus the geometric term f/ℓ of each preloaded
        contact): ω_max² ≤ μ_max κ/m_small.  A chain has exactly 4.
    stiffness_scale : float
        s = √(μ_max/4): the packing's top mode is at most s times the chain's.
    branch_max : float
        Longest contact branch ℓ (centre distance).
    c_max : float
        Upper bound of the signal speed, s·ℓ_max (a chain: a per time unit, its largest group speed).
    c_affine : float
        Affine estimate of the longitudinal speed along x, √(M_aff/ρ) with
        M_aff = (1/V) Σ_c κ ℓ_c² n_x⁴ and ρ = Σ m / V (exact for the square lattice: a).
    c_low : float
        Lower bound used for the transit time, ``C_LOW_FRACTION`` · c_affine.
    mean_overlap : float
        Mean contact overlap δ̄ (d_small).
    x_left, x_right : float
        Inner faces: largest x of a left-wall grain, smallest x of a right-wall grain.
    d_max : float
        Largest diameter.
    n_species : int
        S, the number of bulk types (walls are S+1..2S and 2S+1..3S).
    c_longitudinal : float
        The packing's quasi-static longitudinal speed c_L between its walls
        (:func:`analysis.elastic.longitudinal_modulus`, the ``c_L_hat`` of the results): the speed of
        the plane-wave estimate that sizes an ``auto`` absorber.
    mean_mass : float
        Mean mass m̄ of the bulk grains (m_small): the absorber's ``fix viscous`` η is a damping rate η/m̄.
    """

    mu_max: float
    stiffness_scale: float
    branch_max: float
    c_max: float
    c_affine: float
    c_low: float
    mean_overlap: float
    x_left: float
    x_right: float
    d_max: float
    n_species: int
    c_longitudinal: float
    mean_mass: float

    @property
    def length(self) -> float:
        """Distance between the walls' inner faces (d_small)."""
        return self.x_right - self.x_left


def packing_bounds(packing: PackingResult) -> PackingBounds:
    """The bounds of :class:`PackingBounds` from a loaded packing (a channel: its walls are the drive).

    Raises
    ------
    ConfigError
        If the packing has no walls (``geometry = periodic``), before any LAMMPS time.
    """
    g, c = packing.grains, packing.contacts
    walls = np.asarray(g["walls"])
    if packing.geometry != "channel" or not ((walls == -1).any() and (walls == 1).any()):
        raise ConfigError(
            f"packing {packing.path} (geometry {packing.geometry!r}) has no left and right walls: a waves run "
            "drives the left wall of a channel packing. Allowed: a packing built with packing.geometry = "
            "'channel'")
    pairs = np.asarray(c["pairs"], int)
    overlap = np.asarray(c["overlap"], float)
    normal = np.asarray(c["normal"], float)
    diam = np.asarray(g["diameters"], float)
    mass = np.asarray(g["masses"], float)
    x = np.asarray(g["positions"], float)[:, 0]
    if len(pairs) == 0:
        raise ConfigError(f"packing {packing.path}: no contacts")
    i, j = pairs[:, 0], pairs[:, 1]
    branch = 0.5 * (diam[i] + diam[j]) - overlap
    # per contact, |K_ij| ≤ κ(1 + δ/ℓ): the normal spring plus the geometric stiffness f/ℓ of the preload
    k_c = 1.0 + overlap / branch
    row = np.zeros(len(diam))
    off = k_c / np.sqrt(mass[i] * mass[j])
    np.add.at(row, i, k_c / mass[i] + off)
    np.add.at(row, j, k_c / mass[j] + off)
    mu_max = float(row[walls == 0].max())
    scale = math.sqrt(mu_max / 4.0)
    volume = float(np.prod(packing.box_lengths))
    modulus = float(np.sum(branch**2 * normal[:, 0] ** 4)) / volume
    density = float(mass.sum()) / volume
    c_aff = math.sqrt(modulus / density)
    n_species = spec_from_dict(PackingRun, packing.parameters).n_species_types
    # one static sparse solve (0.02 s for 3000 discs), as the result's c_L_hat
    c_l = longitudinal_modulus(LinearSystem.from_packing(packing), wall_skip=WALL_SKIP).c_longitudinal
    return PackingBounds(mu_max=mu_max, stiffness_scale=scale, branch_max=float(branch.max()),
                         c_max=scale * float(branch.max()), c_affine=c_aff, c_low=C_LOW_FRACTION * c_aff,
                         mean_overlap=float(overlap.mean()), x_left=float(x[walls == -1].max()),
                         x_right=float(x[walls == 1].min()), d_max=float(diam.max()), n_species=n_species,
                         c_longitudinal=float(c_l), mean_mass=float(mass[walls == 0].mean()))


def is_resolved(run: WavesRun) -> bool:
    """True when no drive or absorber value of ``run`` is still ``auto``."""
    return AUTO not in (run.amplitude, run.absorber_length, run.absorber_strength, run.absorber_slabs)


def absorber_design(run: WavesRun, bounds: PackingBounds) -> AbsorberDesign | None:
    """The graded layer of ``run`` on its packing (:func:`analysis.absorber.design_absorber`); None
    without a layer (``absorber_length: 0``).

    ``auto`` values are designed at the run's ω̂, γ̂ from the packing's c_L and mean mass; numbers
    are kept (a fixed length with an ``auto`` strength gets the strength best for that length).
    An ``auto`` length is at most ``ABSORBER_MAX_FRACTION`` of the channel and leaves
    ``MIN_FIT_LENGTH`` beyond the wall layer; where two wavelengths do not fit it is that long
    (``limited_by: channel``), its designed reflection is then larger, and the run's measured
    reflection (``absorber_reflection``) says whether the fit can be trusted.
    """
    if run.absorber_length != AUTO and run.absorber_length <= 0:
        return None
    room = min(ABSORBER_MAX_FRACTION * bounds.length,
               bounds.length - MIN_FIT_LENGTH - WALL_SKIP * bounds.d_max - 2.0 * bounds.d_max)
    if room <= 0:
        raise ConfigError(f"waves.absorber_length = {run.absorber_length}: packing {run.packing_id} "
                          f"({bounds.length:.4g} d between the walls) leaves no room for an absorber and a "
                          f"{MIN_FIT_LENGTH:g} d fit. Allowed: more grains, or absorber_length: 0 (engine lammps)")
    return design_absorber(run.omega_hat, run.gamma_hat, bounds.c_longitudinal, bounds.mean_mass, room,
                           length=None if run.absorber_length == AUTO else float(run.absorber_length),
                           strength=None if run.absorber_strength == AUTO else float(run.absorber_strength),
                           slabs=None if run.absorber_slabs == AUTO else int(run.absorber_slabs))


def resolve_run(run: WavesRun, bounds: PackingBounds) -> WavesRun:
    """``run`` with every ``auto`` value replaced by its value on this packing (numbers unchanged);
    a start on the linear steady state gets ``ramp_periods`` = 0 (it has no ramp).

    ``drive.amplitude: auto``: 2A = ``AUTO_AMPLITUDE_FRACTION`` × the mean contact overlap.
    ``waves.absorber_*: auto``: :func:`absorber_design`.  The result is checked by
    :func:`check_against_packing` (before any LAMMPS time) as an explicit run is.
    """
    if run.start == "linear" and run.ramp_periods:
        run = replace(run, ramp_periods=0)  # the drive is at full amplitude from t̂ = 0: no ramp, in the record too
    if is_resolved(run):
        return run
    amplitude = (0.5 * AUTO_AMPLITUDE_FRACTION * bounds.mean_overlap if run.amplitude == AUTO
                 else float(run.amplitude))
    design = absorber_design(run, bounds)
    if design is None:
        layer = {"absorber_length": 0.0,
                 "absorber_strength": 0.0 if run.absorber_strength == AUTO else float(run.absorber_strength),
                 "absorber_slabs": 8 if run.absorber_slabs == AUTO else int(run.absorber_slabs)}
    else:
        layer = {"absorber_length": design.length, "absorber_strength": design.strength,
                 "absorber_slabs": design.slabs}
    return replace(run, amplitude=amplitude, **layer)


def _check_start(start: str, mode: str, engine: str, absorber_length) -> None:
    """``drive.start`` against the rest of a config (:func:`check_config`) or of a run made in code
    (:func:`check_against_packing`): a start on the linear steady state needs a continuous LAMMPS run
    with an absorber (``absorber_length`` a number or ``auto``)."""
    if start not in STARTS:
        raise ConfigError(f"drive.start = {start!r} is not available for system waves. Allowed: {', '.join(STARTS)}")
    if start != "linear":
        return
    if mode != "continuous" or engine != "lammps":
        raise ConfigError(f"drive.start = 'linear' with drive.mode = {mode!r} and engine = {engine!r}: the start on the "
                          "linear steady state is for a continuous drive run by LAMMPS (the linear engine is that steady "
                          "state). Allowed: drive.start = 'rest', or drive.mode = 'continuous' with engine = 'lammps'")
    if absorber_length != AUTO and not float(absorber_length) > 0:
        # the linear steady state of a closed channel holds the far wall's reflection everywhere
        raise ConfigError(f"drive.start = 'linear' with waves.absorber_length = {absorber_length}: the steady state of "
                          "a channel with a reflecting far wall is a standing wave, and a run started on it would fit "
                          "that. Allowed: waves.absorber_length auto (the default) or > 0 with drive.start = 'linear'")


def check_against_packing(run: WavesRun, bounds: PackingBounds) -> None:
    """The checks that need the packing, run before LAMMPS starts (:class:`ConfigError`); ``auto``
    values are resolved first (:func:`resolve_run`)."""
    run = resolve_run(run, bounds)
    _check_start(run.start, run.mode, run.engine, run.absorber_length)
    strain = 2.0 * run.amplitude  # |u_i − u_j| ≤ 2A for any phase difference
    limit = AMPLITUDE_OVERLAP_FRACTION * bounds.mean_overlap
    if strain >= limit:
        raise ConfigError(
            f"drive.amplitude = {run.amplitude} d can move neighbouring grains by up to 2A = {strain:.3g} d, "
            f"more than {AMPLITUDE_OVERLAP_FRACTION:.0%} of the mean overlap {bounds.mean_overlap:.3g} d of "
            f"packing {run.packing_id} (P̂ = {run.pressure:g}): contacts would open or turn nonlinear. "
            f"Allowed: amplitude < {limit / 2.0:.3g} for this packing")
    if run.absorber_length >= bounds.length - MIN_FIT_LENGTH - WALL_SKIP * bounds.d_max:
        raise ConfigError(
            f"waves.absorber_length = {run.absorber_length} d leaves less than {MIN_FIT_LENGTH} d to fit in "
            f"packing {run.packing_id} ({bounds.length:.4g} d between the walls). Allowed: absorber_length < "
            f"{bounds.length - MIN_FIT_LENGTH - WALL_SKIP * bounds.d_max:.4g}")


# ----------------------------------------------------------------------------------------------
#  The plan of one run
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WavesPlan:
    """Derived schedule of one waves run (steps are LAMMPS timesteps; x from the driven face).

    ``run`` is the run with its ``auto`` values resolved on the packing (:func:`resolve_run`),
    ``absorber`` the layer's design record (None without a layer).
    """

    timestep: TimestepPlan
    n_periods: int
    n_steps: int
    sample_start: int
    thermo_every: int
    lockin_start: int
    settle_time: float
    fit_length_target: float
    reflection_free_length: float
    bounds: PackingBounds
    run: WavesRun
    absorber: AbsorberDesign | None
    crop: CropPlan | None = None

    @property
    def duration(self) -> float:
        return self.n_steps * self.timestep.dt_hat

    def as_dict(self) -> dict:
        t = self.timestep
        out = {"dt_hat": t.dt_hat, "steps_per_period": t.steps_per_period, "sample_every": t.sample_every,
               "samples_per_period": t.samples_per_period, "integrator_error": t.error_estimate,
               "limited_by": t.limited_by, "dashpot_correction": t.dashpot_correction,
               "kappa_deck": t.kappa_deck, "gamma_deck": t.gamma_deck, "n_periods": self.n_periods,
               "n_steps": self.n_steps, "sample_start": self.sample_start, "thermo_every": self.thermo_every,
               "lockin_start": self.lockin_start,
               "duration": self.duration, "settle_time": self.settle_time,
               "fit_length_target": self.fit_length_target,
               "reflection_free_length": self.reflection_free_length}
        out.update({f"packing_{k}": v for k, v in asdict(self.bounds).items()})
        out.update(absorber_record(self.absorber))
        if self.crop is not None:
            out.update({f"crop_{k}": v for k, v in self.crop.as_dict().items()})
        return out


def absorber_record(design: AbsorberDesign | None) -> dict:
    """The design of a run's layer as ``absorber_design_*`` plan entries (empty without a layer)."""
    return {} if design is None else {f"absorber_design_{k}": v for k, v in design.as_dict().items()}


def prestress_residual(omega_hat: float, gamma_hat: float, dt_hat: float, prestress_ratio: float) -> float:
    """Estimated relative error of k̂ and α̂ that the corrected dashpot leaves in a packing.

    The deck's κ̂' scales the normal springs and, through the fixed overlaps, the geometric term
    G (block −(f/r)(I − n nᵀ), f = κ̂'δ) alike, while the correction needs only the normal part
    to absorb γ̂' Re ŝ: the time-discrete operator is the exact one times Ω̂²/ω̂² plus
    −γ̂' Re ŝ · G/κ, Re ŝ = (1 − cos ω̂Δt̂)/Δt̂ ≈ ω̂²Δt̂/2.  With G/κ of relative size
    ``prestress_ratio`` (δ/ℓ of the contacts) against the modulus |1 − iω̂γ̂|, q̂ ∝ modulus^(−1/2)
    moves by half of it.  G acts on the transverse relative motion of the contacts, which a
    disordered packing's (non-affine) wave field has more of than an affine strain, hence the
    factor ``PRESTRESS_FACTOR``.  First order in Δt̂, but times δ/ℓ ~ P̂: the uncorrected error
    × δ/ℓ, a few 10⁻⁵ at Δt̂ = 0.05 and P̂ = 10⁻² (tests/test_waves_vs_linear.py).
    """
    _, gamma = deck_coefficients(omega_hat, gamma_hat, dt_hat, corrected=True)
    re_s = 2.0 * math.sin(0.5 * omega_hat * dt_hat) ** 2 / dt_hat
    return PRESTRESS_FACTOR * 0.5 * gamma * re_s * prestress_ratio / abs(1.0 - 1j * omega_hat * gamma_hat)


def _packing_timestep(run: WavesRun, bounds: PackingBounds) -> TimestepPlan:
    """The chain's rule (``grainsound.common.timestep``) on the packing's stability and pre-stress.

    A mode of M^(-1/2) L M^(-1/2) with eigenvalue μ obeys ü + γμu̇ + κμu = 0 (springs and
    dashpots share the contact geometry).  The chain's top mode has μ = 4; with μ = 4s² the
    Jury condition of :func:`grainsound.common.timestep.jury_limit` is s²(κ̂'Δt̂² + 2γ̂'Δt̂) < 1 (uncorrected:
    Δt̂ < stability_limit(sγ̂)/s); we keep the chain's factor ``STABILITY_SAFETY`` and take s from
    the Gershgorin bound (never below 1).  Accuracy: the chain's integrator error plus, when the
    dashpot is corrected, :func:`prestress_residual` with δ/ℓ ≤ the mean overlap (ℓ ≳ d_small).
    """
    # a pulse is broadband: the correction is exact at one frequency only, so pulses run uncorrected
    w, g, corrected = run.omega_hat, run.gamma_hat, bool(run.dashpot_correction) and run.mode == "continuous"
    s = max(1.0, bounds.stiffness_scale)
    ratio = bounds.mean_overlap

    def error(dt: float) -> float:
        err = integrator_error(w, g, dt, corrected)
        return err + prestress_residual(w, g, dt, ratio) if corrected else err

    candidates = {"packing stability": STABILITY_SAFETY * jury_limit(w, g, corrected, scale=s),
                  "ceiling": DT_HAT_CEILING_CORRECTED if corrected else DT_HAT_CEILING}
    hi = min(candidates.values())
    if error(hi) > run.tolerance:
        lo = hi * 1e-6
        for _ in range(80):
            mid = math.sqrt(lo * hi)
            if error(mid) > run.tolerance:
                hi = mid
            else:
                lo = mid
        candidates["accuracy"] = lo
    limited_by = min(candidates, key=candidates.get)
    plan = timestep_from_limit(w, g, candidates[limited_by], limited_by, run.samples_per_period, corrected)
    return replace(plan, error_estimate=error(plan.dt_hat))


def plan_waves_run(run: WavesRun, bounds: PackingBounds) -> WavesPlan:
    """Timestep and duration of ``run`` on a packing; :class:`ConfigError` if the channel is too short.

    The wave must have crossed the fit window, x ≤ x_fit from the driven face, at the lower speed
    bound c_low and then have lasted through ramp, settling and lock-in:
    T ≥ t_settle + x_fit/c_low.  Without an absorber, no reflection from the right wall (at
    distance L) may reach the window before the record ends: x_fit ≤ 2L − c_max·T.  Both hold
    for T = (2L + c_low t_settle)/(c_low + c_max), which gives the largest window,
    x_fit = c_low (T − t_settle).  With the absorber the window ends at its start (less a margin
    of two diameters) and T follows from the first condition alone.

    A pulse (``mode: pulse``) has t_settle = 2·t_max (the pulse has left the wall) instead of the
    ramp, settling and lock-in, and is recorded from step 0 (:mod:`analysis.spectral` needs the
    record from rest).

    A run started on the linear steady state (``start: linear``) keeps the transit x_fit/c_low: a
    departure from the linear model (a contact that changes near the wall) reaches the whole window
    before the lock-in; only the ramp is dropped.
    """
    design = absorber_design(run, bounds)
    run = resolve_run(run, bounds)
    check_against_packing(run, bounds)
    tplan = _packing_timestep(run, bounds)
    period = 2.0 * math.pi / run.omega_hat
    if run.mode == "pulse":
        # the whole pulse leaves the wall by 2·t_max (its envelope is then 2^(−2 factor²) of the peak);
        # the record starts at rest (step 0) and must hold the pulse's passage of the window
        settle = 2.0 * run.pulse_peak_factor * run.pulse_cycles * period
    else:
        # a start on the linear steady state has no ramp: the drive is at full amplitude from t̂ = 0
        settle = (run.ramp_periods + SETTLE_PERIODS + run.lockin_periods) * period
    length = bounds.length
    skip = WALL_SKIP * bounds.d_max
    if run.mode == "pulse":
        # A pulse's spectral ratios need every receiver's whole passage without any reflection: the
        # nearest reflector (the absorber's entrance, or the wall) bounds the window as the wall does
        # for an unabsorbed continuous run (its record would otherwise ring with what the layer sends
        # back).  Shorter than the continuous plan with an absorber: only the window is crossed.
        reflector = length - run.absorber_length if run.absorber_length > 0 else length
        duration = (2.0 * reflector + bounds.c_low * settle) / (bounds.c_low + bounds.c_max)
        fit_target = bounds.c_low * (duration - settle)
    elif run.absorber_length > 0:
        fit_target = length - run.absorber_length - 2.0 * bounds.d_max
        duration = settle + fit_target / bounds.c_low
    else:
        duration = (2.0 * length + bounds.c_low * settle) / (bounds.c_low + bounds.c_max)
        fit_target = bounds.c_low * (duration - settle)
    if fit_target - skip < MIN_FIT_LENGTH:
        need = settle * bounds.c_low * bounds.c_max / (bounds.c_low + bounds.c_max)
        raise ConfigError(
            f"packing {run.packing_id} is too short for ω̂ = {run.omega_hat}: the "
            f"{'pulse' if run.mode == 'pulse' else 'ramp, settling and lock-in'} last(s) {settle:.4g} time units, "
            f"and with the speed bounds c_low = {bounds.c_low:.3g}, c_max = "
            f"{bounds.c_max:.3g} the reflection-free steady window is {fit_target:.3g} d long, less than "
            f"{MIN_FIT_LENGTH:g} d beyond the wall layer ({skip:.3g} d). Allowed: a channel longer than about "
            f"{length + (MIN_FIT_LENGTH + skip + need - fit_target) / 2:.4g} d (more grains), a larger "
            "omega_hat, " + ("fewer pulse_cycles or a smaller pulse_peak_factor, or a shorter waves.absorber_length"
                             if run.mode == "pulse" else
                             "fewer ramp_periods/lockin_periods, or waves.absorber_length > 0"))
    n_periods = int(math.ceil(duration / period - 1e-9))
    n_steps = n_periods * tplan.steps_per_period
    duration = n_steps * tplan.dt_hat
    if run.mode == "pulse":
        reflection_free = 2.0 * reflector - bounds.c_max * duration
    else:
        reflection_free = (math.inf if run.absorber_length > 0 else 2.0 * length - bounds.c_max * duration)
    lockin_start = (n_periods - run.lockin_periods) * tplan.steps_per_period
    sample_start = 0 if (run.mode == "pulse" or run.record == "run") else lockin_start
    thermo_every = max(tplan.sample_every, (n_steps // 20) // tplan.sample_every * tplan.sample_every)
    return WavesPlan(timestep=tplan, n_periods=n_periods, n_steps=n_steps, sample_start=sample_start,
                     thermo_every=thermo_every, lockin_start=lockin_start, settle_time=settle, fit_length_target=fit_target,
                     reflection_free_length=reflection_free, bounds=bounds, run=run, absorber=design)


def plan_on_packing(run: WavesRun, packing: PackingResult, bounds: PackingBounds | None = None) -> WavesPlan:
    """:func:`plan_waves_run` on the packing itself, cropped where ``run.crop`` and the packing allow
    (:func:`grainsound.waves.crop.plan_crop`; LAMMPS continuous runs on the contact network only).

    The run's ``auto`` values are resolved on the whole packing; a cropped plan is then planned on the
    bounds of the cropped channel (the same bounds with the new right wall's inner face: the kept bulk
    grains are a subset, so the stiffness bound and the speeds stay valid) and records the cut
    (``plan.crop``; ``crop_*`` in its dict, with the whole channel's steps and the atom-steps saved).

    Parameters
    ----------
    run : WavesRun
        The run as the config spells it (``auto`` values allowed).
    packing : PackingResult
        Its packing, whole.
    bounds : PackingBounds, optional
        ``packing_bounds(packing)`` when the caller has it already.

    Returns
    -------
    WavesPlan
    """
    bounds = packing_bounds(packing) if bounds is None else bounds
    plan = plan_waves_run(run, bounds)
    applies = (run.engine == "lammps" and run.mode == "continuous" and run.network == "contacts"
               and plan.absorber is not None)
    g = packing.grains
    crop = plan_crop(run.crop if applies else "none",
                     alpha_estimate=plan.absorber.q_estimate_imag if plan.absorber is not None else math.nan,
                     absorber_length=float(plan.run.absorber_length), x_left=bounds.x_left, x_right=bounds.x_right,
                     d_max=bounds.d_max, wall_thickness=float(packing.parameters.get("wall_thickness", 3.0)),
                     positions_x=np.asarray(g["positions"], float)[:, 0], walls=np.asarray(g["walls"]))
    if crop is None:
        return plan
    cropped = plan_waves_run(plan.run, replace(bounds, x_right=crop.x_right))
    whole_atom_steps = float(crop.n_grains) * plan.n_steps
    crop = replace(crop, whole_n_steps=plan.n_steps,
                   atom_step_saving=whole_atom_steps / (float(crop.n_kept) * cropped.n_steps))
    return replace(cropped, crop=crop)


def deck_variables(run: WavesRun, plan: WavesPlan) -> dict:
    """The value of every ``index`` variable of ``lammps_inputs/waves.lmp`` for this run (its
    ``auto`` values as resolved in ``plan``, whose ``plan.run`` is this run resolved on the packing)."""
    if not is_resolved(run):
        run = plan.run
    return {
        "dimension": run.dimension,
        "n_species": plan.bounds.n_species,
        "kappa": plan.timestep.kappa_deck,   # κ̂', γ̂': the corrected coefficients (or 1, γ̂)
        "gamma": plan.timestep.gamma_deck,
        "omega": run.omega_hat,
        "amplitude": run.amplitude,
        "drive_mode": run.mode,
        "ramp_periods": plan.run.ramp_periods,  # 0 for a start on the linear steady state (resolve_run)
        "start": run.start,
        "pulse_cycles": run.pulse_cycles,
        "pulse_peak_factor": run.pulse_peak_factor,
        "absorber_length": run.absorber_length,
        "absorber_strength": run.absorber_strength,
        "absorber_slabs": run.absorber_slabs,
        "dt": plan.timestep.dt_hat,
        "n_steps": plan.n_steps,
        "sample_start": plan.sample_start,
        "sample_every": plan.timestep.sample_every,
        "thermo_every": plan.thermo_every,
        "network": run.network,
    }


def absorber_damping(run: WavesRun, x0: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """The ``fix viscous`` coefficient γ_i of every grain in ``lammps_inputs/waves.lmp``'s absorber.

    The same layer as the deck's: bulk grains with initial x in slab s = 1 … n of
    [x_R − L, x_R] (x_R the right wall's innermost grain centre, L = ``absorber_length``) get
    γ_s = ``absorber_strength`` ((s − ½)/n)²; every other grain 0.  The linear engine applies it as
    the per-grain ``eta`` of :func:`analysis.linear_response.driven_response`.
    """
    if not is_resolved(run):
        raise ValueError(f"run {run.run_id}: absorber values still 'auto'; resolve them on the packing first "
                         "(grainsound.waves.plan.resolve_run)")
    x0 = np.asarray(x0, dtype=float)
    walls = np.asarray(walls)
    eta = np.zeros(len(x0))
    if run.absorber_length <= 0 or run.absorber_strength <= 0:
        return eta
    x_right = float(x0[walls == 1].min())
    start, width = x_right - run.absorber_length, run.absorber_length / run.absorber_slabs
    slab = np.floor((x0 - start) / width).astype(int)  # 0-based slab index
    inside = (walls == 0) & (x0 >= start) & (slab < run.absorber_slabs)
    eta[inside] = slab_damping(run.absorber_strength, run.absorber_slabs)[slab[inside]]
    return eta


def consumed_runs(config: dict) -> dict[str, list]:
    """The runs of each consumed system this sweep needs built: its packings, none when it reuses
    another sweep's (``packings_from``: they are inputs then, never planned as ``build_packing`` jobs)."""
    return {"packing": [] if reuses_packings(config) else packings_of(config)}


def estimate_inputs(config: dict) -> list[str]:
    """The files the cost estimate reads before any run: the packings (their bounds set each plan)."""
    return [layout.PACKING_RUN.path(layout.PACKING_H5, packing_sweep(config), p.run_id) for p in packings_of(config)]


def cost_jobs(runs: list[WavesRun], config: dict, results_root) -> list[tuple[str, str, float, dict]]:
    """``(rule, job, work, disk work)`` of every job that computes ``runs`` (for
    :mod:`grainsound.common.cost`), planned on the sweep's packings: work is atom-steps (every grain
    of the packing, walls too) for LAMMPS, grain-frames for extraction; the disk work of a run is its
    grain-frames and grains, priced by the calibration's ``waves_run`` entry.  The linear engine's runs
    are one job per packing (:func:`linear_batches`) whose work is grain-solves, the packing's grains
    × its runs (each run is a driven solve, a fit and a result file, all linear in N); its disk is
    the calibration's ``waves_linear_run`` entry: per job, per result file and per grain of a result."""
    out, loaded = [], {}

    def packing_of(packing_id: str):
        if packing_id not in loaded:
            h5 = Path(results_root) / layout.PACKING_RUN.path(layout.PACKING_H5, packing_sweep(config), packing_id)
            if not h5.exists():
                raise FileNotFoundError(f"{h5}: a waves estimate needs the sweep's packings (build them first: "
                                        f"snakemake --configfile ... estimate does)")
            result = load_packing(h5)
            loaded[packing_id] = (packing_bounds(result), len(result.grains["diameters"]), result)
        return loaded[packing_id]

    for run in runs:
        if run.engine == "linear":
            continue
        bounds, atoms, packing = packing_of(run.packing_id)
        plan = plan_on_packing(run, packing, bounds)
        atoms = plan.crop.n_kept if plan.crop is not None else atoms
        frames = (plan.n_steps - plan.sample_start) // plan.timestep.sample_every + 1
        out += [("render_waves_deck", run.run_id, 0.0, {}),
                ("run_waves", run.run_id, float(atoms * plan.n_steps),
                 {"waves_run": {"grain_frame": atoms * frames, "grain": atoms}}),
                ("extract_waves", run.run_id, float(atoms * frames), {})]
    wanted = {run.run_id for run in runs}
    for batch in linear_batches(config):
        solved = [run for run in batch.runs if run.run_id in wanted]
        if solved:
            grains = packing_of(batch.packing_id)[1]
            out.append(("solve_waves_linear", batch.packing_id, float(grains * len(solved)),
                        {"waves_linear_run": {"result": len(solved), "grain": grains * len(solved)}}))
    out += [("aggregate", config["name"], 0.0, {}), ("waves_figures", config["name"], 0.0, {})]
    return out
