#!/usr/bin/env bash
# Chaos soak: a launcher run (paper-2x8, 2 workers) takes KILLS SIGKILLs,
# spread over its iterations, of targets drawn from a seeded schedule:
# random sims, the learner and the monitor. Supervision brings each back. Then:
#   - the run completes its iterations, one restart per kill;
#   - the learner's CSV holds every iteration once, in order, with strictly
#     increasing policy versions; no iteration before the last checkpoint
#     is lost (each resume starts at the last iteration checkpointed, at
#     most one before the last one logged);
#   - every checkpoint the learner resumed from loads (a copy is taken
#     before each learner kill) and so does the final one;
#   - the monitor's database passes PRAGMA integrity_check, holds no
#     duplicated row and has every iteration's metrics;
#   - every group the learner discarded was broken by a sim kill (no
#     timeouts), and no group broke without being discarded;
#   - after every sim kill the workers re-form: the restarted sim's group
#     is formed and an iteration starts on all W workers (within 60 s, or
#     the test fails; the time from the kill is reported, median and max).
# STANDBY=1: the launcher runs a standby learner (--standby) and the
# learner kills (4 in 9 draws) hit the active one, whichever it is: the
# other takes over from the checkpoint with no sim restarted (the sims'
# restarts are the sim kills), each resume is a takeover at most one
# iteration behind, and the time from the kill to the first iteration on
# all W workers is reported as the failover time.
# Prints one summary line. KILLS (20), SEED (1), ITERATIONS (1000), STANDBY
# (0) and KEEP=1 (keep the work directory) from the environment;
# bench/chaos.sh runs 100.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
KILLS=${KILLS:-20} SEED=${SEED:-1} ITERATIONS=${ITERATIONS:-1000} STANDBY=${STANDBY:-0}
# The kills come from outside, seconds apart, at healthy processes: a
# process that ran this long before its kill is restarted after the
# launcher's first delay (1 s), not after a crash-loop backoff.
HEALTHY_AFTER=${HEALTHY_AFTER:-3}
. "$here/tests/launcher_run.sh"
launcher_run chaos 20
SETS=(--set T_max=100 --set train.rollout_steps=100 --set train.actor_hidden=32 --set train.critic_hidden=32 --set train.embed=16)
dom=$(( 10 + $$ % 200 ))
GAMATR_BIN=$BIN "$here/deploy/gamatr-launch" --algo hatrpo --workers 2 --envs 2 \
  --iterations "$ITERATIONS" --max-restarts "$KILLS" --healthy-after "$HEALTHY_AFTER" --domain "$dom" --http-port 0 \
  --run-dir "$run" "${SETS[@]}" $( ((STANDBY)) && echo --standby) > "$work/launch.out" 2>&1 &
launch_pid=$!

# The schedule, paced by the run's progress so that it does not depend on
# the machine's speed: kill k waits for iteration (k + 1) x ITERATIONS /
# (KILLS + 2), then 0-1.9 s more (RANDOM, seeded); the target is one of
# sim0..sim3, learner, monitor (re-drawn while it is down).
RANDOM=$SEED
targets=(sim0 sim1 sim2 sim3 learner monitor)
llogs=("$run/logs/learner.log")
if ((STANDBY)); then
  targets=(sim0 sim1 sim2 sim3 learner learner learner learner monitor)
  llogs+=("$run/logs/learner2.log")
fi
current_pid() { grep "^$1 " "$run/pids" 2>/dev/null | tail -n 1 | cut -d' ' -f2; }
# The highest iteration any learner completed.
iteration() { cat "${llogs[@]}" 2>/dev/null | sed -nE 's/^iter ([0-9]+)\/.*/\1/p' | sort -n | tail -n 1; }
# The learner (process name) that became active with the greatest epoch.
active_learner() {
  ((STANDBY)) || { echo learner; return; }
  grep -HoE 'learner: active with epoch [0-9]+' "${llogs[@]}" 2>/dev/null |
    awk '{ if ($NF + 0 >= best) { best = $NF + 0; f = $1 } } END { sub(/:.*/, "", f); sub(/.*\//, "", f); sub(/\.log$/, "", f); print f }'
}
log_of() { echo "$run/logs/$1.log"; }
mkdir -p "$work/ckpt"
deadline=$((SECONDS + 240))
until grep -q '^iter 2/' "$run/logs/learner.log" 2>/dev/null; do
  ((SECONDS < deadline)) && kill -0 "$launch_pid" 2>/dev/null || fail "the run did not start"
  sleep 0.2
done
W=2 run_ended=0
kills=0 sim_kills=0 learner_kills=0 monitor_kills=0 failover_lost=0
killed_pids=() reform_s=() learner_s=()
declare -A lines_at  # learner log -> its lines at the kill
now_s() { date +%s.%N; }
# wait_reformed TARGET OLD_PID KILL_TIME LOG_LINES: waits until the target
# runs again and an iteration starts on all W workers: for a sim, after
# the restarted sim's group is formed; for the learner or the monitor,
# after the kill (the learner log had LOG_LINES lines then). Appends the
# seconds since the kill to reform_s (sims) or learner_s.
wait_reformed() {
  local t=$1 old=$2 t0=$3 q="" deadline=$((SECONDS + 60)) f lg from
  lg=$(log_of "$(active_learner)") from=$((${lines_at[$lg]:-0} + 1))
  until [[ -n $q && $q != "$old" ]]; do
    ((SECONDS < deadline)) || fail "$t was not restarted after its kill"
    # The run may end while the target waits out its backoff.
    kill -0 "$launch_pid" 2>/dev/null || { run_ended=1; return 0; }
    sleep 0.05; q=$(current_pid "$t")
  done
  if [[ $t == learner* ]] && ((STANDBY)); then
    # The takeover: the first resume logged since the kill, in either log.
    local k="" l
    until [[ -n $k ]]; do
      ((SECONDS < deadline)) || fail "no learner took over within 60 s of the kill of $t"
      for l in "${llogs[@]}"; do
        k=$(tail -n +$((${lines_at[$l]:-0} + 1)) "$l" 2>/dev/null |
            sed -nE 's/.*resumed from .* at iteration ([0-9]+),.*/\1/p' | head -n 1)
        [[ -n $k ]] && break
      done
      [[ -n $k ]] || sleep 0.05
    done
    failover_lost=$((failover_lost + (last_at_kill > k + 1 ? last_at_kill - k - 1 : 0)))
    lg=$l from=$((${lines_at[$l]:-0} + 1))
  fi
  if [[ $t == sim* ]]; then
    until f=$(grep -nE "learner: worker [0-9]+ formed: .*-$q-" "$lg" | tail -n 1 | cut -d: -f1) && [[ -n $f ]]; do
      ((SECONDS < deadline)) || fail "the group of $t (pid $q) did not form again within 60 s of its kill"
      sleep 0.05
    done
    from=$f
  fi
  until tail -n +"$from" "$lg" | grep -qE "learner: iteration [0-9]+ .* on $W worker\(s\)"; do
    ((SECONDS < deadline)) || fail "no iteration on $W workers within 60 s of the kill of $t"
    sleep 0.05
  done
  local dt
  dt=$(awk -v a="$(now_s)" -v b="$t0" 'BEGIN { printf "%.2f", a - b }')
  case $t in sim*) reform_s+=("$dt") ;; learner*) learner_s+=("$dt") ;; esac
}
while ((kills < KILLS)); do
  due=$(( (kills + 1) * ITERATIONS / (KILLS + 2) ))
  deadline=$((SECONDS + 120))
  while (( $(iteration) < due )); do
    ((SECONDS < deadline)) || fail "no progress to iteration $due after $kills kills"
    kill -0 "$launch_pid" 2>/dev/null || fail "the run ended after $kills kills"
    sleep 0.2
  done
  sleep "$((RANDOM % 2)).$((RANDOM % 10))"
  kill -0 "$launch_pid" 2>/dev/null || fail "the run ended after $kills kills"
  for _ in 1 2 3 4 5 6 7 8 9 10; do
    t=${targets[RANDOM % ${#targets[@]}]}
    [[ $t == learner ]] && t=$(active_learner)
    p=$(current_pid "$t")
    [[ -n $p ]] && kill -0 "$p" 2>/dev/null && break
    p=""
  done
  [[ -n $p ]] || continue
  if [[ $t == learner* && -f $run/checkpoint.pt ]]; then
    cp "$run/checkpoint.pt" "$work/ckpt/before-kill-$kills.pt"
  fi
  for lg in "${llogs[@]}"; do lines_at[$lg]=$(wc -l < "$lg" 2>/dev/null || echo 0); done
  t_kill=$(now_s)
  kill -9 "$p" 2>/dev/null || continue
  last_at_kill=$(iteration)
  kills=$((kills + 1)); killed_pids+=("$t:$p")
  case $t in sim*) sim_kills=$((sim_kills + 1)) ;; learner*) learner_kills=$((learner_kills + 1)) ;; monitor) monitor_kills=$((monitor_kills + 1)) ;; esac
  # Unless the run is about to end (its last iteration may already be
  # started without the killed sim's group).
  (( $(iteration) < ITERATIONS - 3 )) && wait_reformed "$t" "$p" "$t_kill"
  ((run_ended)) && break
done
wait "$launch_pid"; code=$?; launch_pid=""
last=$(tail -n 1 "$work/launch.out")
((code == 0)) || fail "launcher exit $code: $last"
restarts=$(sed -nE 's/^gamatr-launch: completed: [0-9]+ of [0-9]+ iterations, ([0-9]+) restart.*/\1/p' "$work/launch.out")
[[ $last == "gamatr-launch: completed: $ITERATIONS of $ITERATIONS iterations, "* ]] || fail "last line: $last"
[[ $restarts == "$kills" ]] || fail "$restarts restarts for $kills kills"

# The learner's records: every iteration once and in order, versions rising.
csv="$run/learner.csv"
rows=$(tail -n +2 "$csv" | cut -d, -f1 | tr '\n' ' ')
[[ $rows == "$(seq -s ' ' 1 "$ITERATIONS") " ]] || fail "learner.csv iterations: $rows"
tail -n +2 "$csv" | cut -d, -f2 | awk 'NR > 1 && $1 <= prev { exit 1 } { prev = $1 }' ||
  fail "policy versions do not strictly increase"
# Iterations lost: for each resume at iteration k (k completed), the
# iterations logged before it past k + 1. An iteration's records go out
# before its checkpoint, so a kill between the two makes the resume redo
# that one iteration (its CSV row is replaced, above); more than one would
# mean a checkpoint was lost.
if ((STANDBY)); then
  # Each takeover's resume against the last iteration logged at the kill.
  lost=$failover_lost
  resumes=$(cat "${llogs[@]}" | grep -c 'resumed from .* at iteration')
  # One takeover per learner kill (a kill just before the end may leave
  # none); no sim restarted but those killed.
  ((resumes <= learner_kills && resumes >= learner_kills - 1)) ||
    fail "$resumes takeovers for $learner_kills learner kills"
  sim_deaths=$(grep -cE '^gamatr-launch: sim[0-9]+ \(pid [0-9]+\) died' "$work/launch.out")
  ((sim_deaths == sim_kills)) || fail "$sim_deaths sim deaths for $sim_kills sim kills"
else
lost=$(awk '/^iter [0-9]+\// { split($2, a, "/"); last = a[1] }
            /resumed from .* at iteration/ { for (i = 1; i <= NF; ++i) if ($i == "iteration") k = $(i + 1);
              sub(",", "", k); if (last > k + 1) lost += last - k - 1; resumes++ }
            END { print lost + 0 }' "$run/logs/learner.log")
resumes=$(grep -c 'resumed from .* at iteration' "$run/logs/learner.log")
# A learner killed while it starts (before it loads the checkpoint) leaves
# the resume to the next one: at most one resume per kill, at least one.
((resumes <= learner_kills && (learner_kills == 0 || resumes >= 1))) ||
  fail "$resumes resumes for $learner_kills learner kills"
fi

# Every checkpoint loads.
loaded=0
for ck in "$work"/ckpt/*.pt "$run/checkpoint.pt"; do
  [[ -f $ck ]] || continue
  "$BIN/gamatr-train" --scenario paper-2x8 --algo hatrpo "${SETS[@]}" --resume "$ck" --until 1 \
    --csv "$work/load.csv" > "$work/load.log" 2>&1 || fail "checkpoint $ck does not load: $(tail -n 2 "$work/load.log")"
  loaded=$((loaded + 1))
done

# The monitor's database.
db="$run/monitor.db"
[[ $(sqlite3 "$db" 'PRAGMA integrity_check') == ok ]] || fail "integrity_check"
dups=$(sqlite3 "$db" "SELECT
  (SELECT COUNT(*) FROM (SELECT 1 FROM metrics GROUP BY run, source, name, step, labels HAVING COUNT(*) > 1)) +
  (SELECT COUNT(*) FROM (SELECT 1 FROM episodes GROUP BY run, worker, env, episode, agent HAVING COUNT(*) > 1))")
((dups == 0)) || fail "$dups duplicated rows"
metric_rows=$(sqlite3 "$db" 'SELECT COUNT(*) FROM metrics')
# Every iteration's metrics reached the database, monitor kills included.
iter_rows=$(sqlite3 "$db" "SELECT COUNT(DISTINCT value) FROM metrics WHERE source = 'learner' AND name = 'iterations'")
((iter_rows == ITERATIONS)) || fail "the monitor recorded $iter_rows of $ITERATIONS iterations"

# Discarded groups: each follows a "sim K is gone" of a sim the schedule
# killed, on that sim's worker; none was dropped for silence.
discarded=$(cat "${llogs[@]}" | grep -cE 'learner: worker [0-9]+ (broke|sent nothing)')
silent=$(cat "${llogs[@]}" | grep -c 'learner: worker [0-9]+ sent nothing')
attributed=0
for lg in "${llogs[@]}"; do
attributed=$((attributed + $(awk -v killed="${killed_pids[*]}" '
  BEGIN { n = split(killed, k, " "); for (i = 1; i <= n; ++i) { split(k[i], kv, ":"); if (kv[1] ~ /^sim/) pids[kv[2]] = 1 } }
  /learner: sim .* -> worker/ { for (i = 1; i <= NF; ++i) { if ($i == "sim") key = $(i + 1); if ($i == "worker") w = $(i + 1) } worker[key] = w }
  /learner: sim .* is gone/ { for (i = 1; i <= NF; ++i) if ($i == "sim") gone = $(i + 1) }
  /learner: worker [0-9]+ broke/ { for (i = 1; i <= NF; ++i) if ($i == "worker") w = $(i + 1);
    split(gone, g, "-"); pid = g[length(g) - 1];
    if (gone != "" && worker[gone] == w && (pid in pids)) ok++; gone = "" }
  END { print ok + 0 }' "$lg")))
done
((silent == 0)) || fail "$silent groups dropped for silence"
((attributed == discarded)) || fail "$discarded groups discarded, $attributed after a killed sim of theirs"
summary() {  # summary VALUES...: "n, median X s, max Y s"
  printf '%s\n' "$@" | sort -g | awk 'NF { v[++n] = $1 } END { if (n == 0) { print "none"; exit }
    m = n % 2 ? v[(n + 1) / 2] : (v[n / 2] + v[n / 2 + 1]) / 2; printf "%d, median %.1f s, max %.1f s", n, m, v[n] }'
}
# The launcher's restart delays: "1 s x18, 2 s x2".
delays=$(sed -nE 's/^gamatr-launch: .* died .*; restart [0-9]+ of [0-9]+ in ([0-9]+) s$/\1/p' "$work/launch.out" |
  sort -n | uniq -c | awk '{ printf "%s%s s x%s", (NR > 1 ? ", " : ""), $2, $1 }')
((run_ended)) && delays+="; the run ended while the last one killed waited"
reform="all $W back after each sim kill ($(summary "${reform_s[@]}")) and learner kill ($(summary "${learner_s[@]}"))"
((STANDBY)) && reform+="; failover (a standby running): every learner kill taken over, $resumes takeovers, 0 sims restarted"
echo "chaos: kills $kills (sims $sim_kills, learner $learner_kills, monitor $monitor_kills), restarts $restarts, learner resumes $resumes, iterations completed $ITERATIONS, iterations lost $lost, groups discarded $discarded (all after a sim kill), checkpoints loaded $loaded, metric rows $metric_rows (iterations $iter_rows), duplicates $dups, integrity ok, restart delays ${delays:-none}, workers $reform"
((lost == 0)) || fail "$lost iterations lost"
