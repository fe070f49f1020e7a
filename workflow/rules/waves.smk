# system: waves — sound through jammed packings driven by the left wall (grainsound/waves/plan.py):
# render a deck per run (checked against its packing first), run LAMMPS, extract α̂ and k̂ with
# uncertainties, aggregate summary.csv.  The packings are built by packing.smk, once for every
# run that uses them (these rules depend on its outputs).
from grainsound import waves as waves_system

# every validated value of each run: its identity (execution settings are not in it)
WAVES_RUNS = SpecTable(waves_system.expand(config), "waves_id")
# the sweep whose folder holds the packings: this one, or packings_from (reused, never rebuilt)
PACKING_SWEEP = waves_system.packing_sweep(config)
# how each run executes (threads/tasks from resources.mpi_ranks or its packing's grain count)
WAVES_JOBS = LammpsJobs(config["resources"], WAVES_RUNS, n_grains=config["n_grains"])


wildcard_constraints:
    waves_id=WAVES_RUNS.constraint,


# summary.csv is also the chain's aggregate output: the active system's rule makes it
if config["system"] == waves_system.SYSTEM:

    ruleorder: aggregate_waves > aggregate_sweep

else:

    ruleorder: aggregate_sweep > aggregate_waves


rule render_waves_deck:
    input:
        template=str(TEMPLATES / "waves.lmp"),
        packing_h5=WAVES_RUNS.path_of(layout.PACKING_H5, name=PACKING_SWEEP),
    output:
        deck=layout.WAVES_DECK,
        params=layout.WAVES_PARAMS,
    params:
        run=WAVES_RUNS.params,
    log:
        layout.rule_log("render_waves", "waves_id"),
    benchmark:
        layout.rule_benchmark("render_waves", "waves_id")
    # one run's jobs are one cluster job; the slurm profile's group-components batches runs
    group:
        "waves_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/render_waves_deck.py"


rule run_waves:
    input:
        deck=layout.WAVES_DECK,
        params=layout.WAVES_PARAMS,
        packing_data=WAVES_RUNS.path_of(layout.PACKING_DATA, name=PACKING_SWEEP),
        # the contact network (network: bonds bonds its pairs)
        packing_h5=WAVES_RUNS.path_of(layout.PACKING_H5, name=PACKING_SWEEP),
    output:
        run_json=layout.WAVES_RUN_JSON,
        signal=layout.WAVES_SIGNAL,
        initial=layout.WAVES_INITIAL,
        final=layout.WAVES_FINAL,
        contacts=layout.WAVES_CONTACTS,
        wall_force=layout.WAVES_WALL_FORCE,
    log:
        script=layout.rule_log("run_waves", "waves_id"),
        lammps=layout.WAVES_LAMMPS_LOG,
    benchmark:
        layout.rule_benchmark("run_waves", "waves_id")
    threads: WAVES_JOBS.threads
    # one SLURM task per rank, one core per task, ranks started by srun (as run_chain)
    resources:
        mpi_ranks=WAVES_JOBS.threads,
        tasks=WAVES_JOBS.tasks,
        cpus_per_task=WAVES_JOBS.cpus_per_task,
        mpi=WAVES_JOBS.mpi,
        runtime=WAVES_JOBS.runtime,
        mem_mb=WAVES_JOBS.mem_mb,
    group:
        "waves_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/run_waves.py"


rule extract_waves:
    input:
        deck=layout.WAVES_DECK,
        params=layout.WAVES_PARAMS,
        run_json=layout.WAVES_RUN_JSON,
        signal=layout.WAVES_SIGNAL,
        initial=layout.WAVES_INITIAL,
        final=layout.WAVES_FINAL,
        contacts=layout.WAVES_CONTACTS,
        wall_force=layout.WAVES_WALL_FORCE,
        packing_h5=WAVES_RUNS.path_of(layout.PACKING_H5, name=PACKING_SWEEP),
    output:
        result=layout.WAVES_RESULT,
    log:
        layout.rule_log("extract_waves", "waves_id"),
    benchmark:
        layout.rule_benchmark("extract_waves", "waves_id")
    group:
        "waves_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/extract_waves.py"


# engine: linear — the same runs from the frequency-domain solve of the packing (no deck, no LAMMPS),
# every run of one packing in one job: a solve takes milliseconds to a second, a job's start-up seconds
LINEAR_BATCHES = SpecTable(waves_system.linear_batches(config), "waves_packing")


wildcard_constraints:
    waves_packing=LINEAR_BATCHES.constraint,


if LINEAR_BATCHES.by_id:

    rule solve_waves_linear:
        input:
            packing_h5=LINEAR_BATCHES.path_of(layout.PACKING_H5, name=PACKING_SWEEP),
        output:
            results=waves_system.linear_batch_outputs(config, "waves_packing"),
        params:
            batch=LINEAR_BATCHES.params,
        log:
            layout.rule_log("solve_waves_linear", "waves_packing"),
        benchmark:
            layout.rule_benchmark("solve_waves_linear", "waves_packing")
        group:
            "waves_run"
        conda:
            "../envs/grainsound.yaml"
        script:
            "../../scripts/solve_waves_linear.py"


rule aggregate_waves:
    input:
        results=waves_system.run_results(config),
    output:
        summary=layout.SUMMARY,
        timings=layout.TIMINGS,
        by_pressure=layout.WAVES_BY_PRESSURE,
    log:
        layout.rule_log("aggregate_waves"),
    benchmark:
        layout.rule_benchmark("aggregate_waves")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/aggregate_waves.py"


rule waves_figures:
    input:
        summary=layout.SUMMARY,
        by_pressure=layout.WAVES_BY_PRESSURE,
        field_results=waves_system.figure_runs(config),
    output:
        dispersion=report(layout.figure("waves_dispersion"), caption="../report/waves_dispersion.rst",
                          category="Waves"),
        displacement=report(layout.figure("waves_displacement"), caption="../report/waves_displacement.rst",
                            category="Waves"),
        amplitude=report(layout.figure("waves_amplitude"), caption="../report/waves_amplitude.rst",
                         category="Waves"),
        grain_motion=report(layout.figure("waves_grain_motion"), caption="../report/waves_grain_motion.rst",
                            category="Waves"),
        pdf=[layout.figure(fig, "pdf") for fig in layout.WAVES_FIGURE_NAMES],
    params:
        name=NAME,
    log:
        layout.rule_log("waves_figures"),
    benchmark:
        layout.rule_benchmark("waves_figures")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/plot_waves.py"
