# The workflow profile: Snakemake (>= 8) applies profiles/default/ next to the Snakefile to every
# invocation by itself, so the bare command of the README
#   snakemake --cores 2 --configfile config/<sweep>.yaml
# resumes an interrupted sweep as `--profile workflow/profiles/local` does (which builds on this one
# and adds the machine's cores and latency-wait).  Only what every way of running the workflow must
# agree on belongs here: a workflow profile overrides the same key of any --profile (the command line
# overrides both; `--workflow-profile none` ignores this file).
rerun-incomplete: true    # outputs of an interrupted job (SIGKILL, power cut) are rebuilt, not trusted
keep-going: true          # one failed run does not stop the others
printshellcmds: true
show-failed-logs: true    # print a failed job's script log (its error and the LAMMPS log path)
