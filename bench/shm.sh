#!/usr/bin/env bash
# Shared memory (iceoryx) on one host, with Debian's Cyclone DDS (not a
# test): starts an iceoryx RouDi daemon, then runs on the loopback config
# with and without <SharedMemory><Enable>true</Enable>:
#   - ddsperf ping / pong on its fixed-size topic (OU, 4 bytes) in waitset
#     mode, REPS times each, the median of the per-second 50 % values;
#   - gamatr-bus ping / pong (64 B) and gamatr-bus throughput (1 MB policy
#     weights), and says whether each completed and how it ended.
# Needs the iceoryx package (iox-roudi) and cyclonedds-tools (ddsperf).
#   bench/shm.sh [--reps 3]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
reps=3
while (($#)); do
  case $1 in
    --reps) reps=$2; shift 2 ;;
    *) echo "shm.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
command -v iox-roudi > /dev/null || { echo "shm.sh: iox-roudi not found (apt-get install iceoryx)" >&2; exit 2; }
command -v ddsperf > /dev/null || { echo "shm.sh: ddsperf not found (apt-get install cyclonedds-tools)" >&2; exit 2; }
source bench/lib.sh  # median
tmp=$(mktemp -d)
trap 'pkill -P $$ 2>/dev/null; rm -rf "$tmp"' EXIT
# Mempools for 64 B probes up to 1 MB weights (with iceoryx's headers).
cat > "$tmp/roudi.toml" << 'EOF'
[general]
version = 1
[[segment]]
[[segment.mempool]]
size = 1024
count = 4096
[[segment.mempool]]
size = 65600
count = 512
[[segment.mempool]]
size = 1048704
count = 64
[[segment.mempool]]
size = 2097280
count = 16
EOF
udp=$PWD/deploy/cyclonedds-loopback.xml
sed 's#</Internal>#</Internal>\n    <SharedMemory><Enable>true</Enable><LogLevel>info</LogLevel></SharedMemory>#' \
  "$udp" > "$tmp/shm.xml"
iox-roudi -c "$tmp/roudi.toml" > "$tmp/roudi.log" 2>&1 &
for _ in $(seq 50); do grep -q 'RouDi is ready' "$tmp/roudi.log" && break; sleep 0.1; done
grep -q 'RouDi is ready' "$tmp/roudi.log" || { echo "shm.sh: RouDi did not start" >&2; cat "$tmp/roudi.log" >&2; exit 1; }
echo "libddsc: $(ls /usr/lib/*/libddsc.so.0* 2>/dev/null | head -1), built against: $(apt-cache show libddsc0debian 2>/dev/null | awk -F': ' '/^Depends/ { print $2; exit }')"

dom=90
ddsperf_rtt() {  # CONFIG -> round trip (us): twice the median of the per-second 50 % values
  dom=$((dom + 1))
  CYCLONEDDS_URI=file://$1 timeout 10 ddsperf -D7 -i $dom -TOU pong > "$tmp/pong" 2>&1 &
  sleep 1
  CYCLONEDDS_URI=file://$1 timeout 8 ddsperf -D6 -i $dom -TOU ping waitset > "$tmp/ping" 2>&1
  wait
  awk '/ size 4 / { for (i = 1; i <= NF; ++i) if ($i == "50%") { v = $(i + 1); sub("us", "", v); print v } }' \
    "$tmp/ping" | tail -n +2 | median | awk '{ printf "%.1f", 2 * $1 }'
}
declare -A rtt
for ((r = 1; r <= reps; r++)); do
  for mode in udp shm; do
    cfg=$udp; [[ $mode == shm ]] && cfg=$tmp/shm.xml
    rtt[$mode]+="$(ddsperf_rtt "$cfg") "
  done
done
echo "| ddsperf OU ping (waitset) | round trip, median (us) | runs |"
echo "|---|---|---|"
for mode in udp shm; do
  echo "| $mode | $(printf '%s\n' ${rtt[$mode]} | median) | ${rtt[$mode]}|"
done

ends() {  # how a command ended: "ok" or its exit status / signal
  local rc=$1
  if ((rc == 0)); then echo ok; elif ((rc == 124)); then echo "timed out"; elif ((rc > 128)); then echo "killed by signal $((rc - 128))"; else echo "exit $rc"; fi
}
echo
echo "| gamatr-bus, SharedMemory enabled | ended | last line |"
echo "|---|---|---|"
dom=$((dom + 1))
"$bin/gamatr-bus" pong --domain $dom --dds-config "file://$tmp/shm.xml" > "$tmp/gpong" 2>&1 &
pong=$!
sleep 1
timeout 30 "$bin/gamatr-bus" ping --domain $dom --dds-config "file://$tmp/shm.xml" --sizes 64 \
  --count 200 --warmup 20 > "$tmp/gping" 2> /dev/null
rc=$?
kill $pong 2>/dev/null; wait $pong 2>/dev/null
echo "| ping 64 B | $(ends $rc) | $(tail -1 "$tmp/gping") |"
dom=$((dom + 1))
timeout 60 "$bin/gamatr-bus" throughput --count 200 --domain $dom --dds-config "file://$tmp/shm.xml" \
  > "$tmp/gtp" 2>&1
rc=$?
echo "| throughput 1 MB | $(ends $rc) | $(tail -1 "$tmp/gtp") |"
