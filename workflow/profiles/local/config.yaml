# Workstation / laptop (the default): snakemake --profile workflow/profiles/local --configfile <config>
# Jobs run as local processes; a chain run on N MPI ranks (config `resources.mpi_ranks`) reserves N
# of the cores below and starts the mpich wheel's `mpiexec -n N`.
cores: 2                  # cores Snakemake may use at once; set to the machine's (or fewer)
keep-going: true          # one failed run does not stop the others
printshellcmds: true
rerun-incomplete: true    # outputs of an interrupted job are rebuilt, not trusted
latency-wait: 5           # seconds to wait for a job's outputs to appear
show-failed-logs: true    # print a failed job's script log (its error and the LAMMPS log path)
