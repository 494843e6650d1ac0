#!/usr/bin/env bash
# Process-level tests of gamatr-monitor: live /metrics, integrity after
# SIGKILL mid-write and restart without duplicates, the dashboard in
# headless Chromium (three seeds of N iterations -> N mean points and one
# CI band; a 100-step trace -> the last 25 steps shown; the x axis and the
# smoothing by episodes played; a synthetic drag zooms the reward chart;
# screenshot saved).
#   monitor_test.sh sigkill|dashboard
set -u
BIN="${GAMATR_BIN:?}"
ART="${GAMATR_ARTIFACTS:-/tmp}"
test_name=${1:?}
work=$(mktemp -d "/tmp/gamatr-mon-$test_name-XXXX")
hash=$(echo "$test_name" | cksum | cut -d' ' -f1)
export GAMATR_DOMAIN=$(( (($$ + hash) % 150) + 30 )) GAMATR_PREFIX="mon$$_$test_name" GAMATR_DDS_CONFIG=loopback
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; tail -n 20 "$work"/*.log; exit 1; }
port=$(( 20000 + ($$ % 20000) ))
monitor() {  # monitor LOG
  "$BIN/gamatr-monitor" record --db "$work/m.db" --http-port "$port" >> "$work/$1.log" 2>&1 &
  pids+=($!); mon_pid=$!
  for i in $(seq 100); do curl -sf "http://127.0.0.1:$port/metrics" >/dev/null && return 0; sleep 0.1; done
  fail "monitor did not serve HTTP"
}
count() { sqlite3 "$work/m.db" "SELECT COUNT(*) FROM metrics WHERE name = '$1'"; }
labels=(--label run=mt --label algo=ga-matr --label scenario=paper-2x8)

case $test_name in
sigkill)
  monitor m1
  N=3000
  "$BIN/gamatr-bus" publish-metric --source learner --name mean_episode_reward --label uav=1 "${labels[@]}" \
    --count $N --value 1 --linger 60 > "$work/pub.log" 2>&1 &
  pids+=($!)
  # Kill the monitor while it writes.
  for i in $(seq 200); do n=$(count mean_episode_reward 2>/dev/null || echo 0); ((n > 100)) && break; sleep 0.02; done
  ((n > 100)) || fail "monitor recorded nothing"
  kill -9 "$mon_pid"; wait "$mon_pid" 2>/dev/null
  echo "killed mid-write after $n rows"
  [[ $(sqlite3 "$work/m.db" 'PRAGMA integrity_check') == ok ]] || fail "integrity_check after SIGKILL"
  # A restarted monitor is served the same history again: no duplicates.
  monitor m2
  for i in $(seq 300); do [[ $(count mean_episode_reward) -ge $N ]] && break; sleep 0.1; done
  [[ $(count mean_episode_reward) -eq $N ]] || fail "expected $N rows, got $(count mean_episode_reward)"
  d=$(sqlite3 "$work/m.db" "SELECT COUNT(DISTINCT step) FROM metrics WHERE name = 'mean_episode_reward'")
  [[ $d -eq $N ]] || fail "distinct steps $d"
  curl -sf "http://127.0.0.1:$port/metrics" | grep -q '^gamatr_mean_episode_reward{.*uav="1"} ' || fail "/metrics"
  [[ $(sqlite3 "$work/m.db" 'PRAGMA journal_mode') == wal ]] || fail "not WAL"
  ;;
dashboard)
  monitor m1
  N=25
  # Three seeds of one (scenario, algo) group: a mean curve and a CI band.
  for seed in 1 2 3; do
    "$BIN/gamatr-bus" publish-metric --source learner --name mean_episode_reward --label uav=1 \
      --label run=mt-s$seed --label algo=ga-matr --label scenario=paper-2x8 --label seed=$seed \
      --count $N --value $((100 * seed)) > "$work/pub.log" 2>&1 || fail "publish"
    # The episodes each iteration played: 0.4, 1.4, ... (publish-metric adds
    # the step to the value), 310 by the last.
    "$BIN/gamatr-bus" publish-metric --source learner --name iteration_episodes \
      --label run=mt-s$seed --label algo=ga-matr --label scenario=paper-2x8 --label seed=$seed \
      --count $N --value 0.4 > "$work/pub.log" 2>&1 || fail "publish"
  done
  # A 100-step episode trace of 2 UAVs and 3 GUs, per-step pairing included.
  for agent in 0 1; do
    text=$(awk -v a=$agent 'BEGIN {
      printf "run: \"mt-s1\" worker: 0 agent: %d iteration: 4 num_gus: 3 episode_reward: 1 ", a
      for (s = 0; s < 100; s++) printf "uav_xyz: %f uav_xyz: %f uav_xyz: 50 ", -80 + s * 1.2 + a * 20, 40 * sin(s / 15) - a * 30
      for (s = 0; s < 100; s++) for (g = 0; g < 3; g++) printf "gu_xy: %f gu_xy: %f ", -60 + g * 50 + s * 0.2, -50 + g * 40
      printf "pairing: \""
      for (s = 0; s < 100; s++) for (g = 0; g < 3; g++) printf "%s", (g % 2 == a && s >= 50) ? "\\001" : "\\000"
      printf "\" pairing_start: 0 pairing_end: %d", a }')
    "$BIN/gamatr-bus" publish trace --key "trace/$agent" --text "$text" > "$work/pub.log" 2>&1 || fail "publish trace: $(cat "$work/pub.log")"
  done
  for i in $(seq 100); do [[ $(count mean_episode_reward) -ge $((3 * N)) ]] && break; sleep 0.1; done
  for i in $(seq 100); do [[ $(count iteration_episodes) -ge $((3 * N)) ]] && break; sleep 0.1; done
  for i in $(seq 100); do [[ $(sqlite3 "$work/m.db" 'SELECT COUNT(*) FROM traces') -ge 2 ]] && break; sleep 0.1; done
  [[ $(sqlite3 "$work/m.db" 'SELECT COUNT(*) FROM traces') -eq 2 ]] || fail "traces not recorded"
  curl -sf "http://127.0.0.1:$port/chart.js" | head -c 200 | grep -q 'Chart.js v3' || fail "/chart.js is not Chart.js 3"
  flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
         --disable-component-update --disable-sync --user-data-dir="$work/chrome" --virtual-time-budget=8000)
  dom=$(timeout 60 chromium "${flags[@]}" --dump-dom "http://127.0.0.1:$port/" 2>"$work/chrome.log")
  attr() { echo "$dom" | grep -oE "$1=\"[0-9]+\"" | head -1 | grep -oE '[0-9]+'; }
  [[ "$(attr data-points)" == "$N" ]] || fail "dashboard shows '$(attr data-points)' mean points, expected $N"
  [[ "$(attr data-bands)" == 1 ]] || fail "dashboard shows '$(attr data-bands)' CI bands, expected 1"
  [[ "$(attr data-trace-steps)" == 25 ]] || fail "trajectory shows '$(attr data-trace-steps)' steps, expected the last 25"
  canvases=$(echo "$dom" | grep -o '<canvas' | wc -l)
  ((canvases >= 2)) || fail "$canvases charts drawn"
  echo "dashboard: $N mean points, 1 CI band, 25 trajectory steps, $canvases charts"
  [[ "$(echo "$dom" | grep -oE 'data-x="[^"]*"' | head -1)" == 'data-x="it:it:1:24"' ]] ||
    fail "default axes: $(echo "$dom" | grep -oE 'data-x="[^"]*"' | head -1), expected by iteration to 24"
  # By episodes played: the x axis ends at the episodes summed (310), the
  # smoothing window in episodes.
  dom=$(timeout 60 chromium "${flags[@]}" --dump-dom "http://127.0.0.1:$port/#x=episodes&smooth=episodes:100" 2>>"$work/chrome.log")
  x=$(echo "$dom" | grep -oE 'data-x="[^"]*"' | head -1)
  [[ "$x" == 'data-x="ep:ep:100:310"' ]] || fail "by episodes: $x, expected ep:ep:100:310"
  echo "dashboard: by episodes played, $x"
  # Drag zoom: a drag across the middle half of the iteration axis (0-24)
  # zooms to about 6-18.
  dom=$(timeout 60 chromium "${flags[@]}" --window-size=1400,1200 --dump-dom "http://127.0.0.1:$port/#zoomtest" 2>>"$work/chrome.log")
  zoom=$(echo "$dom" | grep -oE 'data-zoom="[^"]*"' | head -1 | sed -E 's/data-zoom="(.*)"/\1/')
  awk -v z="$zoom" 'BEGIN { n = split(z, v, ":"); exit !(n == 2 && v[1] > 3 && v[1] < 9 && v[2] > 15 && v[2] < 21) }' ||
    fail "drag zoom gave x range '$zoom', expected about 6:18"
  echo "dashboard: drag zoom to x range $zoom"
  mkdir -p "$ART"
  timeout 60 chromium "${flags[@]}" --window-size=1400,1200 --screenshot="$ART/dashboard.png" \
    "http://127.0.0.1:$port/" 2>>"$work/chrome.log" >/dev/null
  [[ -s $ART/dashboard.png ]] || fail "no screenshot"
  echo "screenshot: $ART/dashboard.png"
  ;;
*) echo "unknown test"; exit 2 ;;
esac
echo "PASS: $test_name"
rm -rf "$work"
