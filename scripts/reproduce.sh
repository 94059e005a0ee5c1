#!/bin/bash
# The whole reproduction of Vijayakumar & Alam (2007): every figure sweep and sensitivity sweep
# (gpf sweep skips finished points and resumes killed ones, so this can be rerun after an
# interruption), the figures (gpf figures) and docs/reproduction.md with its claim table.
#
#   scripts/reproduce.sh [RUNS]     RUNS: where the sweep folders go (default renders/)
#
# Needs build/gpf (README's first command builds it). Wall time on this machine: see the table at
# the end of docs/reproduction.md (about 1.5 hours with both cores).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-renders}
gpf=build/gpf
[[ -x $gpf ]] || { echo "reproduce.sh: $gpf is missing; build first (README.md)" >&2; exit 1; }

sweeps=(fig1-smooth fig2-3-dissipation fig4-rough fig4-roughness)
for variant in tc ew bins 4n seed; do
  for kind in dense dilute; do
    if [[ -f scenes/sensitivity-$variant-$kind.toml ]]; then sweeps+=("sensitivity-$variant-$kind"); fi
  done
done

for sweep in "${sweeps[@]}"; do
  echo "== $sweep"
  "$gpf" sweep "scenes/$sweep.toml" --out "$runs/$sweep"
done

rm -rf docs/reproduction.partial
mkdir -p docs/reproduction.partial
for sweep in fig1-smooth fig2-3-dissipation fig4-rough fig4-roughness; do
  "$gpf" figures "$runs/$sweep" --out "docs/reproduction.partial/$sweep" --size 1200x900 --quiet
done
rm -rf docs/reproduction
mv docs/reproduction.partial docs/reproduction

/usr/bin/python3 scripts/reproduction-report.py --runs "$runs" --figures docs/reproduction \
  --out docs/reproduction.md --commit "$(git rev-parse --short HEAD)"
echo "wrote docs/reproduction.md and docs/reproduction/"
