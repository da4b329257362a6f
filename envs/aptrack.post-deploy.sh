#!/usr/bin/env bash
# Snakemake runs this after creating envs/aptrack.yaml's environment (--sdm conda): the data-only
# packages of environment-data.txt, without their dependencies, which a conda file cannot say.
set -euo pipefail
pip install --no-deps -r "$(dirname "$0")/../environment-data.txt"
