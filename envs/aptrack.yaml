# The environment every rule names, for `snakemake --sdm conda` (e.g. on a cluster). It installs
# the same pinned requirements as the Makefile's .venv, so the two never drift.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../environment.txt
      - -e ..
