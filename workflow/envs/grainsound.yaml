# The software of every rule, for `snakemake --use-conda` (or --sdm conda). Without it, the rules
# run in the environment snakemake itself runs in: the project's .venv (README, requirements.txt).
# Exact versions, transitive ones included, are pinned in requirements.txt; conda provides only the
# interpreter and pip installs the same pins and the package itself (paths relative to this file).
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../requirements.txt
      - --no-deps ../..
