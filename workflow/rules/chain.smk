# system: chain — the 1D chain (grainsound/chain/plan.py): render a deck per run, run LAMMPS, extract
# α̂ and k̂, aggregate summary.csv, draw the sweep's figures.
from grainsound import chain as chain_system

# every validated value of each run: its identity (execution settings are not in it)
CHAIN_RUNS = SpecTable(chain_system.expand(config), "run_id")
# how each run executes (threads/tasks from resources.mpi_ranks or its grain count)
CHAIN_JOBS = LammpsJobs(config["resources"], CHAIN_RUNS)


wildcard_constraints:
    run_id=CHAIN_RUNS.constraint,


rule render_chain_deck:
    input:
        template=str(TEMPLATES / "chain.lmp"),
    output:
        deck=layout.DECK,
        params=layout.PARAMS,
    params:
        run=CHAIN_RUNS.params,
    log:
        layout.LOGS.replace("{rule}", "render"),
    benchmark:
        layout.BENCHMARKS.replace("{rule}", "render")
    # one run's jobs are one cluster job; the slurm profile's group-components batches runs
    group:
        "chain_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/render_deck.py"


rule run_chain:
    input:
        deck=layout.DECK,
        params=layout.PARAMS,
    output:
        run_json=layout.RUN_JSON,
        signal=layout.SIGNAL_DUMP,
        initial=layout.INITIAL_DUMP,
        drive=layout.DRIVE_TXT,
        final=layout.FINAL_DUMP,
        energy=layout.ENERGY_TXT,
        health=layout.HEALTH_TXT,
    log:
        script=layout.LOGS.replace("{rule}", "run"),
        lammps=layout.LAMMPS_LOG,
    benchmark:
        layout.BENCHMARKS.replace("{rule}", "run")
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
        "../../scripts/run_lammps.py"


rule extract_chain:
    input:
        deck=layout.DECK,
        params=layout.PARAMS,
        run_json=layout.RUN_JSON,
        signal=layout.SIGNAL_DUMP,
        initial=layout.INITIAL_DUMP,
        final=layout.FINAL_DUMP,
        energy=layout.ENERGY_TXT,
        health=layout.HEALTH_TXT,
    output:
        result=layout.RESULT,
    log:
        layout.LOGS.replace("{rule}", "extract"),
    benchmark:
        layout.BENCHMARKS.replace("{rule}", "extract")
    group:
        "chain_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/extract_run.py"


# engine: linear — the same runs from the frequency-domain solve (no deck, no LAMMPS)
rule solve_chain_linear:
    output:
        result=layout.LINEAR_RESULT,
    params:
        run=CHAIN_RUNS.params,
    log:
        layout.LOGS.replace("{rule}", "solve_linear"),
    benchmark:
        layout.BENCHMARKS.replace("{rule}", "solve_linear")
    group:
        "chain_run"
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/solve_chain_linear.py"


rule aggregate_sweep:
    input:
        results=chain_system.result_files(config),
    output:
        summary=layout.SUMMARY,
        timings=layout.TIMINGS,
    log:
        layout.rule_log("aggregate"),
    benchmark:
        layout.rule_benchmark("aggregate")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/aggregate.py"


rule sweep_figures:
    input:
        summary=layout.SUMMARY,
        results=chain_system.result_files(config),
    output:
        dispersion=report(layout.figure("dispersion"), caption="../report/dispersion.rst", category="Sweep"),
        snapshot=report(layout.figure("snapshot"), caption="../report/snapshot.rst", category="Sweep"),
        profile=report(layout.figure("profile"), caption="../report/profile.rst", category="Sweep"),
        pdf=[layout.figure(fig, "pdf") for fig in layout.FIGURE_NAMES],
    params:
        name=NAME,
    log:
        layout.rule_log("figures"),
    benchmark:
        layout.rule_benchmark("figures")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/plot_sweep.py"
