# Workstation / laptop: snakemake --profile workflow/profiles/local
cores: 2
keep-going: true
printshellcmds: true
rerun-incomplete: true
latency-wait: 5
show-failed-logs: true   # print a failed job's script log (its error and the LAMMPS log path)
