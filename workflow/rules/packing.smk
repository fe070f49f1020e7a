# system: packing — jammed 2D/3D packings at target pressures (grainsound/packing/plan.py): build each
# packing, one force-network figure per packing and the sweep figure (its summary packings.csv is
# rule aggregate's, workflow/rules/aggregate.smk).
from grainsound import packing as packing_system

# every validated value of each packing the sweep builds (a packing sweep's own, or those a system
# that consumes packings asks for): its identity
PACKINGS = SpecTable(runs_to_build(packing_system.SYSTEM, config), "packing_id")
# how each build executes (threads/tasks from resources.mpi_ranks or its grain count)
PACKING_JOBS = LammpsJobs(config["resources"], PACKINGS)
PACKING_RUN = layout.PACKING_RUN


wildcard_constraints:
    packing_id=PACKINGS.constraint,


rule build_packing:
    input:
        deck=str(TEMPLATES / "packing.lmp"),
        check_deck=str(TEMPLATES / "packing_check.lmp"),
        # packing.decompress_from: the same seed's packing at the higher pressure it starts from
        start=PACKINGS.optional_path_of(PACKING_RUN.file(layout.PACKING_H5), "start_id"),
    output:
        h5=PACKING_RUN.file(layout.PACKING_H5),
        data=PACKING_RUN.file(layout.PACKING_DATA),
    params:
        packing=PACKINGS.params,
    log:
        script=PACKING_RUN.log("build_packing"),
        lammps=PACKING_RUN.file(layout.LAMMPS_LOG),
    benchmark:
        PACKING_RUN.benchmark("build_packing")
    # the LAMMPS driver on `threads` MPI ranks (srun under SLURM, mpiexec locally), as run_chain
    threads: PACKING_JOBS.threads
    resources:
        mpi_ranks=PACKING_JOBS.threads,
        tasks=PACKING_JOBS.tasks,
        cpus_per_task=PACKING_JOBS.cpus_per_task,
        mpi=PACKING_JOBS.mpi,
        runtime=PACKING_JOBS.runtime,
        mem_mb=PACKING_JOBS.mem_mb,
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/build_packing.py"


rule packing_figure:
    input:
        h5=PACKING_RUN.file(layout.PACKING_H5),
    output:
        png=report(layout.figure(layout.PACKING_FIGURE), caption="../report/packing.rst", category="Packings",
                   subcategory="{packing_id}"),
        pdf=layout.figure(layout.PACKING_FIGURE, "pdf"),
    log:
        script=PACKING_RUN.log("packing_figure"),
    benchmark:
        PACKING_RUN.benchmark("packing_figure")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/packing_figure.py"


rule packing_sweep_figure:
    input:
        table=layout.PACKINGS_TABLE,
    output:
        png=report(layout.figure(layout.PACKING_SWEEP_FIGURE), caption="../report/packings_sweep.rst",
                   category="Packings"),
        pdf=layout.figure(layout.PACKING_SWEEP_FIGURE, "pdf"),
    params:
        name=NAME,
    log:
        script=layout.rule_log("packing_sweep_figure"),
    benchmark:
        layout.rule_benchmark("packing_sweep_figure")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/packing_sweep_figure.py"
