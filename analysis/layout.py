"""Every path pattern of the pipeline, in one place (used by the Snakefile and the notebook API)."""

RESULTS = "results/{name}"
RUN_DIR = RESULTS + "/runs/{run_id}"
DECK = RUN_DIR + "/in.chain.lmp"
PARAMS = RUN_DIR + "/params.json"
LAMMPS_LOG = RUN_DIR + "/log.lammps"
RUN_JSON = RUN_DIR + "/run.json"
RESULT = RUN_DIR + "/result.h5"
#: engine: linear — the frequency-domain solve of the same run
LINEAR_RESULT = RUN_DIR + "/linear.h5"
SUMMARY = RESULTS + "/summary.csv"
TIMINGS = RESULTS + "/timings.csv"
FIGURES = RESULTS + "/figures"
FIGURE_NAMES = ("dispersion", "snapshot", "profile")
LOGS = RESULTS + "/logs/{rule}/{run_id}.log"
BENCHMARKS = RESULTS + "/benchmarks/{rule}/{run_id}.tsv"
FIT_JSON = RESULTS + "/fit.json"
#: the cost model's estimate of the sweep (rule estimate): the printed table and its numbers
ESTIMATE = RESULTS + "/estimate.txt"
ESTIMATE_JSON = RESULTS + "/estimate.json"
FIT_FIGURE = RESULTS + "/figures/fit"
MODELS_FIGURE = RESULTS + "/figures/models_vs_data"
PACKING_DIR = RESULTS + "/packings/{packing_id}"
PACKING_H5 = PACKING_DIR + "/packing.h5"
PACKING_DATA = PACKING_DIR + "/packing.data"
PACKING_LAMMPS_LOG = PACKING_DIR + "/log.lammps"
PACKINGS_CSV = RESULTS + "/packings.csv"
PACKING_FIGURE = RESULTS + "/figures/packing_{packing_id}"
PACKING_SWEEP_FIGURE = RESULTS + "/figures/packings_sweep"
SIGNAL_DUMP = RUN_DIR + "/signal.dump"
INITIAL_DUMP = RUN_DIR + "/initial.dump"
DRIVE_TXT = RUN_DIR + "/drive.txt"
FINAL_DUMP = RUN_DIR + "/final.dump"
ENERGY_TXT = RUN_DIR + "/energy.txt"
HEALTH_TXT = RUN_DIR + "/health.txt"

# system waves: one folder per run (its own wildcard, so the chain's run_id constraint never applies)
WAVES_DIR = RESULTS + "/waves/{waves_id}"
WAVES_DECK = WAVES_DIR + "/in.waves.lmp"
WAVES_PARAMS = WAVES_DIR + "/params.json"
WAVES_LAMMPS_LOG = WAVES_DIR + "/log.lammps"
WAVES_RUN_JSON = WAVES_DIR + "/run.json"
WAVES_SIGNAL = WAVES_DIR + "/signal.dump"
WAVES_INITIAL = WAVES_DIR + "/initial.dump"
WAVES_FINAL = WAVES_DIR + "/final.dump"
WAVES_CONTACTS = WAVES_DIR + "/contacts.txt"
WAVES_WALL_FORCE = WAVES_DIR + "/wall_force.txt"
WAVES_RESULT = WAVES_DIR + "/result.h5"
#: engine: linear — the frequency-domain solve of the same run
WAVES_LINEAR_RESULT = WAVES_DIR + "/linear.h5"
#: mean ± std over seeds per (P̂, ω̂, γ̂), written by the waves aggregate job
WAVES_BY_PRESSURE = RESULTS + "/waves_by_pressure.csv"
#: figures of a waves sweep (PNG and PDF each): Figs. 4.8/4.9, 4.6/4.7 and 5.2 of the thesis
WAVES_FIGURE_NAMES = ("waves_dispersion", "waves_displacement", "waves_amplitude", "waves_grain_motion")


def figure(stem: str, ext: str = "png") -> str:
    """A sweep figure, e.g. ``results/{name}/figures/dispersion.png``."""
    return f"{FIGURES}/{stem}.{ext}"


def rule_log(rule: str, wildcard: str | None = None) -> str:
    """A rule's own script log: one per sweep, or one per job when ``wildcard`` names it."""
    return f"{RESULTS}/logs/{rule}" + (f"/{{{wildcard}}}" if wildcard else "") + ".log"


def rule_benchmark(rule: str, wildcard: str | None = None) -> str:
    """A rule's Snakemake benchmark file, like :func:`rule_log`."""
    return f"{RESULTS}/benchmarks/{rule}" + (f"/{{{wildcard}}}" if wildcard else "") + ".tsv"
