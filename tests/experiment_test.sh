#!/usr/bin/env bash
# gamatr-experiment: a grid killed mid-run resumes (no finished run is
# repeated, the killed one continues from its checkpoint), the report's mean
# and 95 % CI against a hand computation, its normalised IQM, probability of
# improvement and performance profile, the evaluation tables (--evaluate)
# against a hand computation, and bad input (exit 2). KEEP=1
# keeps the work directory.
set -u
BIN="${GAMATR_BIN:?}"
X="$BIN/gamatr-experiment"
work=$(mktemp -d /tmp/gamatr-exp-XXXX)
pgid=""
cleanup() { [[ -n $pgid ]] && kill -9 -- "-$pgid" 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
[[ -n ${KEEP:-} ]] && trap - EXIT
fails=0
pass=0
check() {  # check NAME CONDITION...
  local name=$1; shift
  if "$@"; then pass=$((pass + 1)); else echo "FAIL: $name"; fails=$((fails + 1)); fi
}
grid=(--scenarios paper-2x8 --algos hatrpo,ippo --seeds 1-2 --episodes 300 --envs 2 --jobs 1
      --set T_max=20 --set train.rollout_steps=20 --set train.actor_hidden=16 --set train.critic_hidden=16 --set train.embed=8)
out="$work/grid"
runs="$out/runs/paper-2x8"
rows() { [[ -f $1 ]] && echo $(( $(wc -l < "$1") - 1 )) || echo 0; }

# 1. Start the grid in its own process group; SIGKILL the whole group once
#    the first run is done and the second is part-way.
setsid "$X" run "${grid[@]}" --out "$out" > "$work/run1.log" 2>&1 &
pgid=$!
deadline=$((SECONDS + 120))
until [[ -f $runs/hatrpo/s1/done ]] && (( $(rows "$runs/hatrpo/s2/train.csv") >= 5 )); do
  ((SECONDS < deadline)) || { echo "FAIL: grid made no progress"; cat "$work/run1.log"; exit 1; }
  sleep 0.1
done
kill -9 -- "-$pgid"; wait "$pgid" 2>/dev/null; pgid=""
check "killed run part-way" test "$(rows "$runs/hatrpo/s2/train.csv")" -lt 150
check "killed run has a checkpoint" test -s "$runs/hatrpo/s2/ckpt.pt"
check "killed run not done" test ! -f "$runs/hatrpo/s2/done"
done_log=$(md5sum < "$runs/hatrpo/s1/train.log")
done_csv=$(md5sum < "$runs/hatrpo/s1/train.csv")
ck_iter=$(rows "$runs/hatrpo/s2/train.csv")
head_before=$(head -n 4 "$runs/hatrpo/s2/train.csv" | cut -d, -f1,8-9 | md5sum)

# 2. Rerun the same grid: it finishes.
"$X" run "${grid[@]}" --out "$out" > "$work/run2.log" 2>&1
check "rerun exit 0" test $? -eq 0
check "rerun skipped the finished runs" grep -q '(2 finished before)' "$work/run2.log"
check "finished run not repeated (log)" test "$(md5sum < "$runs/hatrpo/s1/train.log")" = "$done_log"
check "finished run not repeated (csv)" test "$(md5sum < "$runs/hatrpo/s1/train.csv")" = "$done_csv"
check "killed run resumed (second banner)" test "$(grep -c '^gamatr-train:' "$runs/hatrpo/s2/train.log")" -eq 2
check "killed run kept its first rows" test "$(head -n 4 "$runs/hatrpo/s2/train.csv" | cut -d, -f1,8-9 | md5sum)" = "$head_before"
for r in hatrpo/s1 hatrpo/s2 ippo/s1 ippo/s2; do
  # 300 episodes x 20 steps / (2 envs x 20 steps) = 150 iterations, each once.
  check "$r iterations 1..150 once each" bash -c "tail -n +2 '$runs/$r/train.csv' | cut -d, -f1 | tr '\n' ' ' | grep -qx \"\$(seq -s ' ' 1 150) \""
  check "$r done" test -f "$runs/$r/done"
done
check "progress line" grep -qE '^grid: [0-9]+/4 runs done, [0-9] running, [0-9.]+% of iterations, elapsed [0-9:]+, ETA ' "$work/run2.log"
"$X" run "${grid[@]}" --out "$out" > "$work/run3.log" 2>&1
check "third run does nothing" grep -q '4 runs (4 finished before), 0 jobs' "$work/run3.log"
"$X" report "$out" > "$work/report.log" 2>&1
check "report exit" test $? -eq 0
check "report table" test -s "$out/report/table-paper-2x8.md"
check "report rows" grep -qE '^\| hatrpo \| 2 \|' "$out/report/table-paper-2x8.md"
check "report policy rows" grep -qE '^\| greedy \| 2 \|' "$out/report/table-paper-2x8.md"
check "report curves png" bash -c "head -c 8 '$out/report/curves-paper-2x8.png' | grep -q PNG"
check "report box png" bash -c "head -c 8 '$out/report/box-paper-2x8.png' | grep -q PNG"
# The same grid through the monitor's report (the figures' shared gnuplot
# runner): imported into a database, then its table and figures.
"$BIN/gamatr-monitor" import --grid "$out" --db "$work/m.db" > "$work/import.log" 2>&1
check "monitor import exit" test $? -eq 0
"$BIN/gamatr-monitor" report --db "$work/m.db" --out "$work/mrep" > "$work/mrep.log" 2>&1
check "monitor report exit" test $? -eq 0
check "monitor report table" grep -q hatrpo "$work/mrep/table.md"
check "monitor report curves png" bash -c "head -c 8 '$work/mrep/curves.png' | grep -q PNG"
check "monitor import traces" grep -qE ', 4 traces, [1-9][0-9]* episode rewards from' "$work/import.log"
check "monitor report box png" bash -c "head -c 8 '$work/mrep/boxplot.png' | grep -q PNG"
check "monitor report trajectory png" bash -c "head -c 8 '$work/mrep/trajectory.png' | grep -q PNG"
check "monitor report leaves no script" test ! -e "$work/mrep/.plot.gp"
# The normalised scores: with 2 seeds the IQM is the mean, so hatrpo's UAV 1
# IQM is its table mean over greedy-search's; its interval holds it.
check "report robust table" grep -qE '^\| hatrpo \| 2 \| [0-9.]+ \[[0-9.]+, [0-9.]+\]' "$out/report/robust-paper-2x8.md"
col() { awk -F, -v m="$2" -v c="$3" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == c) k = i } $1 == m { print $k }' "$1"; }
t="$out/report/table-paper-2x8.csv" r="$out/report/robust-paper-2x8.csv"
want=$(awk -v a="$(col "$t" hatrpo reward_uav1)" -v b="$(col "$t" greedy-search reward_uav1)" 'BEGIN { print a / b }')
check "robust IQM = mean / greedy-search ($(col "$r" hatrpo iqm_uav1) vs $want)" \
  awk -v x="$(col "$r" hatrpo iqm_uav1)" -v w="$want" 'BEGIN { d = x - w; exit !(d < 1e-4 && d > -1e-4) }'
check "robust interval holds the point" awk -v p="$(col "$r" hatrpo iqm_uav1)" -v lo="$(col "$r" hatrpo lo_uav1)" -v hi="$(col "$r" hatrpo hi_uav1)" 'BEGIN { exit !(lo <= p && p <= hi) }'
check "robust greedy-search is 1" test "$(col "$r" greedy-search iqm_all)" = 1
check "report improvement table" grep -qE '^\| ippo \| 2 \| [0-9.]+ \[' "$out/report/improvement-paper-2x8.md"
check "report improvement of the first algorithm" grep -q 'P(hatrpo > Y)' "$out/report/improvement-paper-2x8.md"
check "report profile png" bash -c "head -c 8 '$out/report/profile-paper-2x8.png' | grep -q PNG"
check "report profile csv" test "$(rows "$out/report/profile-paper-2x8.csv")" -eq 151
for a in hatrpo ippo; do
  check "report trajectory png $a" bash -c "head -c 8 '$out/report/trajectory-paper-2x8-$a.png' | grep -q PNG"
  # The last 20 steps (T_max) of one episode, M + N = 10 rows a step.
  check "trace rows $a" test "$(rows "$runs/$a/s1/trace.csv")" -eq 200
done

# Exploitability: a best response per finished run and agent, then the table;
# a second report trains none again.
"$X" report "$out" --exploitability --br-episodes 20 --eval-episodes 2 > "$work/br.log" 2>&1
check "exploitability exit" test $? -eq 0
check "exploitability runs" grep -q '^exploitability: 40 responses (8 trained: own, 20 episodes each; 32 built-in deviations)' "$work/br.log"
for r in hatrpo/s1 hatrpo/s2 ippo/s1 ippo/s2; do
  for m in 1 2; do
    check "$r br-uav$m done" test -f "$runs/$r/br-uav$m/done"
    for p in random nearest greedy greedy-search; do
      check "$r dev-$p-uav$m done" grep -q "^best_response_kind: deviation $p$" "$runs/$r/dev-$p-uav$m/train.log"
    done
  done
done
# "own": the run's algorithm continues from its checkpoint, so the best
# response's first iteration follows the run's last.
last_it=$(tail -n 1 "$runs/hatrpo/s1/train.csv" | cut -d, -f1)
first_br=$(sed -n 2p "$runs/hatrpo/s1/br-uav1/train.csv" | cut -d, -f1)
check "own best response resumes the run ($last_it -> $first_br)" test "$first_br" -eq $((last_it + 1))
check "own best response is the run's algorithm" grep -q '^gamatr-train: algo=hatrpo ' "$runs/hatrpo/s1/br-uav1/train.log"
# Per UAV own, dev and max, then NashConv.
check "exploitability table" grep -qE '^\| hatrpo \| 2 \|( -?[0-9.]+ ± [0-9.]+ \|){7}$' "$out/report/exploitability-paper-2x8.md"
check "exploitability header" grep -qF '| algo | n | UAV 1 own G % | UAV 1 dev G % | UAV 1 max G % | UAV 2 own G % | UAV 2 dev G % | UAV 2 max G % | NashConv % |' "$out/report/exploitability-paper-2x8.md"
"$X" report "$out" --exploitability --br-episodes 20 --eval-episodes 2 > "$work/br2.log" 2>&1
check "exploitability second report trains none" bash -c "! grep -q '^exploitability:' '$work/br2.log'"
# Another number of evaluation episodes makes the responses again: none
# done on 2 is reported as done on 3.
"$X" report "$out" --exploitability --br-kinds deviations --eval-episodes 3 > "$work/br-e3.log" 2>&1
check "exploitability on other episodes exit" test $? -eq 0
check "exploitability on other episodes redoes the deviations" grep -q '^exploitability: 32 responses (0 trained: own, 100 episodes each; 32 built-in deviations)' "$work/br-e3.log"
check "exploitability on other episodes evaluates on 3" grep -q '^best_response: uav 2 against .* (3 episodes, seed 1000003)$' "$runs/ippo/s1/dev-greedy-uav2/train.log"
# --br-of: fresh responses to hatrpo's runs only; the table has its row
# alone, and ippo's runs get no response.
"$X" report "$out" --exploitability --br-kinds fresh --br-of hatrpo --br-episodes 20 --eval-episodes 2 > "$work/br3.log" 2>&1
check "br-of exit" test $? -eq 0
check "br-of trains hatrpo's 4" grep -q '^exploitability: 4 responses (4 trained: own, 20 episodes each; 0 built-in deviations)' "$work/br3.log"
check "br-of fresh done" test -f "$runs/hatrpo/s2/br-fresh-uav2/done"
check "br-of leaves ippo" test ! -e "$runs/ippo/s1/br-fresh-uav1"
check "br-of row" grep -qE '^\| hatrpo \| 2 \|( -?[0-9.]+ ± [0-9.]+ \|){5}$' "$out/report/exploitability-paper-2x8.md"
check "br-of no other row" bash -c "! grep -q '^| ippo |' '$out/report/exploitability-paper-2x8.md'"

# --evaluate: every built-in policy and every finished run on the same 2
# evaluation episodes. hatrpo's deterministic UAV 1 IQM (2 seeds: the mean)
# is the mean of its evaluations over greedy-search's on those episodes; a
# second report evaluates none again.
"$X" report "$out" --evaluate --evaluate-episodes 2 > "$work/ev.log" 2>&1
check "evaluate exit" test $? -eq 0
check "evaluate jobs" grep -q '^evaluation: 8 evaluations of 2 episodes (seed 1000003)' "$work/ev.log"
check "evaluate policy rollout" grep -q '^policy: greedy-search .* episodes=2  seed=1000003' "$runs/greedy-search/eval-e2/rollout.txt"
check "evaluate run" grep -qE '^eval_deterministic: -?[0-9.]+ -?[0-9.]+$' "$runs/ippo/s2/eval-e2/eval.txt"
e="$out/report/evaluation-paper-2x8.csv"
ecol() { awk -F, -v mode="$2" -v m="$3" -v c="$4" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == c) k = i } $1 == mode && $2 == m { print $k }' "$1"; }
gs1=$(awk '$1 == "uav" && $2 == "1:" { print $4 }' "$runs/greedy-search/eval-e2/rollout.txt")
want=$(cat "$runs"/hatrpo/s{1,2}/eval-e2/eval.txt | awk -v g="$gs1" '$1 == "eval_deterministic:" { s += $2 / g; ++n } END { print s / n }')
check "evaluation IQM = mean / greedy-search ($(ecol "$e" deterministic hatrpo iqm_uav1) vs $want)" \
  awk -v x="$(ecol "$e" deterministic hatrpo iqm_uav1)" -v w="$want" 'BEGIN { d = x - w; exit !(d < 1e-4 && d > -1e-4) }'
check "evaluation greedy-search is 1" test "$(ecol "$e" sampled greedy-search iqm_all)" = 1
check "evaluation rewards table" grep -qE '^\| hatrpo \| 2 \|( -?[0-9.]+ ± [0-9.]+ \|){4}$' "$out/report/evaluation-paper-2x8.md"
check "evaluation improvement" grep -qE '^deterministic,ippo,2,[0-9.]+,' "$out/report/improvement-eval-paper-2x8.csv"
check "evaluation listed" grep -q 'evaluation-paper-2x8.md, improvement-eval-paper-2x8.md' "$work/ev.log"
"$X" report "$out" --evaluate --evaluate-episodes 2 > "$work/ev2.log" 2>&1
check "evaluation second report evaluates none" bash -c "! grep -q '^evaluation:' '$work/ev2.log'"

# A rerun naming more seeds extends the grid: only the new seed's runs are
# trained, the finished ones are kept as they are.
"$X" run "${grid[@]/1-2/1-3}" --out "$out" > "$work/run4.log" 2>&1
check "extend exit 0" test $? -eq 0
check "extend says so" grep -q "^grid: extending $out" "$work/run4.log"
# 2 learner runs and 4 built-in policy rollouts of seed 3.
check "extend keeps the finished runs" grep -q '6 runs (4 finished before), 6 jobs' "$work/run4.log"
check "extend did not repeat a run" test "$(md5sum < "$runs/hatrpo/s1/train.log")" = "$done_log"
check "extend ran the new seed" test -f "$runs/ippo/s3/done"
check "extend rewrote grid.txt" grep -qx 'seeds=1,2,3' "$out/grid.txt"

# 3. The report by hand: three seeds whose last five rows give UAV 1 2, 4, 9
#    and UAV 2 1, 1, 1: mean 5 +- 4.3027 sqrt(13 / 3) = 8.956785; UAV 2
#    1 +- 0; sum 6 +- 8.956785.
fake="$work/fake"
printf 'scenarios=paper-2x8\nalgos=matr\nseeds=1,2,3\nepisodes=8\nenvs=2\nset=T_max=20\n' > "$work/grid.txt"
mkdir -p "$fake"; cp "$work/grid.txt" "$fake/grid.txt"
for s in 1 2 3; do
  d="$fake/runs/paper-2x8/matr/s$s"; mkdir -p "$d"; touch "$d/done"
  v=$(echo "2 4 9" | cut -d' ' -f$s)
  echo "iteration,env_steps,uav_steps,samples_per_s,collect_s,update_s,critic_loss,reward_uav1,reward_uav2,rate_mbps_uav1,rate_mbps_uav2,kl_uav1,kl_uav2,gus_uav1,gus_uav2" > "$d/train.csv"
  echo "1,40,80,1,1,1,1,1000,1000,1,1,0,0,5,3" >> "$d/train.csv"   # not among the last five
  for i in 2 3 4 5 6; do echo "$i,40,80,1,1,1,1,$v,1,1,1,0,0,1,7" >> "$d/train.csv"; done
done
"$X" report "$fake" --last 5 > "$work/fake.log" 2>&1
check "hand report exit" test $? -eq 0
check "hand report markdown" grep -qF '| matr | 3 | 5.0 ± 9.0 | 1.0 ± 0.0 | 6.0 ± 9.0 | 1.00 ± 0.00 | 7.00 ± 0.00 |' "$fake/report/table-paper-2x8.md"
line=$(grep '^matr,' "$fake/report/table-paper-2x8.csv")
check "hand report csv mean" test "$(echo "$line" | cut -d, -f2-3)" = "3,5"
check "hand report csv ci" awk -v x="$(echo "$line" | cut -d, -f4)" 'BEGIN { d = x - 8.956785; exit !(d < 1e-5 && d > -1e-5) }'
check "missing policy runs have n 0" grep -qE '^\| random \| 0 \|' "$fake/report/table-paper-2x8.md"
# The NE-gap table by hand: UAV 1 gains 10, 20, 30 (fractions 0.1, 0.2,
# 0.3): 20 +- 4.3027 * 10 / sqrt(3) = 24.84; UAV 2 gains 1 (0.01) each.
for s in 1 2 3; do
  for m in 1 2; do
    d="$fake/runs/paper-2x8/matr/s$s/br-uav$m"; mkdir -p "$d"; touch "$d/done"
    g=$(( m == 1 ? 10 * s : 1 ))
    printf 'best_response: uav %d against %s: 1.0 under the best response, 1.0 under the checkpoint (2 episodes, seed 1)\nbest_response_gain: %d.000\nbest_response_gain_fraction: %s\n' \
      "$m" "$d/../ckpt.pt" "$g" "$(awk -v g="$g" 'BEGIN { printf "%.4f", g / 100 }')" > "$d/train.log"
  done
done
# NashConv: per seed (0.1 s + 0.01) x 1 over the summed reward 2: 5.5, 10.5,
# 15.5 %: 10.5 +- 4.3027 * 5 / sqrt(3) = 12.42.
"$X" report "$fake" --last 5 --exploitability --br-kinds own --eval-episodes 2 > "$work/fake-br.log" 2>&1
check "hand exploitability exit" test $? -eq 0
check "hand exploitability row" grep -qF '| matr | 3 | 20.0 ± 24.8 | 20.0 ± 24.8 | 1.0 ± 0.0 | 1.0 ± 0.0 | 10.5 ± 12.4 |' "$fake/report/exploitability-paper-2x8.md"
# With deviations: UAV 2's best (greedy-search) gains 50 %, the others
# lose; UAV 1's deviations lose. NashConv per seed (0.1 s + 0.5) / 2: 30,
# 35, 40 %: 35 +- 12.42.
for s in 1 2 3; do
  for m in 1 2; do
    for p in random nearest greedy greedy-search; do
      d="$fake/runs/paper-2x8/matr/s$s/dev-$p-uav$m"; mkdir -p "$d"; touch "$d/done"
      f=-0.2; [[ $m == 2 && $p == greedy-search ]] && f=0.5
      printf 'best_response: uav %d against x: 1.0 under the best response, 1.0 under the checkpoint (2 episodes, seed 1)\nbest_response_gain: 0\nbest_response_gain_fraction: %s\n' "$m" "$f" > "$d/train.log"
    done
  done
done
"$X" report "$fake" --last 5 --exploitability --br-kinds own,deviations --eval-episodes 2 > "$work/fake-br2.log" 2>&1
check "hand exploitability with deviations" grep -qF '| matr | 3 | 20.0 ± 24.8 | -20.0 ± 0.0 | 20.0 ± 24.8 | 1.0 ± 0.0 | 50.0 ± 0.0 | 50.0 ± 0.0 | 35.0 ± 12.4 |' "$fake/report/exploitability-paper-2x8.md"

# The evaluation tables by hand: greedy-search gets 2 and 4 on the
# evaluation episodes; matr's deterministic UAV 1 gets 2, 4, 9 (normalised
# 1, 2, 4.5: with 3 runs the IQM trims none, 2.5), UAV 2 4 each (1); the
# sums 6, 8, 13 over 6: IQM 1.5; sampled UAV 1 1 each (0.5).
for p in random nearest greedy greedy-search; do
  d="$fake/runs/paper-2x8/$p/eval-e2"; mkdir -p "$d"; touch "$d/done"
  v=1; [[ $p == greedy-search ]] && v=2
  printf 'uav 1: mean_episode_reward %s mean_rate_mbps 1 mean_paired_gus 1\nuav 2: mean_episode_reward %s mean_rate_mbps 1 mean_paired_gus 7\n' "$v" $((2 * v)) > "$d/rollout.txt"
done
for s in 1 2 3; do
  d="$fake/runs/paper-2x8/matr/s$s/eval-e2"; mkdir -p "$d"; touch "$d/done"
  printf 'eval_sampled: 1 4\neval_deterministic: %s 4\n' "$(echo "2 4 9" | cut -d' ' -f$s)" > "$d/eval.txt"
done
"$X" report "$fake" --last 5 --evaluate --evaluate-episodes 2 > "$work/fake-ev.log" 2>&1
check "hand evaluation exit" test $? -eq 0
check "hand evaluation runs none" bash -c "! grep -q '^evaluation:' '$work/fake-ev.log'"
check "hand evaluation deterministic" grep -q '^deterministic,matr,3,2.5,[0-9.]*,[0-9.]*,1,1,1,1.5,' "$fake/report/evaluation-paper-2x8.csv"
check "hand evaluation sampled" grep -q '^sampled,matr,3,0.5,0.5,0.5,1,1,1,' "$fake/report/evaluation-paper-2x8.csv"
check "hand evaluation rewards" grep -qF '| matr | 3 | 5.0 ± 9.0 | 1.0 ± 0.0 | 4.0 ± 0.0 | 4.0 ± 0.0 |' "$fake/report/evaluation-paper-2x8.md"
check "hand evaluation improvement over greedy-search" grep -q '^deterministic,greedy-search,1,0.833333,' "$fake/report/improvement-eval-paper-2x8.csv"

# A distributed grid: the run goes over the launcher's process set. It does
# not set train.rollout_steps, so the grid records its default window of 10
# steps: 4 episodes x 20 steps / (2 envs x 10 steps) = 4 iterations.
dgrid=(--scenarios paper-2x8 --algos hatrpo --seeds 1 --episodes 4 --envs 2 --distributed 1
       --launcher "$(dirname "$0")/../deploy/gamatr-launch" --domain-base $(( 60 + $$ % 90 ))
       --set T_max=20 --set train.actor_hidden=16 --set train.critic_hidden=16 --set train.embed=8)
"$X" run "${dgrid[@]}" --out "$work/dist" > "$work/dist.log" 2>&1
check "distributed exit" test $? -eq 0
d="$work/dist/runs/paper-2x8/hatrpo/s1"
check "distributed run done" test -f "$d/done"
check "distributed grid records the window" grep -qx 'set=train.rollout_steps=10' "$work/dist/grid.txt"
check "distributed curve rows" test "$(rows "$d/launch/learner.csv")" -eq 4
check "distributed launcher completed" grep -q 'gamatr-launch: completed: 4 of 4 iterations' "$d/train.log"
"$X" run "${dgrid[@]}" --out "$work/dist" > "$work/dist2.log" 2>&1
check "distributed rerun skips" grep -q '1 runs (1 finished before), 0 jobs' "$work/dist2.log"
"$X" report "$work/dist" > "$work/dist-report.log" 2>&1
check "distributed report row" grep -qE '^\| hatrpo \| 1 \| [0-9.]+ \| [0-9.]+ \| [0-9.]+ \| - \| - \|$' "$work/dist/report/table-paper-2x8.md"

# 4. Bad input.
bad() {  # bad NAME SUBSTRING ARGS...
  local name=$1 want=$2; shift 2
  local err code
  err=$("$X" "$@" 2>&1 >/dev/null); code=$?
  check "$name exit 2" test "$code" -eq 2
  if grep -qF -- "$want" <<< "$err"; then pass=$((pass + 1)); else echo "FAIL: $name message: $err"; fails=$((fails + 1)); fi
}
bad "another grid" "holds another grid" run "${grid[@]/300/200}" --out "$out"
bad "a smaller grid" "holds another grid" run "${grid[@]/1-2/1}" --out "$out"
bad "bad seeds" "--seeds: bad range '5-1'" run --seeds 5-1 --out "$work/x"
bad "unknown algo" "--algos: unknown 'mappo'" run --algos mappo --out "$work/x"
bad "unknown scenario" "scenario paper-9x9" run --scenarios paper-9x9 --out "$work/x"
bad "rollout_steps" "train.rollout_steps: must divide T_max (1000), got 300" run --set train.rollout_steps=300 --out "$work/x"
bad "report no grid" "not found" report "$work/nothing"
bad "distributed envs" "--distributed: must be >= 1 and divide --envs (40)" run --distributed 3 --out "$work/x"
bad "br algo" "--br-algo: unknown 'x'" report "$out" --exploitability --br-algo x
bad "br kinds" "--br-kinds: unknown 'x' (own, fresh, deviations)" report "$out" --exploitability --br-kinds own,x
bad "br of" "--br-of: 'x' is not one of the grid's algorithms" report "$out" --exploitability --br-of hatrpo,x
bad "br of alone" "--br-of: needs --exploitability" report "$out" --br-of hatrpo
bad "evaluate episodes" "--evaluate-episodes: must be >= 1" report "$out" --evaluate --evaluate-episodes 0
bad "evaluate episodes alone" "--evaluate-episodes: needs --evaluate" report "$out" --evaluate-episodes 4

echo "$pass passed, $fails failed"
((fails == 0))
