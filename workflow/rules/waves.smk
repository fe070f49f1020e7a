# system: waves — sound through jammed packings driven by the left wall (grainsound/waves/plan.py):
# render a deck per run (checked against its packing first), run LAMMPS, extract α̂ and k̂ with
# uncertainties, draw the figures (summary.csv and waves_by_pressure.csv are rule aggregate's,
# workflow/rules/aggregate.smk).  The packings are built by packing.smk, once for every run that
# uses them (these rules depend on its outputs).
from grainsound import waves as waves_system

# every validated value of each run: its identity (execution settings are not in it)
WAVES_RUNS = SpecTable(waves_system.expand(config), "waves_id")
# the sweep whose folder holds the packings: this one, or packings_from (reused, never rebuilt)
PACKING_SWEEP = waves_system.packing_sweep(config)
# how each run executes (threads/tasks from resources.mpi_ranks or its packing's grain count)
WAVES_JOBS = LammpsJobs(config["resources"], WAVES_RUNS, n_grains=config["n_grains"])
WAVES_RUN = layout.WAVES_RUN
# the packing files of each run (in PACKING_SWEEP's folder)
PACKING_H5_OF_RUN = WAVES_RUNS.path_of(layout.PACKING_RUN.file(layout.PACKING_H5), name=PACKING_SWEEP)
PACKING_DATA_OF_RUN = WAVES_RUNS.path_of(layout.PACKING_RUN.file(layout.PACKING_DATA), name=PACKING_SWEEP)


wildcard_constraints:
    waves_id=WAVES_RUNS.constraint,


rule render_waves_deck:
    input:
        template=str(TEMPLATES / "waves.lmp"),
        packing_h5=PACKING_H5_OF_RUN,
    output:
        deck=WAVES_RUN.deck,
        params=WAVES_RUN.file(layout.PARAMS_JSON),
    params:
        run=WAVES_RUNS.params,
    log:
        script=WAVES_RUN.log("render_waves_deck"),
    benchmark:
        WAVES_RUN.benchmark("render_waves_deck")
    # one run's jobs are one cluster job; the slurm profile's group-components batches runs
    group:
        "waves_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/render_waves_deck.py"


rule run_waves:
    input:
        deck=WAVES_RUN.deck,
        params=WAVES_RUN.file(layout.PARAMS_JSON),
        packing_data=PACKING_DATA_OF_RUN,
        # the contact network (network: bonds bonds its pairs)
        packing_h5=PACKING_H5_OF_RUN,
    output:
        run_json=WAVES_RUN.file(layout.RUN_JSON),
        signal=WAVES_RUN.file(layout.SIGNAL_DUMP),
        initial=WAVES_RUN.file(layout.INITIAL_DUMP),
        final=WAVES_RUN.file(layout.FINAL_DUMP),
        contacts=WAVES_RUN.file(layout.CONTACTS_TXT),
        wall_force=WAVES_RUN.file(layout.WALL_FORCE_TXT),
    log:
        script=WAVES_RUN.log("run_waves"),
        lammps=WAVES_RUN.file(layout.LAMMPS_LOG),
    benchmark:
        WAVES_RUN.benchmark("run_waves")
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
        deck=WAVES_RUN.deck,
        params=WAVES_RUN.file(layout.PARAMS_JSON),
        run_json=WAVES_RUN.file(layout.RUN_JSON),
        signal=WAVES_RUN.file(layout.SIGNAL_DUMP),
        initial=WAVES_RUN.file(layout.INITIAL_DUMP),
        final=WAVES_RUN.file(layout.FINAL_DUMP),
        wall_force=WAVES_RUN.file(layout.WALL_FORCE_TXT),
        packing_h5=PACKING_H5_OF_RUN,
    output:
        result=WAVES_RUN.file(layout.RESULT_H5),
    log:
        script=WAVES_RUN.log("extract_waves"),
    benchmark:
        WAVES_RUN.benchmark("extract_waves")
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
            packing_h5=LINEAR_BATCHES.path_of(layout.PACKING_RUN.file(layout.PACKING_H5), name=PACKING_SWEEP),
        output:
            results=waves_system.linear_batch_outputs(config, "waves_packing"),
        params:
            batch=LINEAR_BATCHES.params,
        log:
            script=layout.rule_log("solve_waves_linear", "waves_packing"),
        benchmark:
            layout.rule_benchmark("solve_waves_linear", "waves_packing")
        group:
            "waves_run"
        conda:
            "../envs/grainsound.yaml"
        script:
            "../../scripts/solve_waves_linear.py"


rule waves_figures:
    input:
        summary=layout.SUMMARY,
        by_pressure=layout.WAVES_BY_PRESSURE,
        field_results=waves_system.figure_runs(config),
    output:
        dispersion=report(layout.figure("waves_dispersion"), caption="../report/waves_dispersion.rst",
                          category="Waves"),
        dispersion_pdf=layout.figure("waves_dispersion", "pdf"),
        displacement=report(layout.figure("waves_displacement"), caption="../report/waves_displacement.rst",
                            category="Waves"),
        displacement_pdf=layout.figure("waves_displacement", "pdf"),
        amplitude=report(layout.figure("waves_amplitude"), caption="../report/waves_amplitude.rst",
                         category="Waves"),
        amplitude_pdf=layout.figure("waves_amplitude", "pdf"),
        grain_motion=report(layout.figure("waves_grain_motion"), caption="../report/waves_grain_motion.rst",
                            category="Waves"),
        grain_motion_pdf=layout.figure("waves_grain_motion", "pdf"),
    params:
        name=NAME,
    log:
        script=layout.rule_log("waves_figures"),
    benchmark:
        layout.rule_benchmark("waves_figures")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/waves_figures.py"
