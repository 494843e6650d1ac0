#!/usr/bin/env bash
# A full or read-only disk: the learner's checkpoint directory (checkpoint
# and metrics journal) and the monitor's database directory are each a
# small tmpfs (64 MB: the run's database, up to 11 MB and a 5 MB WAL at
# 1500 iterations, and its checkpoint files fit with room, so only the
# test's fills make them full). A run of one learner (--write-errors
# continue), a monitor and one worker of 2 sims (loopback DDS) takes FILLS
# (10) episodes of disk trouble, paced by its iterations: both file
# systems filled to the last byte (dd), or, every fifth time, the
# checkpoint's remounted read-only (the monitor's database stays open for
# writing, which a read-only remount refuses, so it is filled); then freed
# again. Checks:
#   - each episode makes the learner's checkpoint or journal writes fail
#     and the monitor's database writes fail (their logs), and both say
#     when their writes succeed again; the learner trains on meanwhile;
#   - the learner never leaves a partial checkpoint (no checkpoint.pt.tmp
#     after a fill), the last good checkpoint loads after every episode,
#     and so does the final one;
#   - the run completes its iterations and the monitor's database holds
#     every iteration once (nothing it received is lost), passes
#     integrity_check, and the monitor dropped nothing.
# Needs root (mount); exits 77 without it.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
FILLS=${FILLS:-10} ITERATIONS=${ITERATIONS:-1500}
work=$(mktemp -d /tmp/gamatr-disk-XXXX)
ck="$work/ckfs" db="$work/dbfs"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  wait 2>/dev/null
  umount "$ck" "$db" 2>/dev/null
  [[ -z ${KEEP:-} ]] && rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$work"/*.log; do [[ -f $f ]] && { echo "== $f"; tail -n 6 "$f"; }; done
  exit 1
}
mkdir -p "$ck" "$db"
if [[ $(id -u) != 0 ]] || ! mount -t tmpfs -o size=64m gamatr-ck "$ck" 2>/dev/null; then
  echo "SKIP: needs root (mount -t tmpfs)"
  exit 77
fi
mount -t tmpfs -o size=64m gamatr-db "$db" || fail "mount the database tmpfs"

export GAMATR_DOMAIN=$(( 40 + $$ % 150 )) GAMATR_PREFIX="disk$$" GAMATR_DDS_CONFIG=loopback
SETS=(--set T_max=100 --set train.rollout_steps=20 --set train.actor_hidden=32
      --set train.critic_hidden=32 --set train.embed=16)
"$BIN/gamatr-monitor" record --db "$db/monitor.db" --http-port 0 > "$work/monitor.log" 2>&1 &
monitor=$!; pids+=($monitor)
"$BIN/gamatr-learner" --algo hatrpo --scenario paper-2x8 --seed 1 --iterations "$ITERATIONS" \
  --run disk --checkpoint "$ck/checkpoint.pt" --write-errors continue --csv "$work/learner.csv" \
  --metrics-drain 60 "${SETS[@]}" > "$work/learner.log" 2>&1 &
learner=$!; pids+=($learner)
for a in 0 1; do "$BIN/gamatr-sim" --envs 2 > "$work/sim-$a.log" 2>&1 & pids+=($!); done

iteration() {
  local i
  i=$(grep -oE '^iter [0-9]+' "$work/learner.log" 2>/dev/null | tail -n 1 | cut -d' ' -f2)
  echo "${i:-0}"
}
count() { grep -c -- "$1" "$2" 2>/dev/null || true; }
wait_for() {  # wait_for WHAT SECONDS COMMAND...: until COMMAND succeeds
  local what=$1 deadline=$((SECONDS + $2))
  shift 2
  until "$@"; do
    ((SECONDS < deadline)) && kill -0 "$learner" 2>/dev/null || fail "$what"
    sleep 0.1
  done
}
more_than() { (( $(count "$1" "$2") > $3 )); }
past() { (( $(iteration) >= $1 )); }
wait_for "the run did not start" 120 past 2
ckpt_fail=0 db_fail=0 loaded=0 trained_full=0
for ((k = 0; k < FILLS; ++k)); do
  wait_for "no progress to iteration $(( (k + 1) * ITERATIONS / (FILLS + 2) ))" 120 \
    past $(( (k + 1) * ITERATIONS / (FILLS + 2) ))
  lf=$(count "training goes on and tries again" "$work/learner.log")
  mf=$(count "keeping what is not written" "$work/monitor.log")
  lo=$(count "is written again" "$work/learner.log")
  mo=$(count "the database is written again" "$work/monitor.log")
  if (( k % 5 == 4 )); then
    how="read-only"
    # Refused (busy) while a checkpoint is being written: tried again.
    for _ in $(seq 50); do mount -o remount,ro "$ck" 2>/dev/null && break; sleep 0.02; done
    touch "$ck/probe" 2>/dev/null && fail "remount read-only"
  else
    how="full"
    dd if=/dev/zero of="$ck/fill" bs=64k 2>/dev/null
  fi
  dd if=/dev/zero of="$db/fill" bs=64k 2>/dev/null
  at=$(iteration)
  wait_for "fill $((k + 1)) ($how): the learner's writes did not fail" 60 more_than \
    "training goes on and tries again" "$work/learner.log" "$lf"
  wait_for "fill $((k + 1)) ($how): the monitor's writes did not fail" 60 more_than \
    "keeping what is not written" "$work/monitor.log" "$mf"
  wait_for "fill $((k + 1)): the learner stopped training on a $how disk" 60 past $((at + 10))
  trained_full=$((trained_full + $(iteration) - at))
  [[ -e $ck/checkpoint.pt.tmp ]] && fail "fill $((k + 1)): a partial checkpoint was left"
  cp "$ck/checkpoint.pt" "$work/good-$k.pt" 2>/dev/null || fail "fill $((k + 1)): no checkpoint"
  if [[ $how == read-only ]]; then
    mount -o remount,rw "$ck" || fail "remount read-write"
  fi
  rm -f "$ck/fill" "$db/fill"
  wait_for "fill $((k + 1)): the learner did not write again" 60 more_than "is written again" "$work/learner.log" "$lo"
  wait_for "fill $((k + 1)): the monitor did not write again" 60 more_than \
    "the database is written again" "$work/monitor.log" "$mo"
  ckpt_fail=$((ckpt_fail + 1)) db_fail=$((db_fail + 1))
done
deadline=$((SECONDS + 300))
while kill -0 "$learner" 2>/dev/null; do
  ((SECONDS < deadline)) || fail "the learner did not finish"
  sleep 0.5
done
wait "$learner" || fail "learner exit $?"
kill -TERM "$monitor"; wait "$monitor" 2>/dev/null

for f in "$work"/good-*.pt "$ck/checkpoint.pt"; do
  "$BIN/gamatr-train" --scenario paper-2x8 --algo hatrpo "${SETS[@]}" --resume "$f" --until 1 \
    --csv "$work/load.csv" > "$work/load.log" 2>&1 || fail "checkpoint $f does not load: $(tail -n 2 "$work/load.log")"
  loaded=$((loaded + 1))
done
rows=$(tail -n +2 "$work/learner.csv" | cut -d, -f1 | tr '\n' ' ')
[[ $rows == "$(seq -s ' ' 1 "$ITERATIONS") " ]] || fail "learner.csv does not hold every iteration once"
[[ $(sqlite3 "$db/monitor.db" 'PRAGMA integrity_check') == ok ]] || fail "integrity_check"
recorded=$(sqlite3 "$db/monitor.db" "SELECT COUNT(DISTINCT value) FROM metrics WHERE source = 'learner' AND name = 'iterations'")
((recorded == ITERATIONS)) || fail "the monitor recorded $recorded of $ITERATIONS iterations"
dups=$(sqlite3 "$db/monitor.db" "SELECT COUNT(*) FROM (SELECT 1 FROM metrics GROUP BY run, source, name, step, labels HAVING COUNT(*) > 1)")
((dups == 0)) || fail "$dups duplicated rows"
grep -q "dropped unwritten records" "$work/monitor.log" && fail "the monitor dropped records"
lw=$(count "training goes on and tries again" "$work/learner.log")
mw=$(count "keeping what is not written" "$work/monitor.log")
echo "disk: $FILLS episodes (checkpoint file system $((FILLS - FILLS / 5)) x full, $((FILLS / 5)) x read-only; database file system full each time): the learner's writes failed ($lw runs of failures logged) and recovered each time, $trained_full iterations trained meanwhile, 0 partial checkpoints, $loaded checkpoints load; the monitor's writes failed ($mw runs) and it kept its records: $recorded of $ITERATIONS iterations in its database, 0 duplicated, 0 dropped, integrity ok"
