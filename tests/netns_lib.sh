# Three hosts in network namespaces (sourced by multihost_test.sh,
# netfault_test.sh and bench/netfault.sh, not run). Hosts h0..h2 on a
# private bridge in a fourth namespace, so the machine's own network is
# not touched; addresses from the benchmarking range 198.18.0.0/15 that
# exist only inside them. Every process uses deploy/cyclonedds-lan.xml with
# multicast off and the three addresses as unicast peers: discovery and
# data go over the veth links. Host 2's link is eth0 in its namespace and
# the bridge's port p2.
#
#   netns_setup TAG          the namespaces (exits 77 without root)
#   netns_train NAME ...     one training over the hosts (below);
#                            netns_start / netns_finish its two halves
#   netns_cleanup            kills what runs in them and deletes them
#   netns_test_begin NAME TAG [nft]  a test's start: $work, fail, the
#                            cleanup trap, the namespaces (nft: checked)
# Needs BIN (the gamatr binaries), here (the repository), work (a
# directory) and fail (a function that prints and exits 1).
NS_SW="" NS_HOSTS=() NS_ADDR=()

# netns_test_begin NAME TAG [nft]: makes $work (/tmp/gamatr-NAME-XXXX, kept
# with KEEP=1), defines fail (prints the message and the logs' last lines,
# exits 1), removes everything at exit, checks that nft exists if asked,
# and sets up the namespaces.
netns_test_begin() {
  work=$(mktemp -d "/tmp/gamatr-$1-XXXX")
  fail() {
    echo "FAIL: $*"
    for f in "$work"/*/*.log; do [[ -f $f ]] && { echo "== $f"; tail -n 8 "$f"; }; done
    exit 1
  }
  trap 'netns_cleanup; [[ -z ${KEEP:-} ]] && rm -rf "$work"' EXIT
  if [[ ${3:-} == nft ]]; then
    command -v nft > /dev/null || fail "nft not found (Debian package nftables)"
  fi
  netns_setup "$2"
}

netns_setup() {
  local tag=$1 i ns
  if [[ $(id -u) != 0 ]] || ! ip netns add "${tag}probe" 2>/dev/null; then
    echo "SKIP: needs root and network namespaces"
    exit 77
  fi
  ip netns del "${tag}probe"
  NS_SW="${tag}sw"
  NS_HOSTS=("${tag}h0" "${tag}h1" "${tag}h2")
  NS_ADDR=(198.18.0.1 198.18.0.2 198.18.0.3)
  ip netns add "$NS_SW" || fail "netns $NS_SW"
  ip -n "$NS_SW" link add br0 type bridge || fail "bridge"
  ip -n "$NS_SW" link set br0 up
  for i in 0 1 2; do
    ns=${NS_HOSTS[$i]}
    ip netns add "$ns" || fail "netns $ns"
    ip link add "${tag}v$i" netns "$ns" type veth peer name "p$i" netns "$NS_SW" || fail "veth $i"
    ip -n "$ns" link set "${tag}v$i" name eth0
    ip -n "$ns" addr add "${NS_ADDR[$i]}/24" dev eth0
    ip -n "$ns" link set eth0 up
    ip -n "$ns" link set lo up
    ip -n "$NS_SW" link set "p$i" master br0
    ip -n "$NS_SW" link set "p$i" up
  done
  export GAMATR_DDS_CONFIG="" CYCLONEDDS_URI="file://${NETNS_DDS_XML:-$here/deploy/cyclonedds-lan.xml}"
  export GAMATR_DDS_MULTICAST=false
  export GAMATR_DDS_PEER0=${NS_ADDR[0]} GAMATR_DDS_PEER1=${NS_ADDR[1]} GAMATR_DDS_PEER2=${NS_ADDR[2]}
}

netns_cleanup() {
  local ns p
  for ns in "${NS_HOSTS[@]}" "$NS_SW"; do
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$p" 2>/dev/null; done
  done
  wait 2>/dev/null
  for ns in "${NS_HOSTS[@]}" "$NS_SW"; do ip netns del "$ns" 2>/dev/null; done
}

# netns_start NAME ITERATIONS SETS...: the learner and the monitor on host
# 0, one worker (2 sims of 2 envs, paper-2x8) on each of hosts 1 and 2;
# hatrpo, seed 1, learner flags SETS. Sets NS_LEARNER, NS_MONITOR and
# NS_SIMS (PIDs; the sims of host h are NS_SIMS[2 (h - 1) + a]). Leaves in
# $work/NAME: learner.csv, learner.log, sim-H-A.log, monitor.db, ck.pt.
netns_start() {
  local name=$1 iterations=$2 dir="$work/$1" h a
  shift 2
  mkdir -p "$dir"
  export GAMATR_DOMAIN=$(( 30 + ($$ + ${#name}) % 150 )) GAMATR_PREFIX="nf$$_$name"
  ip netns exec "${NS_HOSTS[0]}" "$BIN/gamatr-monitor" record --db "$dir/monitor.db" --http-port 0 \
    > "$dir/monitor.log" 2>&1 &
  NS_MONITOR=$!
  ip netns exec "${NS_HOSTS[0]}" "$BIN/gamatr-learner" --algo hatrpo --scenario paper-2x8 --seed 1 \
    --iterations "$iterations" --run "nf_$name" --checkpoint "$dir/ck.pt" \
    --csv "$dir/learner.csv" --metrics-drain 30 "$@" > "$dir/learner.log" 2>&1 &
  NS_LEARNER=$!
  NS_SIMS=()
  for h in 1 2; do
    for a in 0 1; do
      ip netns exec "${NS_HOSTS[$h]}" "$BIN/gamatr-sim" --envs 2 > "$dir/sim-$h-$a.log" 2>&1 &
      NS_SIMS+=($!)
    done
  done
}

# netns_finish NAME ITERATIONS TIMEOUT_S: waits for the learner (fails
# after TIMEOUT_S), stops the rest, and checks ITERATIONS rows in the
# learner's CSV and every iteration in the monitor's database.
netns_finish() {
  local name=$1 iterations=$2 timeout_s=$3 dir="$work/$1" p ns rows recorded
  local deadline=$((SECONDS + timeout_s))
  while kill -0 "$NS_LEARNER" 2>/dev/null; do
    ((SECONDS < deadline)) || fail "$name: the learner did not finish in $timeout_s s"
    sleep 0.5
  done
  wait "$NS_LEARNER" || fail "$name: learner exit $?"
  kill -TERM "$NS_MONITOR" 2>/dev/null; wait "$NS_MONITOR" 2>/dev/null
  for ns in "${NS_HOSTS[1]}" "${NS_HOSTS[2]}"; do
    for p in $(ip netns pids "$ns"); do kill -TERM "$p" 2>/dev/null; done
  done
  wait 2>/dev/null
  rows=$(tail -n +2 "$dir/learner.csv" | wc -l)
  ((rows == iterations)) || fail "$name: $rows of $iterations iterations"
  recorded=$(sqlite3 "$dir/monitor.db" "SELECT COUNT(DISTINCT value) FROM metrics WHERE source = 'learner' AND name = 'iterations'")
  ((recorded == iterations)) || fail "$name: the monitor recorded $recorded of $iterations iterations"
}

# netns_train NAME ITERATIONS TIMEOUT_S SETS...: netns_start with
# --min-workers 2 and netns_finish, and both workers in every iteration
# (groups 2, sims 4 in the learner's CSV).
netns_train() {
  local name=$1 iterations=$2 timeout_s=$3
  shift 3
  netns_start "$name" "$iterations" --min-workers 2 "$@"
  netns_finish "$name" "$iterations" "$timeout_s"
  tail -n +2 "$work/$name/learner.csv" | awk -F, '$3 != 2 || $4 != 4 { exit 1 }' ||
    fail "$name: an iteration ran without both workers: $(cut -d, -f1-4 "$work/$name/learner.csv" | tr '\n' ' ')"
}

# netns_cut / netns_uncut: host 2 cut off from the others (nftables drops
# everything on its eth0, both ways) and reconnected.
netns_cut() {
  ip netns exec "${NS_HOSTS[2]}" nft -f - <<EOF || fail "nft cut"
table inet gamatr_cut {
  chain in { type filter hook input priority -10; iifname "eth0" drop; }
  chain out { type filter hook output priority -10; oifname "eth0" drop; }
}
EOF
}
netns_uncut() { ip netns exec "${NS_HOSTS[2]}" nft delete table inet gamatr_cut; }

# netns_step_ms NAME WINDOW: the lockstep step latency of a run, in ms: the
# median over its iterations of the collection time / WINDOW steps.
netns_step_ms() {
  tail -n +2 "$work/$1/learner.csv" | cut -d, -f7 | sort -g |
    awk -v t="$2" '{ v[NR] = $1 } END { m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "%.3f", 1000 * m / t }'
}

# netns_samples_per_s NAME: env-steps over the run's iterations' seconds.
netns_samples_per_s() {
  tail -n +2 "$work/$1/learner.csv" | awk -F, '{ n += $8; s += $6 } END { printf "%.0f", n / s }'
}

# netns_impair LOSS_PCT RATE: host 2's link, both ways: LOSS_PCT % of its
# UDP packets dropped at random (nftables numgen, in host 2's namespace,
# on input and on output; 0: none) and a token bucket of RATE (tc tbf on
# eth0 and on the bridge's p2, e.g. 20mbit; "" for none). netns_heal
# removes both.
netns_impair() {
  local loss=$1 rate=$2 ns=${NS_HOSTS[2]}
  if ((loss > 0)); then
    ip netns exec "$ns" nft -f - <<EOF || fail "nft loss $loss %"
table inet gamatr_imp {
  chain in { type filter hook input priority 0; meta l4proto udp numgen random mod 100 < $loss drop; }
  chain out { type filter hook output priority 0; meta l4proto udp numgen random mod 100 < $loss drop; }
}
EOF
  fi
  if [[ -n $rate ]]; then
    ip netns exec "$ns" tc qdisc add dev eth0 root tbf rate "$rate" burst 32kb latency 100ms || fail "tbf on eth0"
    ip netns exec "$NS_SW" tc qdisc add dev p2 root tbf rate "$rate" burst 32kb latency 100ms || fail "tbf on p2"
  fi
}
netns_heal() {
  local ns=${NS_HOSTS[2]}
  ip netns exec "$ns" nft delete table inet gamatr_imp 2>/dev/null
  ip netns exec "$ns" tc qdisc del dev eth0 root 2>/dev/null
  ip netns exec "$NS_SW" tc qdisc del dev p2 root 2>/dev/null
  return 0
}
