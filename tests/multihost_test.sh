#!/usr/bin/env bash
# Several hosts: three network namespaces on a private bridge (a fourth
# namespace holds the bridge, so the machine's own network is not
# touched), addresses from the benchmarking range 198.18.0.0/15 that exist
# only inside them. The learner and the monitor run on host 0, one worker
# (2 sims, paper-2x8) on each of hosts 1 and 2. Every process uses
# deploy/cyclonedds-lan.xml with multicast off and the three addresses as
# unicast peers: discovery and data go over the veth links. The run trains
# ITERATIONS (3) iterations with both workers, and the monitor records
# every one.
#
# Then the same with netem on host 2's link (20 ms delay and 1 % loss each
# way), where
# the kernel has netem (sch_netem); where it has not, that half is
# reported as not run. Prints the lockstep step latency of each run:
# collection time per iteration / T_max, median over the iterations.
# Needs root (ip netns); exits 77 (ctest: skipped) without it.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
ITERATIONS=${ITERATIONS:-3}
T_MAX=100
if [[ $(id -u) != 0 ]] || ! ip netns add "gmprobe$$" 2>/dev/null; then
  echo "SKIP: needs root and network namespaces"
  exit 77
fi
ip netns del "gmprobe$$"
tag="gm$$"
sw="${tag}sw"
hosts=("${tag}h0" "${tag}h1" "${tag}h2")
addr=(198.18.0.1 198.18.0.2 198.18.0.3)
work=$(mktemp -d /tmp/gamatr-multihost-XXXX)
cleanup() {
  for ns in "${hosts[@]}" "$sw"; do
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$p" 2>/dev/null; done
  done
  wait 2>/dev/null
  for ns in "${hosts[@]}" "$sw"; do ip netns del "$ns" 2>/dev/null; done
  [[ -z ${KEEP:-} ]] && rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$work"/*/*.log; do [[ -f $f ]] && { echo "== $f"; tail -n 8 "$f"; }; done
  exit 1
}

# The network: a bridge in $sw, a veth pair per host.
ip netns add "$sw" || fail "netns $sw"
ip -n "$sw" link add br0 type bridge || fail "bridge"
ip -n "$sw" link set br0 up
for i in 0 1 2; do
  ns=${hosts[$i]}
  ip netns add "$ns" || fail "netns $ns"
  ip link add "${tag}v$i" netns "$ns" type veth peer name "p$i" netns "$sw" || fail "veth $i"
  ip -n "$ns" link set "${tag}v$i" name eth0
  ip -n "$ns" addr add "${addr[$i]}/24" dev eth0
  ip -n "$ns" link set eth0 up
  ip -n "$ns" link set lo up
  ip -n "$sw" link set "p$i" master br0
  ip -n "$sw" link set "p$i" up
done

export GAMATR_DDS_CONFIG="" CYCLONEDDS_URI="file://$here/deploy/cyclonedds-lan.xml"
export GAMATR_DDS_MULTICAST=false
export GAMATR_DDS_PEER0=${addr[0]} GAMATR_DDS_PEER1=${addr[1]} GAMATR_DDS_PEER2=${addr[2]}
SETS=(--set "T_max=$T_MAX" --set train.actor_hidden=32 --set train.critic_hidden=32 --set train.embed=16)

# run NAME: one training over the three hosts; prints the median step
# latency in ms.
run() {
  local name=$1 dir="$work/$1"
  mkdir -p "$dir"
  export GAMATR_DOMAIN=$(( 30 + ($$ + ${#name}) % 150 )) GAMATR_PREFIX="mh$$_$name"
  on() { local ns=$1; shift; ip netns exec "$ns" "$@"; }
  on "${hosts[0]}" "$BIN/gamatr-monitor" record --db "$dir/monitor.db" --http-port 0 \
    > "$dir/monitor.log" 2>&1 &
  local monitor=$!
  on "${hosts[0]}" "$BIN/gamatr-learner" --algo hatrpo --scenario paper-2x8 --seed 1 \
    --iterations "$ITERATIONS" --min-workers 2 --run "mh_$name" --checkpoint "$dir/ck.pt" \
    --csv "$dir/learner.csv" --metrics-drain 30 "${SETS[@]}" > "$dir/learner.log" 2>&1 &
  local learner=$!
  for h in 1 2; do
    for a in 0 1; do
      on "${hosts[$h]}" "$BIN/gamatr-sim" --envs 2 > "$dir/sim-$h-$a.log" 2>&1 &
    done
  done
  local deadline=$((SECONDS + 240))
  while kill -0 "$learner" 2>/dev/null; do
    ((SECONDS < deadline)) || fail "$name: the learner did not finish in 240 s"
    sleep 0.5
  done
  wait "$learner" || fail "$name: learner exit $?"
  kill -TERM "$monitor" 2>/dev/null; wait "$monitor" 2>/dev/null
  for ns in "${hosts[1]}" "${hosts[2]}"; do
    for p in $(ip netns pids "$ns"); do kill -TERM "$p" 2>/dev/null; done
  done
  wait 2>/dev/null
  local rows
  rows=$(tail -n +2 "$dir/learner.csv" | wc -l)
  ((rows == ITERATIONS)) || fail "$name: $rows of $ITERATIONS iterations"
  # Both workers took part in every iteration: groups 2, sims 4.
  tail -n +2 "$dir/learner.csv" | awk -F, '$3 != 2 || $4 != 4 { exit 1 }' ||
    fail "$name: an iteration ran without both workers: $(cut -d, -f1-4 "$dir/learner.csv" | tr '\n' ' ')"
  local recorded
  recorded=$(sqlite3 "$dir/monitor.db" "SELECT COUNT(DISTINCT value) FROM metrics WHERE source = 'learner' AND name = 'iterations'")
  ((recorded == ITERATIONS)) || fail "$name: the monitor recorded $recorded of $ITERATIONS iterations"
  tail -n +2 "$dir/learner.csv" | cut -d, -f7 | sort -g |
    awk -v t="$T_MAX" '{ v[NR] = $1 } END { m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "%.3f", 1000 * m / t }'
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
