#!/bin/bash
# The reproduction of Vijayakumar & Alam (2007): every sweep the claims of
# docs/reproduction/claims.json need, each point as independent replicas (gpf sweep skips
# finished runs and resumes killed ones, so this can be rerun after an interruption); the figures
# (gpf figures); the compact results files docs/reproduction/results/ and docs/reproduction.md.
#
#   scripts/reproduce.sh [RUNS] [-j K]     RUNS: where the sweep folders go (default renders/)
#
# Needs build/gpf built from a clean checkout (README's first command builds it): the results
# name the commit of the binary that made them, and the report refuses a "-dirty" build.
# Wall time: the table "Wall time" in docs/reproduction.md.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=renders
jobs=2
while [[ $# -gt 0 ]]; do
  case "$1" in
    -j) jobs=$2; shift 2 ;;
    *) runs=$1; shift ;;
  esac
done
gpf=build/gpf
[[ -x $gpf ]] || { echo "reproduce.sh: $gpf is missing; build first (README.md)" >&2; exit 1; }

sweeps=(fig1-smooth fig2-3-dissipation fig4-rough fig4-roughness fig2-alpha-density fig4-rough-tails
  fields-fine-bins)
for sweep in "${sweeps[@]}"; do
  echo "== $sweep"
  "$gpf" sweep "scenes/$sweep.toml" --out "$runs/$sweep" -j "$jobs"
done

figures=docs/reproduction/figures
rm -rf "$figures.partial"
mkdir -p "$figures.partial"
for sweep in "${sweeps[@]}"; do
  "$gpf" figures "$runs/$sweep" --out "$figures.partial/$sweep" --size 960x720 --quiet
done
rm -rf "$figures"
mv "$figures.partial" "$figures"

/usr/bin/python3 scripts/reproduction-results.py --runs "$runs" --out docs/reproduction/results \
  "${sweeps[@]}"
/usr/bin/python3 scripts/reproduction-report.py
