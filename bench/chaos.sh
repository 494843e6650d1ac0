#!/usr/bin/env bash
# Chaos benchmark (not a test): the chaos soak of tests/chaos_test.sh with
# 100 kills (and iterations to match), for each seed given; prints the
# summary line of each run. --standby: with a standby learner, the learner
# kills hitting the active one (the failover soak; 4 in 9 kills).
#
#   bench/chaos.sh [--kills 100] [--iterations 5000] [--seeds "1"] [--standby]
set -euo pipefail
cd "$(dirname "$0")/.."
kills=100 iterations=5000 seeds="1" standby=0
while (($#)); do
  case $1 in
    --kills) kills=$2; shift 2 ;;
    --iterations) iterations=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --standby) standby=1; shift ;;
    *) echo "chaos.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
for s in $seeds; do
  KILLS=$kills ITERATIONS=$iterations SEED=$s STANDBY=$standby GAMATR_BIN=${GAMATR_BIN:-build/bin} \
    bash tests/chaos_test.sh
done
