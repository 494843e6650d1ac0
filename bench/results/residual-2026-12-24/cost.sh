#!/bin/bash
# Alternates ga-matr with and without the greedy-search base, 40 iterations,
# and prints each run's summed collect_s and update_s.
# Usage: cost.sh BIN_DIR OUT_DIR (BIN_DIR holds gamatr-train; the CSVs go to
# OUT_DIR). The table in docs/benchmarks.md ran a build of df3bc7f.
set -euo pipefail
if [[ $# -ne 2 ]]; then
  echo "usage: $0 BIN_DIR OUT_DIR" >&2
  exit 2
fi
bin=$(cd "$1" && pwd)
[[ -x $bin/gamatr-train ]] || { echo "$0: no gamatr-train in $bin" >&2; exit 2; }
mkdir -p "$2"
cd "$2"
for sc in paper-2x8 paper-4x16; do
for rep in 1 2 3; do
  for v in none greedy-search greedy-search:own; do
    set=(); [[ $v != none ]] && set=(--set train.residual=$v --set train.init_vel_std=0.1)
    f=$sc-${v//:/_}-$rep.csv
    taskset -c 1 env -u OPENBLAS_CORETYPE "$bin/gamatr-train" --scenario $sc --algo ga-matr --iterations 40 "${set[@]}" --csv $f > /dev/null 2>&1
    awk -F, -v n="$sc $v rep $rep" 'NR==1{for(i=1;i<=NF;i++){if($i=="collect_s")c=i;if($i=="update_s")u=i}} NR>1{cs+=$c;us+=$u} END{printf "%s collect_s %.2f update_s %.2f\n",n,cs,us}' $f
  done
done
done
