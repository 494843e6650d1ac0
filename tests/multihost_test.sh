#!/usr/bin/env bash
# Several hosts: three network namespaces on a private bridge
# (tests/netns_lib.sh). The learner and the monitor run on host 0, one
# worker (2 sims, paper-2x8) on each of hosts 1 and 2, over unicast peers
# only. The run trains ITERATIONS (3) iterations with both workers, and
# the monitor records every one.
#
# Then the same with netem on host 2's link (20 ms delay and 1 % loss each
# way), where the kernel has netem (sch_netem); where it has not, that half
# is reported as not run (tests/netfault_test.sh impairs the link with
# nftables and tbf instead). Prints the lockstep step latency of each run:
# collection time per iteration / T_max, median over the iterations.
# Needs root (ip netns); exits 77 (ctest: skipped) without it.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
ITERATIONS=${ITERATIONS:-3}
T_MAX=100
. "$here/tests/netns_lib.sh"
netns_test_begin multihost "gm$$"
hosts=("${NS_HOSTS[@]}") addr=("${NS_ADDR[@]}") sw=$NS_SW
SETS=(--set "T_max=$T_MAX" --set "train.rollout_steps=$T_MAX" --set train.actor_hidden=32 --set train.critic_hidden=32 --set train.embed=16)

# run NAME: one training over the three hosts; prints the median step
# latency in ms.
run() {
  netns_train "$1" "$ITERATIONS" 240 "${SETS[@]}"
  netns_step_ms "$1" "$T_MAX"
}

# Discovery is by the peers alone: with each host naming only itself, a
# learner and a sim on two hosts do not find each other in 8 s.
alone="$work/alone"; mkdir -p "$alone"
export GAMATR_DOMAIN=$(( 30 + $$ % 150 )) GAMATR_PREFIX="mh$$_alone"
GAMATR_DDS_PEER0=${addr[0]} GAMATR_DDS_PEER1=${addr[0]} GAMATR_DDS_PEER2=${addr[0]} \
  ip netns exec "${hosts[0]}" "$BIN/gamatr-learner" --algo hatrpo --scenario paper-2x8 \
  --iterations 1 --checkpoint "$alone/ck.pt" "${SETS[@]}" > "$alone/learner.log" 2>&1 &
alone_learner=$!
GAMATR_DDS_PEER0=${addr[1]} GAMATR_DDS_PEER1=${addr[1]} GAMATR_DDS_PEER2=${addr[1]} \
  ip netns exec "${hosts[1]}" "$BIN/gamatr-sim" --envs 2 > "$alone/sim.log" 2>&1 &
alone_sim=$!
sleep 8
kill -0 "$alone_learner" 2>/dev/null && kill -0 "$alone_sim" 2>/dev/null ||
  fail "the learner or sim with only itself as peer exited: $(tail -n 2 "$alone"/*.log)"
for ns in "${hosts[0]}" "${hosts[1]}"; do
  for p in $(ip netns pids "$ns"); do kill -9 "$p" 2>/dev/null; done
done
wait 2>/dev/null
grep -q 'learner: sim .* -> worker' "$alone/learner.log" &&
  fail "a sim was discovered without being a peer: multicast is not off"

plain=$(run plain) || exit 1
echo "multihost: 3 hosts, $ITERATIONS iterations, 2 workers x 2 sims, unicast peers: step latency $plain ms (median collection time / T_max $T_MAX)"
# Both directions of host 2's link: its eth0 and the bridge's port to it.
if ip netns exec "${hosts[2]}" tc qdisc add dev eth0 root netem delay 20ms loss 1% 2>/dev/null; then
  ip netns exec "$sw" tc qdisc add dev p2 root netem delay 20ms loss 1% || fail "netem on p2"
  impaired=$(run netem) || exit 1
  echo "multihost: with netem 20 ms delay, 1 % loss each way on host 2's link: step latency $impaired ms (unimpaired $plain ms)"
else
  echo "multihost: netem not run: this kernel has no sch_netem ('tc qdisc add ... netem' fails)"
fi
