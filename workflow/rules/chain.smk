# system: chain — the 1D chain (grainsound/chain/plan.py): render a deck per run, run LAMMPS, extract
# α̂ and k̂, draw the sweep's figures (its summary.csv is rule aggregate's, workflow/rules/aggregate.smk).
from grainsound import chain as chain_system

# every validated value of each run: its identity (execution settings are not in it)
CHAIN_RUNS = SpecTable(chain_system.expand(config), "run_id")
# how each run executes (threads/tasks from resources.mpi_ranks or its grain count)
CHAIN_JOBS = LammpsJobs(config["resources"], CHAIN_RUNS)
CHAIN_RUN = layout.CHAIN_RUN


wildcard_constraints:
    run_id=CHAIN_RUNS.constraint,


rule render_chain_deck:
    input:
        template=str(TEMPLATES / "chain.lmp"),
    output:
        deck=CHAIN_RUN.deck,
        params=CHAIN_RUN.file(layout.PARAMS_JSON),
    params:
        run=CHAIN_RUNS.params,
    log:
        script=CHAIN_RUN.log("render_chain_deck"),
    benchmark:
        CHAIN_RUN.benchmark("render_chain_deck")
    # one run's jobs are one cluster job; the slurm profile's group-components batches runs
    group:
        "chain_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/render_chain_deck.py"


rule run_chain:
    input:
        deck=CHAIN_RUN.deck,
        params=CHAIN_RUN.file(layout.PARAMS_JSON),
    output:
        run_json=CHAIN_RUN.file(layout.RUN_JSON),
        initial=CHAIN_RUN.file(layout.INITIAL_DUMP),
        signal=CHAIN_RUN.file(layout.SIGNAL_DUMP),
        drive=CHAIN_RUN.file(layout.DRIVE_TXT),
        final=CHAIN_RUN.file(layout.FINAL_DUMP),
        energy=CHAIN_RUN.file(layout.ENERGY_TXT),
        health=CHAIN_RUN.file(layout.HEALTH_TXT),
    log:
        script=CHAIN_RUN.log("run_chain"),
        lammps=CHAIN_RUN.file(layout.LAMMPS_LOG),
    benchmark:
        CHAIN_RUN.benchmark("run_chain")
    threads: CHAIN_JOBS.threads
    # mpi_ranks for the local scheduler and the logs; tasks/cpus_per_task/mpi for the slurm executor:
    # one SLURM task per rank, one core per task (not threads × ranks); a serial run leaves them unset.
    resources:
        mpi_ranks=CHAIN_JOBS.threads,
        tasks=CHAIN_JOBS.tasks,
        cpus_per_task=CHAIN_JOBS.cpus_per_task,
        mpi=CHAIN_JOBS.mpi,
        runtime=CHAIN_JOBS.runtime,
        mem_mb=CHAIN_JOBS.mem_mb,
    group:
        "chain_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/run_chain.py"


rule extract_chain:
    input:
        deck=CHAIN_RUN.deck,
        params=CHAIN_RUN.file(layout.PARAMS_JSON),
        run_json=CHAIN_RUN.file(layout.RUN_JSON),
        initial=CHAIN_RUN.file(layout.INITIAL_DUMP),
        signal=CHAIN_RUN.file(layout.SIGNAL_DUMP),
        final=CHAIN_RUN.file(layout.FINAL_DUMP),
        energy=CHAIN_RUN.file(layout.ENERGY_TXT),
        health=CHAIN_RUN.file(layout.HEALTH_TXT),
    output:
        result=CHAIN_RUN.file(layout.RESULT_H5),
    log:
        script=CHAIN_RUN.log("extract_chain"),
    benchmark:
        CHAIN_RUN.benchmark("extract_chain")
    group:
        "chain_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/extract_chain.py"


# engine: linear — the same runs from the frequency-domain solve (no deck, no LAMMPS)
rule solve_chain_linear:
    output:
        result=CHAIN_RUN.file(layout.LINEAR_H5),
    params:
        run=CHAIN_RUNS.params,
    log:
        script=CHAIN_RUN.log("solve_chain_linear"),
    benchmark:
        CHAIN_RUN.benchmark("solve_chain_linear")
    group:
        "chain_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/solve_chain_linear.py"


rule chain_figures:
    input:
        summary=layout.SUMMARY,
        results=chain_system.result_files(config),
    output:
        dispersion=report(layout.figure("dispersion"), caption="../report/dispersion.rst", category="Sweep"),
        dispersion_pdf=layout.figure("dispersion", "pdf"),
        snapshot=report(layout.figure("snapshot"), caption="../report/snapshot.rst", category="Sweep"),
        snapshot_pdf=layout.figure("snapshot", "pdf"),
        profile=report(layout.figure("profile"), caption="../report/profile.rst", category="Sweep"),
        profile_pdf=layout.figure("profile", "pdf"),
    params:
        name=NAME,
    log:
        script=layout.rule_log("chain_figures"),
    benchmark:
        layout.rule_benchmark("chain_figures")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/chain_figures.py"
