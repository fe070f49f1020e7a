"""The results layout: every file name and path pattern of the pipeline, defined once.

The lowest layer both sides may import (``analysis`` never imports ``grainsound``): the
Snakefile's rules declare these paths, the jobs receive them as arguments, the notebook API
finds results through them, and the LAMMPS templates write exactly the names below
(``tests/test_layout.py`` parses ``lammps_inputs/*.lmp`` against :data:`DECK_WRITES`).

Three groups:

* **file names** inside a run folder or a sweep folder (``SIGNAL_DUMP = "signal.dump"``), the
  same for every system;
* **run folders**: one :class:`RunFolder` per system (``CHAIN_RUN``, ``WAVES_RUN``,
  ``PACKING_RUN``), which turns a file name into that system's pattern
  (``CHAIN_RUN.file(RESULT_H5)`` is ``results/{name}/runs/{run_id}/result.h5``), so a new system
  gets its paths from its folder and wildcard, without new constants;
* **sweep files**: the patterns of one sweep's tables, figures, logs and benchmarks, including
  the system-specific ones (``PACKINGS_TABLE``, ``WAVES_BY_PRESSURE``, ``WAVES_COHERENT``, the figure stems).
"""

from __future__ import annotations

from dataclasses import dataclass

# ----------------------------------------------------------------------------------------------
#  File names
# ----------------------------------------------------------------------------------------------
#: A run's identity and plan (written by the render job).
PARAMS_JSON = "params.json"
#: Timings and versions of a finished LAMMPS run (written last: its presence means the run finished).
RUN_JSON = "run.json"
#: The LAMMPS log of a run (progress lines included).
LAMMPS_LOG = "log.lammps"
#: Reference positions at step 0 (``id type x y z``, ``%.17g``).
INITIAL_DUMP = "initial.dump"
#: Positions every ``sample_every`` steps (the signal the extraction fits).
SIGNAL_DUMP = "signal.dump"
#: The last step (chain: ``id type x vx fx``; waves: also the contact counts).
FINAL_DUMP = "final.dump"
#: Chain: the driven grain's time, displacement and velocity.
DRIVE_TXT = "drive.txt"
#: Chain: the energy terms the balance needs (start and end of the recorded window).
ENERGY_TXT = "energy.txt"
#: Chain: sampled power and dashpot terms (``health_every`` > 1).
HEALTH_TXT = "health.txt"
#: Waves: the driven wall's last state and the contact changes.
CONTACTS_TXT = "contacts.txt"
#: Waves: the x force of the grains on the driven wall.
WALL_FORCE_TXT = "wall_force.txt"
#: A run's HDF5 result (the LAMMPS engine) ...
RESULT_H5 = "result.h5"
#: ... and the linear engine's frequency-domain solve of the same run.
LINEAR_H5 = "linear.h5"
#: A packing's HDF5 result and its LAMMPS data file (what a waves deck reads).
PACKING_H5 = "packing.h5"
PACKING_DATA = "packing.data"
#: The packing with a bond at every contact (waves ``network: bonds``; written per run, in scratch).
BONDED_DATA = "bonded.data"
#: A waves run's start on the linear steady state (``start: linear``; written per run, in scratch).
START_DUMP = "start.dump"
#: The packing protocol's files in its scratch folder: the seeded start, the compressed packing,
#: and what a compression that did not converge leaves behind.
INITIAL_DATA = "initial.data"
#: Plane-wave decay (``plane_wave.lmp``): the rattler-free backbone of a periodic packing it reads, and
#: the plane wave's projections it writes.
BACKBONE_DATA = "backbone.data"
PLANE_WAVE_TXT = "plane_wave.txt"
COMPRESSED_DATA = "compressed.data"
NOT_CONVERGED_DATA = "not_converged.data"
#: A sweep's one table, one row per run, and its wall-clock numbers (never in the summary).
SUMMARY_CSV = "summary.csv"
TIMINGS_CSV = "timings.csv"


def template_name(system: str) -> str:
    """The deck template of ``system`` in ``lammps_inputs/``, e.g. ``chain.lmp``."""
    return f"{system}.lmp"


def deck_name(system: str) -> str:
    """The rendered deck of one run of ``system``, e.g. ``in.chain.lmp``."""
    return f"in.{system}.lmp"


#: The files each template writes into its working folder (``dump``, ``write_dump``, ``fix print``,
#: ``fix ave/time file``, ``print ... file``, ``write_data``): a run job moves exactly these into place.
DECK_WRITES = {
    "chain.lmp": (INITIAL_DUMP, SIGNAL_DUMP, DRIVE_TXT, FINAL_DUMP, ENERGY_TXT, HEALTH_TXT),
    "waves.lmp": (INITIAL_DUMP, SIGNAL_DUMP, FINAL_DUMP, CONTACTS_TXT, WALL_FORCE_TXT),
    "packing.lmp": (COMPRESSED_DATA, NOT_CONVERGED_DATA),
    "packing_check.lmp": (),
    "plane_wave.lmp": (PLANE_WAVE_TXT,),
}
#: The files each template reads from its working folder (``read_data``): the job copies them in.
DECK_READS = {
    "chain.lmp": (),
    "waves.lmp": (PACKING_DATA, BONDED_DATA, START_DUMP),
    "packing.lmp": (INITIAL_DATA,),
    "packing_check.lmp": (),
    "plane_wave.lmp": (BACKBONE_DATA,),
}

# ----------------------------------------------------------------------------------------------
#  Run folders
# ----------------------------------------------------------------------------------------------
#: One sweep's folder.
RESULTS = "results/{name}"


def rule_log(rule: str, wildcard: str | None = None) -> str:
    """A rule's own script log: one per sweep, or one per job when ``wildcard`` names it."""
    return f"{RESULTS}/logs/{rule}" + (f"/{{{wildcard}}}" if wildcard else "") + ".log"


def rule_benchmark(rule: str, wildcard: str | None = None) -> str:
    """A rule's Snakemake benchmark file, like :func:`rule_log` (the folder is the rule's name)."""
    return f"{RESULTS}/benchmarks/{rule}" + (f"/{{{wildcard}}}" if wildcard else "") + ".tsv"


@dataclass(frozen=True)
class RunFolder:
    """The path patterns of one system's run folders: ``results/{name}/<folder>/{<wildcard>}/<file>``.

    Each system has its own wildcard, so one system's wildcard constraint never applies to another's
    paths.
    """

    system: str
    folder: str
    wildcard: str

    @property
    def dir(self) -> str:
        """The pattern of one run folder."""
        return f"{RESULTS}/{self.folder}/{{{self.wildcard}}}"

    def file(self, file_name: str) -> str:
        """The pattern of ``file_name`` (one of this module's names) in a run folder."""
        return f"{self.dir}/{file_name}"

    @property
    def deck(self) -> str:
        """The pattern of a run's rendered deck (:func:`deck_name`)."""
        return self.file(deck_name(self.system))

    def path(self, file_name: str, name: str, run_id: str) -> str:
        """``file_name`` in the folder of run ``run_id`` of sweep ``name``."""
        return self.file(file_name).format(name=name, **{self.wildcard: run_id})

    def log(self, rule: str) -> str:
        """A per-run rule's script log (:func:`rule_log` with this folder's wildcard)."""
        return rule_log(rule, self.wildcard)

    def benchmark(self, rule: str) -> str:
        """A per-run rule's benchmark file (:func:`rule_benchmark` with this folder's wildcard)."""
        return rule_benchmark(rule, self.wildcard)


#: System chain: one folder per run under ``runs/``.
CHAIN_RUN = RunFolder("chain", "runs", "run_id")
#: System waves: one folder per run under ``waves/``.
WAVES_RUN = RunFolder("waves", "waves", "waves_id")
#: System packing: one folder per packing under ``packings/`` (no deck of its own: the protocol
#: renders its templates in scratch).
PACKING_RUN = RunFolder("packing", "packings", "packing_id")

# ----------------------------------------------------------------------------------------------
#  Sweep files
# ----------------------------------------------------------------------------------------------
#: The sweep's summary (chain and waves: one row per run) and timings (written by rule aggregate).
SUMMARY = f"{RESULTS}/{SUMMARY_CSV}"
TIMINGS = f"{RESULTS}/{TIMINGS_CSV}"
#: System packing: its summary, one row per packing (written by rule aggregate).
PACKINGS_TABLE = f"{RESULTS}/packings.csv"
#: System waves: mean ± std over seeds per (P̂, ω̂, γ̂), written by rule aggregate beside the summary.
WAVES_BY_PRESSURE = f"{RESULTS}/waves_by_pressure.csv"
#: System waves: the ensemble-coherent wave per (P̂, ω̂, γ̂) (analysis.coherent), and its slab profiles.
WAVES_COHERENT = f"{RESULTS}/waves_coherent.csv"
WAVES_COHERENT_PROFILES = f"{RESULTS}/waves_coherent_profiles.csv"
#: System fit: the fitted (c0, f*).
FIT_JSON = f"{RESULTS}/fit.json"
#: The cost model's estimate of the sweep (rule estimate): the printed table and its numbers.
ESTIMATE = f"{RESULTS}/estimate.txt"
ESTIMATE_JSON = f"{RESULTS}/estimate.json"
#: The sweep's figures (PNG and PDF of each stem).
FIGURES = f"{RESULTS}/figures"
#: System chain: Figs. of a sweep (dispersion against theory, last snapshot, amplitude profiles).
CHAIN_FIGURE_NAMES = ("dispersion", "snapshot", "profile")
#: System waves: Figs. 4.8/4.9, 4.6/4.7, 5.2 and 5.1 of the thesis.
WAVES_FIGURE_NAMES = ("waves_dispersion", "waves_displacement", "waves_amplitude", "waves_grain_motion")
#: System packing: one force-network figure per packing, and φ/Z/P̂ across the sweep.
PACKING_FIGURE = "packing_{packing_id}"
PACKING_SWEEP_FIGURE = "packings_sweep"
#: System fit: the data against the fit, and against every model.
FIT_FIGURE = "fit"
MODELS_FIGURE = "models_vs_data"


def figure(stem: str, ext: str = "png") -> str:
    """A sweep figure, e.g. ``results/{name}/figures/dispersion.png``."""
    return f"{FIGURES}/{stem}.{ext}"
