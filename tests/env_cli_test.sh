#!/usr/bin/env bash
# End-to-end checks of the gamatr-env tool: eval against hand-computed
# values, its input errors (exit code 2, naming the field), rollout and bench
# output contracts, and config-file errors.
set -u
B="${GAMATR_BIN:?}/gamatr-env"
fails=0
pass=0
check() {  # check NAME CONDITION...
  local name=$1; shift
  if "$@"; then pass=$((pass + 1)); else echo "FAIL: $name"; fails=$((fails + 1)); fi
}
near() {  # near ACTUAL EXPECTED TOL
  awk -v a="$1" -v e="$2" -v t="$3" 'BEGIN { d = a - e; if (d < 0) d = -d; exit !(d <= t) }'
}
field() {  # field JSON INDEX...: crude extraction of numbers in order
  echo "$1" | tr -c '0-9eE.+-' ' ' | awk -v i="$2" '{ n = 0; for (k = 1; k <= NF; k++) if ($k ~ /^[-+]?[0-9.]+([eE][-+]?[0-9]+)?$/) { n++; if (n == i) { print $k; exit } } }'
}

# One UAV at 100 m straight above one GU, full power and bandwidth:
# 30e6 log2(1 + 0.01 * 10^(-7.9468383135163) / (1e-17 * 30e6)) = 13.837648 Mbit/s.
out=$(echo '{"uavs":[[0,0,100]],"gus":[[0,0]],"pairing":[[0]],"power_option":[2],"bandwidth_option":[2]}' | "$B" eval)
check "eval exit" test $? -eq 0
check "eval rate" near "$(field "$out" 1)" 13.837648385762845 1e-9
check "eval reward" near "$(field "$out" 2)" 13.837648385762845 1e-9

# Two GUs of one UAV at (0,0,50): (30,40) and (0,0), even shares:
# 12.153286760760 and 19.889045671067, reward 14.087226488337.
out=$(echo '{"uavs":[[0,0,50],[90,90,20]],"gus":[[30,40],[0,0],[80,80]],"pairing":[[0,1],[2]],"power_option":[2,3],"bandwidth_option":[2,4],"random_bandwidth":[[0.5,0.5],[0.3]]}' | "$B" eval)
check "eval two rates" near "$(field "$out" 1)" 12.153286760760173 1e-9
check "eval two rates b" near "$(field "$out" 2)" 19.889045671066768 1e-9
check "eval two reward" near "$(field "$out" 4)" 14.087226488336823 1e-9

# params override: lambda 0 makes the reward the mean rate.
out=$(echo '{"uavs":[[0,0,50]],"gus":[[30,40],[0,0]],"pairing":[[0,1]],"power_option":[2],"bandwidth_option":[2],"params":{"lambda":0}}' | "$B" eval)
check "eval lambda" near "$(field "$out" 3)" 16.02116621591347 1e-9

# params.reward = system: both UAVs get the mean minus 0.5 times the
# population std over all three GUs' rates, computed here directly from the
# printed rates (the tool pools per-UAV means and stds).
case2='"uavs":[[0,0,50],[90,90,20]],"gus":[[30,40],[0,0],[80,80]],"pairing":[[0,1],[2]],"power_option":[2,3],"bandwidth_option":[2,4],"random_bandwidth":[[0.5,0.5],[0.3]]'
out=$(echo "{$case2,\"params\":{\"reward\":\"system\"}}" | "$B" eval)
check "eval system exit" test $? -eq 0
r1=$(field "$out" 1); r2=$(field "$out" 2); r3=$(field "$out" 3)
want=$(awk -v a="$r1" -v b="$r2" -v c="$r3" 'BEGIN { m = (a + b + c) / 3; v = ((a - m)^2 + (b - m)^2 + (c - m)^2) / 3; printf "%.15g", m - 0.5 * sqrt(v) }')
check "eval system reward uav 1" near "$(field "$out" 4)" "$want" 1e-9
check "eval system reward uav 2" near "$(field "$out" 5)" "$want" 1e-9
check "eval system rates unchanged" near "$r1" 12.153286760760173 1e-9
paper=$(echo "{$case2}" | "$B" eval)
far() { ! near "$@"; }
check "eval paper reward differs" far "$(field "$paper" 5)" "$want" 1e-3

bad() {  # bad NAME EXPECTED_SUBSTRING JSON
  local err code
  err=$(echo "$3" | "$B" eval 2>&1 >/dev/null); code=$?
  check "$1 exit 2" test "$code" -eq 2
  if ! echo "$err" | grep -qF -- "$2"; then echo "FAIL: $1 message: $err"; fails=$((fails + 1)); else pass=$((pass + 1)); fi
}
base='"uavs":[[0,0,50],[10,10,30]],"gus":[[1,1],[2,2],[3,3]],"power_option":[2,2],"bandwidth_option":[2,2]'
bad "paired twice" "GU 1 is paired twice" "{$base,\"pairing\":[[0,1],[1,2]]}"
bad "uav without GU" "UAV 1 serves no GU" "{$base,\"pairing\":[[0,1,2],[]]}"
bad "index out of range" "GU index 3 out of range" "{$base,\"pairing\":[[0,3],[1,2]]}"
bad "option out of range" "power_option[1]: must be 1-4" '{"uavs":[[0,0,50],[10,10,30]],"gus":[[1,1],[2,2]],"pairing":[[0],[1]],"power_option":[2,5],"bandwidth_option":[2,2]}'
bad "missing draws" "random_power: missing" '{"uavs":[[0,0,50]],"gus":[[1,1]],"pairing":[[0]],"power_option":[1],"bandwidth_option":[2]}'
bad "unknown param" "params.bogus" "{$base,\"pairing\":[[0],[1,2]],\"params\":{\"bogus\":1}}"
bad "negative bandwidth" "B_total_Hz: must be > 0" "{$base,\"pairing\":[[0],[1,2]],\"params\":{\"B_total_Hz\":-1}}"
bad "not json" "not valid JSON" '{"uavs": ['
bad "unknown reward" "params: reward: must be paper or system (got 'coop')" "{$base,\"pairing\":[[0],[1,2]],\"params\":{\"reward\":\"coop\"}}"
bad "reward not a string" "params.reward: expected" "{$base,\"pairing\":[[0],[1,2]],\"params\":{\"reward\":1}}"
err=$("$B" rollout --scenario paper-2x8 --set reward=team 2>&1); code=$?
check "rollout bad reward" bash -c "test $code -eq 2 && echo \"$err\" | grep -q \"reward: must be paper or system (got 'team')\""

out=$("$B" rollout --scenario paper-2x8 --policy nearest --episodes 1 --seed 3 --set T_max=50)
check "rollout exit" test $? -eq 0
check "rollout last line" bash -c "echo \"$out\" | tail -n1 | grep -Eq '^mean_episode_reward: [-0-9.]+ [-0-9.]+$'"
out2=$("$B" rollout --scenario paper-2x8 --policy nearest --episodes 1 --seed 3 --set T_max=50)
check "rollout deterministic" test "$(echo "$out" | grep '^uav [0-9]')" = "$(echo "$out2" | grep '^uav [0-9]')"

err=$("$B" rollout --scenario paper-5x5 2>&1); code=$?
check "unknown preset exit" test $code -eq 2
check "unknown preset msg" bash -c "echo \"$err\" | grep -q 'scenario: unknown preset'"
err=$("$B" rollout --set N=1 2>&1); code=$?
check "N<M" bash -c "test $code -eq 2 && echo \"$err\" | grep -q 'N: must be >= M'"
tmp=$(mktemp -d)
printf 'scenario: paper-3x9\nenv:\n  T_max: 20\n  z_min_m: 90\n  z_max_m: 20\n' > "$tmp/bad.yaml"
err=$("$B" rollout --config "$tmp/bad.yaml" 2>&1); code=$?
check "config z_min>z_max" bash -c "test $code -eq 2 && echo \"$err\" | grep -q 'z_min_m: must be <= z_max_m'"
printf 'scenario: paper-3x9\nenv:\n  T_max: 20\n  bogus_key: 1\n' > "$tmp/bad2.yaml"
err=$("$B" rollout --config "$tmp/bad2.yaml" 2>&1); code=$?
check "config unknown key" bash -c "test $code -eq 2 && echo \"$err\" | grep -q 'bogus_key: unknown key'"
printf 'scenario: paper-3x9\nenv:\n  T_max: 20\n' > "$tmp/good.yaml"
out=$("$B" rollout --config "$tmp/good.yaml" --episodes 1)
check "config scenario applies" bash -c "echo \"$out\" | grep -q 'M=3 N=9'"
rm -rf "$tmp"

out=$("$B" bench --scenario paper-2x8 --seconds 0.2)
check "bench last line" bash -c "echo \"$out\" | tail -n1 | grep -Eq '^uav_steps_per_s: [0-9]+$'"

echo "$pass passed, $fails failed"
test $fails -eq 0
