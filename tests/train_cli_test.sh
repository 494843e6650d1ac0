#!/usr/bin/env bash
# End-to-end checks of gamatr-train: rollout windows, the system reward,
# best-response runs against a built-in policy and a checkpoint, built-in
# deviations and fresh best responses with their known answers, --evaluate
# of a checkpoint, with their input errors (exit code 2, naming the flag or
# field).
set -u
B="${GAMATR_BIN:?}/gamatr-train"
work=$(mktemp -d /tmp/gamatr-train-cli-XXXX)
trap 'rm -rf "$work"' EXIT
fails=0
pass=0
check() {  # check NAME CONDITION...
  local name=$1; shift
  if "$@"; then pass=$((pass + 1)); else echo "FAIL: $name"; fails=$((fails + 1)); fi
}
has() { grep -qE -- "$2" <<< "$1"; }
tiny=(--scenario paper-2x8 --seed 2 --envs 2 --set T_max=20 --set train.actor_hidden=16
      --set train.critic_hidden=16 --set train.embed=8)

out=$("$B" "${tiny[@]}" --algo ippo --iterations 2 --set train.rollout_steps=5 --csv "$work/w.csv" 2>&1)
check "windows exit" test $? -eq 0
check "windows banner" has "$out" 'rollout_steps=5 '
check "windows rows" test "$(grep -c '^iter ' <<< "$out")" -eq 2
check "windows csv env_steps" test "$(tail -1 "$work/w.csv" | cut -d, -f2)" = 20

# --episodes-csv: 8 iterations of 5-step windows are 2 episodes of 20 steps
# in 2 envs: 4 rows. An episode's mean over the envs is the mean of the
# curve's reward over its 4 windows (each window's rate times 20 steps);
# a resume mid-episode (after iteration 6) drops nothing it kept and adds
# no incomplete episode.
out=$("$B" "${tiny[@]}" --algo ippo --iterations 8 --set train.rollout_steps=5 \
      --csv "$work/e.csv" --episodes-csv "$work/e-ep.csv" 2>&1)
check "episodes exit" test $? -eq 0
check "episodes header" test "$(head -1 "$work/e-ep.csv")" = "iteration,episode,env,reward_uav1,reward_uav2"
check "episodes rows" test "$(cut -d, -f1-3 "$work/e-ep.csv" | tail -n +2 | tr '\n' ' ')" = "4,0,0 4,0,1 8,1,0 8,1,1 "
for ep in 0 1; do
  check "episode $ep mean matches the curve" awk -F, -v ep="$ep" '
    FNR == 1 { next }
    FILENAME ~ /e-ep.csv$/ { if ($2 == ep) { s1 += $4; s2 += $5; n++ } next }
    { if ($1 > 4 * ep && $1 <= 4 * ep + 4) { c1 += $8; c2 += $9; k++ } }
    END { d1 = s1 / n - c1 / k; d2 = s2 / n - c2 / k
          exit !(n == 2 && k == 4 && d1 * d1 < 1e-4 && d2 * d2 < 1e-4) }' "$work/e-ep.csv" "$work/e.csv"
done
"$B" "${tiny[@]}" --algo ippo --iterations 6 --set train.rollout_steps=5 --csv "$work/r.csv" \
  --episodes-csv "$work/r-ep.csv" --checkpoint "$work/r.pt" > /dev/null 2>&1
"$B" "${tiny[@]}" --algo ippo --iterations 6 --set train.rollout_steps=5 --csv "$work/r.csv" \
  --episodes-csv "$work/r-ep.csv" --resume "$work/r.pt" > /dev/null 2>&1
check "episodes after a resume" test "$(cut -d, -f1-3 "$work/r-ep.csv" | tail -n +2 | tr '\n' ' ')" = "4,0,0 4,0,1 12,2,0 12,2,1 "

out=$("$B" "${tiny[@]}" --algo hatrpo --iterations 1 --set reward=system --csv "$work/s.csv" 2>&1)
check "system exit" test $? -eq 0
check "system reward shared" bash -c "grep '^final_mean' <<< '$out' | awk '{ exit !(\$2 == \$3) }'"

# --trace: the last 7 of 20 steps of one evaluation episode, M + N rows a
# step, every GU served by UAV 1 or 2, every UAV at or above 5 m; the same
# run twice writes the same file.
for i in 1 2; do
  out=$("$B" "${tiny[@]}" --algo hatrpo --iterations 1 --csv "$work/t.csv" \
        --trace "$work/trace$i.csv" --trace-steps 7 2>&1)
done
check "trace exit" test $? -eq 0
check "trace line" has "$out" "^trace: .*trace2.csv \(steps 14-20 of one evaluation episode, seed 1000003\)"
check "trace header" test "$(head -1 "$work/trace2.csv")" = "step,kind,id,x,y,z,uav"
check "trace rows" test "$(tail -n +2 "$work/trace2.csv" | wc -l)" -eq 70
check "trace steps" test "$(tail -n +2 "$work/trace2.csv" | cut -d, -f1 | sort -un | tr '\n' ' ')" = "14 15 16 17 18 19 20 "
check "trace gus served" awk -F, '$2 == "gu" && ($7 < 1 || $7 > 2) { bad = 1 } END { exit bad }' "$work/trace2.csv"
check "trace uav altitude" awk -F, '$2 == "uav" && $6 < 5 { bad = 1 } END { exit bad }' "$work/trace2.csv"
check "trace deterministic" cmp -s "$work/trace1.csv" "$work/trace2.csv"

# Best response of UAV 1 against greedy: the gain line, and its fraction.
out=$("$B" "${tiny[@]}" --algo ippo --iterations 2 --best-response 1 --against greedy \
  --eval-episodes 2 --csv "$work/br.csv" 2>&1)
check "br greedy exit" test $? -eq 0
check "br greedy gain" has "$out" '^best_response_gain: -?[0-9.]+$'
check "br greedy fraction" has "$out" '^best_response_gain_fraction: -?[0-9.]+$'
check "br greedy line" has "$out" '^best_response: uav 1 against greedy: '

# Against a checkpoint: with no training iteration the responder is the
# checkpoint's own actor, so the gain is exactly 0.
"$B" "${tiny[@]}" --algo hatrpo --iterations 1 --checkpoint "$work/ck.pt" --csv "$work/c.csv" > "$work/ck.log" 2>&1
check "checkpoint written" test -s "$work/ck.pt"
out=$("$B" "${tiny[@]}" --algo ippo --iterations 1 --best-response 2 --against "$work/ck.pt" \
  --eval-episodes 2 --set train.ppo_epochs=1 --set train.actor_lr=1e-12 --csv "$work/brc.csv" 2>&1)
check "br checkpoint exit" test $? -eq 0
check "br checkpoint line" has "$out" 'against the checkpoint|under the checkpoint'
gain=$(grep '^best_response_gain:' <<< "$out" | awk '{print $2}')
check "br checkpoint near-zero gain" awk -v g="$gain" 'BEGIN { exit !(g > -1 && g < 1) }'

# --deviation: the UAV plays a built-in policy against the frozen others;
# nothing is trained. Known answers: a deviation to the profile's own
# policy gains exactly 0; against greedy-search, UAV 1's deviation to greedy
# (the same pairing, straight flight to its one GU) gains about 0 (within
# 1 %); UAV 2's deviation to greedy-search against greedy and UAV 1's
# deviation to greedy against greedy-search play the same profile, so
# every agent's reward under the response is the same in both, and UAV 2's
# gain is that profile's UAV 2 reward minus greedy's own. (It is not
# greedy-search's own UAV 2 reward minus greedy's: the frozen UAV 1 flies
# differently in the two profiles, which changes the GUs it leaves UAV 2.)
# Against a checkpoint it is deterministic and leaves the checkpoint as it
# was.
long=(--scenario paper-2x8 --seed 2 --set T_max=200)
dev() { "$B" "${long[@]}" --eval-episodes 4 --best-response "$1" --against "$2" --deviation "$3" 2>&1; }
field() { grep "^$1:" <<< "$2" | awk '{print $2}'; }
response() { sed -nE 's/^best_response_rewards: response (.*) \| profile .*/\1/p' <<< "$1"; }
profile() { sed -nE 's/^best_response_rewards: response .* \| profile (.*)/\1/p' <<< "$1"; }
out=$(dev 2 greedy-search greedy-search)
check "deviation exit" test $? -eq 0
check "deviation kind" has "$out" '^best_response_kind: deviation greedy-search$'
check "deviation to itself gains 0" test "$(field best_response_gain "$out")" = "0.000"
check "deviation to itself: the same rewards" test "$(response "$out")" = "$(profile "$out")"
out1=$(dev 1 greedy-search greedy)
f=$(field best_response_gain_fraction "$out1")
check "greedy against greedy-search, UAV 1: |gain| <= 1 % ($f)" awk -v f="$f" 'BEGIN { exit !(f >= -0.01 && f <= 0.01) }'
out2=$(dev 2 greedy greedy-search)
check "the mixed profile two ways" test "$(response "$out1")" = "$(response "$out2")"
g=$(field best_response_gain "$out2")
want=$(awk -v r="$(response "$out2")" -v p="$(profile "$out2")" 'BEGIN { split(r, a, " "); split(p, b, " "); printf "%.1f", a[2] - b[2] }')
check "greedy-search against greedy, UAV 2: gain $g = $want" awk -v g="$g" -v w="$want" 'BEGIN { d = g - w; exit !(d > -0.11 && d < 0.11 && g > 0) }'
cp "$work/ck.pt" "$work/ck-dev.pt"
d1=$("$B" "${tiny[@]}" --algo hatrpo --best-response 1 --against "$work/ck.pt" --deviation nearest --eval-episodes 2 2>&1)
check "deviation against a checkpoint" has "$d1" '^best_response: uav 1 against .*ck.pt: .* under the checkpoint'
d2=$("$B" "${tiny[@]}" --algo hatrpo --best-response 1 --against "$work/ck.pt" --deviation nearest --eval-episodes 2 2>&1)
check "deviation deterministic" test "$(grep '^best_response' <<< "$d1")" = "$(grep '^best_response' <<< "$d2")"
check "deviation leaves the checkpoint" cmp -s "$work/ck.pt" "$work/ck-dev.pt"

# --br-init fresh: UAV 2 trained from a new actor and critic against the
# checkpoint; UAV 1's actor in the result is the checkpoint's bit for bit
# (a deviation of UAV 2 against either checkpoint evaluates the same).
out=$("$B" "${tiny[@]}" --algo hatrpo --iterations 2 --best-response 2 --against "$work/ck.pt" \
  --br-init fresh --eval-episodes 2 --checkpoint "$work/fresh.pt" --csv "$work/fresh.csv" 2>&1)
check "br fresh exit" test $? -eq 0
check "br fresh kind" has "$out" '^best_response_kind: trained \(fresh\)$'
own=$("$B" "${tiny[@]}" --algo hatrpo --iterations 2 --best-response 2 --against "$work/ck.pt" \
  --eval-episodes 2 --csv "$work/own.csv" 2>&1)
check "br own and fresh differ" test "$(grep '^best_response:' <<< "$out")" != "$(grep '^best_response:' <<< "$own")"
e1=$("$B" "${tiny[@]}" --algo hatrpo --best-response 2 --against "$work/fresh.pt" --deviation greedy --eval-episodes 2 2>&1)
e2=$("$B" "${tiny[@]}" --algo hatrpo --best-response 2 --against "$work/ck.pt" --deviation greedy --eval-episodes 2 2>&1)
check "br fresh: frozen UAV 1 unchanged" test "$(response "$e1")" = "$(response "$e2")"

# --evaluate: the checkpoint on fixed-seed evaluation episodes, sampled and
# deterministic actions, one mean per UAV each; the same twice; the
# checkpoint untouched.
cp "$work/ck.pt" "$work/ck-before.pt"
ev1=$("$B" "${tiny[@]}" --algo hatrpo --resume "$work/ck.pt" --evaluate --eval-episodes 2 2>&1)
check "evaluate exit" test $? -eq 0
check "evaluate sampled" has "$ev1" '^eval_sampled: -?[0-9.]+ -?[0-9.]+$'
check "evaluate deterministic" has "$ev1" '^eval_deterministic: -?[0-9.]+ -?[0-9.]+$'
ev2=$("$B" "${tiny[@]}" --algo hatrpo --resume "$work/ck.pt" --evaluate --eval-episodes 2 2>&1)
check "evaluate repeatable" test "$(grep '^eval_' <<< "$ev1")" = "$(grep '^eval_' <<< "$ev2")"
check "evaluate leaves the checkpoint" cmp -s "$work/ck.pt" "$work/ck-before.pt"
ev3=$("$B" "${tiny[@]}" --algo hatrpo --resume "$work/ck.pt" --evaluate --eval-episodes 3 2>&1)
check "evaluate episodes matter" test "$(grep '^eval_sampled' <<< "$ev1")" != "$(grep '^eval_sampled' <<< "$ev3")"

bad() {  # bad NAME SUBSTRING ARGS...
  local name=$1 want=$2; shift 2
  local err code
  err=$("$B" "${tiny[@]}" --iterations 1 --csv "$work/bad.csv" "$@" 2>&1 >/dev/null); code=$?
  check "$name exit 2" test "$code" -eq 2
  if grep -qF -- "$want" <<< "$err"; then pass=$((pass + 1)); else echo "FAIL: $name message: $err"; fails=$((fails + 1)); fi
}
bad "br uav range" "--best-response: must be a UAV in 1..2 (got 3)" --best-response 3 --against greedy
bad "br without against" "--against: needed by --best-response" --best-response 1
bad "against without br" "--against: needs --best-response" --against greedy
bad "against unknown" "--against: '/nonexistent.pt' is neither a built-in policy" --best-response 1 --against /nonexistent.pt
bad "rollout_steps divides" "rollout_steps: must divide T_max (20), got 7" --set train.rollout_steps=7
bad "rollout_steps negative" "rollout_steps: must be >= 0" --set train.rollout_steps=-2
bad "reward value" "reward: must be paper or system (got 'x')" --set reward=x
bad "eval episodes" "--eval-episodes: must be >= 1" --best-response 1 --against greedy --eval-episodes 0
bad "trace steps" "--trace-steps: must be >= 1" --trace "$work/x.csv" --trace-steps 0
bad "evaluate without resume" "--evaluate: needs --resume" --evaluate
bad "deviation without br" "--deviation: needs --best-response" --deviation greedy
bad "deviation unknown" "--deviation: must be a built-in policy (random, nearest, greedy, greedy-search, greedy-search:POWER,BANDWIDTH), got 'best'" --best-response 1 --against greedy --deviation best
bad "deviation options" "--deviation: must be a built-in policy (random, nearest, greedy, greedy-search, greedy-search:POWER,BANDWIDTH), got 'greedy-search:even,mixed'" --best-response 1 --against greedy --deviation greedy-search:even,mixed
bad "deviation with resume" "--deviation: trains nothing; --resume has no use" --best-response 1 --against greedy --deviation greedy --resume "$work/ck.pt"
bad "br-init value" "--br-init: must be own or fresh (got 'new')" --best-response 1 --against greedy --br-init new
bad "br-init without br" "--br-init: needs --best-response" --br-init fresh
bad "br-init fresh with resume" "--br-init: fresh starts a new actor and critic; --resume has no use" --best-response 1 --against greedy --br-init fresh --resume "$work/ck.pt"

# --bench-update names the BLAS kernels it ran on (common/blas.h): those
# OPENBLAS_CORETYPE asks for (Prescott: SSE3, which every x86-64 CPU runs).
if [[ $(uname -m) == x86_64 ]]; then
  out=$(OPENBLAS_CORETYPE=Prescott "$B" "${tiny[@]}" --algo ippo --bench-update 1 2>&1)
  check "bench-update exit" test $? -eq 0
  check "bench-update names the kernels" has "$out" 'threads=[0-9]+ blas=Prescott$'
fi

echo "$pass passed, $fails failed"
((fails == 0))
