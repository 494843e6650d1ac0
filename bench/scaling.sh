#!/usr/bin/env bash
# Worker scaling of the distributed rollout (fixed policy, no learning:
# gamatr-learner --no-update): W in {1, 2, 4} workers of M sims, K envs per
# sim, on paper-2x8 and paper-4x16, REPS repetitions (default 3, W
# alternating in rising then falling order), medians. For each row:
#   - env-steps/s over iterations 2.. (the learner's CSV);
#   - efficiency: throughput / (W x the W = 1 throughput);
#   - CPU: the learner's and the sims' CPU seconds (user + system, from
#     /proc at the end of the run) over the run's wall seconds, i.e. the
#     cores each part kept busy.
# From the CPU of the W = 1 row it extrapolates what a machine with C
# cores would give if the rollout stays CPU bound and the learner's share
# per worker stays as measured: W_max = C / (cores per worker) workers, at
# W_max x the W = 1 throughput if they scale linearly, and that times the
# W = 2 efficiency as a floor (on 2 cores that efficiency includes the
# cores saturating). That is an extrapolation, printed as one.
#   bench/scaling.sh [--reps 3] [--envs 16] [--iterations 40] [--cores 16]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
reps=3 K=16 iters=40 cores=16
while (($#)); do
  case $1 in
    --reps) reps=$2; shift 2 ;;
    --envs) K=$2; shift 2 ;;
    --iterations) iters=$2; shift 2 ;;
    --cores) cores=$2; shift 2 ;;
    *) echo "scaling.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
((iters >= 3)) || { echo "scaling.sh: --iterations: must be >= 3" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'pkill -P $$ 2>/dev/null; rm -rf "$tmp"' EXIT
source bench/lib.sh  # median
hz=$(getconf CLK_TCK)
cpu_s() { awk -v hz="$hz" '{ printf "%.3f", ($14 + $15) / hz }' "/proc/$1/stat" 2>/dev/null || echo 0; }
declare -A eps lcpu scpu

run() {  # run SCENARIO M W REP -> sets eps, lcpu, scpu entries
  local sc=$1 M=$2 W=$3 r=$4 sims=() i t0 t1 lp key="$1,$3"
  export GAMATR_DOMAIN=$(( 60 + W * 7 + r * 3 + M )) GAMATR_PREFIX="scale$$_${M}_${W}_$r" GAMATR_DDS_CONFIG=loopback
  t0=$(date +%s.%N)
  for ((i = 0; i < W * M; i++)); do "$bin/gamatr-sim" --envs "$K" > "$tmp/s-$M-$W-$r-$i.log" 2>&1 & sims+=($!); done
  ( "$bin/gamatr-learner" --scenario "$sc" --iterations "$iters" --no-update --min-workers "$W" \
      --set train.rollout_steps=100 --csv "$tmp/l-$M-$W-$r.csv" > "$tmp/l-$M-$W-$r.log" 2>&1; times > "$tmp/times-$M-$W-$r" ) &
  lp=$!
  wait $lp
  t1=$(date +%s.%N)
  local sc_cpu=0
  for p in "${sims[@]}"; do sc_cpu=$(awk -v a="$sc_cpu" -v b="$(cpu_s "$p")" 'BEGIN { print a + b }'); done
  kill "${sims[@]}" 2>/dev/null; wait "${sims[@]}" 2>/dev/null
  # The subshell's `times`: line 2 is its children's (the learner's) user and system time.
  local l_cpu
  l_cpu=$(sed -n 2p "$tmp/times-$M-$W-$r" | awk '{ n = 0; for (i = 1; i <= 2; ++i) { split($i, a, "m"); sub("s", "", a[2]); n += a[1] * 60 + a[2] } print n }')
  local wall
  wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')
  eps[$key]+="$(awk -F, 'NR > 2 { s += $8; t += $7 } END { if (t > 0) printf "%.0f", s / t }' "$tmp/l-$M-$W-$r.csv") "
  lcpu[$key]+="$(awk -v c="$l_cpu" -v w="$wall" 'BEGIN { printf "%.2f", c / w }') "
  scpu[$key]+="$(awk -v c="$sc_cpu" -v w="$wall" 'BEGIN { printf "%.2f", c / w }') "
}

for ((r = 1; r <= reps; r++)); do
  for spec in "paper-2x8 2" "paper-4x16 4"; do
    read -r sc M <<< "$spec"
    order=(1 2 4); ((r % 2)) || order=(4 2 1)
    for W in "${order[@]}"; do run "$sc" "$M" "$W" "$r"; done
    echo "rep $r $sc: $(for W in 1 2 4; do printf 'W=%s %s| ' "$W" "${eps[$sc,$W]}"; done)" >&2
  done
done

echo "Worker scaling, K = $K envs per sim, $iters iterations (fixed policy), $(nproc) cores, $(date -u +%F), medians of $reps:"
echo
echo "| scenario | W | sims | env-steps/s | / (W x W=1) | learner cores | sims cores | env-steps/s of the repetitions |"
echo "|---|---|---|---|---|---|---|---|"
for spec in "paper-2x8 2" "paper-4x16 4"; do
  read -r sc M <<< "$spec"
  base=$(tr ' ' '\n' <<< "${eps[$sc,1]}" | grep . | median)
  for W in 1 2 4; do
    e=$(tr ' ' '\n' <<< "${eps[$sc,$W]}" | grep . | median)
    lc=$(tr ' ' '\n' <<< "${lcpu[$sc,$W]}" | grep . | median)
    sc_c=$(tr ' ' '\n' <<< "${scpu[$sc,$W]}" | grep . | median)
    eff=$(awk -v e="$e" -v b="$base" -v W="$W" 'BEGIN { if (b > 0) printf "%.2f", e / (W * b) }')
    echo "| $sc | $W | $((W * M)) | $e | $eff | $lc | $sc_c | ${eps[$sc,$W]}|"
  done
done
echo
for spec in "paper-2x8 2" "paper-4x16 4"; do
  read -r sc M <<< "$spec"
  base=$(tr ' ' '\n' <<< "${eps[$sc,1]}" | grep . | median)
  e2=$(tr ' ' '\n' <<< "${eps[$sc,2]}" | grep . | median)
  lc=$(tr ' ' '\n' <<< "${lcpu[$sc,1]}" | grep . | median)
  sc_c=$(tr ' ' '\n' <<< "${scpu[$sc,1]}" | grep . | median)
  awk -v b="$base" -v e2="$e2" -v lc="$lc" -v s="$sc_c" -v C="$cores" -v sc="$sc" 'BEGIN {
    per = lc + s; if (per <= 0 || b <= 0) exit
    wmax = C / per; eff = e2 / (2 * b)
    printf "- %s, extrapolated to %d cores: one worker keeps %.2f cores busy (learner %.2f, sims %.2f), so about %.1f workers fit: about %.0f env-steps/s if they scale linearly, %.0f at the W = 2 efficiency measured here (%.2f, which already includes these 2 cores saturating).\n", sc, C, per, lc, s, wmax, wmax * b, wmax * b * eff, eff }'
done
