#!/bin/bash
# evalgrid.sh GRID SCENARIO ALGO SEED: `gamatr-train --evaluate` of one run's
# checkpoint with the grid's --set options (8 evaluation episodes of seed
# 1000003, sampled and deterministic); prints the two lines' per-UAV means on
# one line. GAMATR_BIN: the directory of gamatr-train (default build/bin).
set -euo pipefail
if [[ $# -ne 4 ]]; then
  echo "usage: $0 GRID SCENARIO ALGO SEED" >&2
  exit 2
fi
g=$1 sc=$2 a=$3 s=$4
sets=()
while read -r l; do sets+=(--set "${l#set=}"); done < <(grep '^set=' "$g/grid.txt")
env -u OPENBLAS_CORETYPE "${GAMATR_BIN:-build/bin}/gamatr-train" --scenario "$sc" --algo "$a" \
  --seed "$s" --envs 40 "${sets[@]}" --resume "$g/runs/$sc/$a/s$s/ckpt.pt" --evaluate 2>&1 |
  grep -E '^eval_(sampled|deterministic):' | tr '\n' ' '
echo
