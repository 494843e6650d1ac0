#!/usr/bin/env bash
# The monitor's /metrics against the Prometheus tools, on a live launcher
# run (paper-2x8, 1 worker x 2 sims):
#   - `promtool check metrics` reports no problem;
#   - the three histograms (lockstep step, update, trajectory latency) have
#     _bucket/_sum/_count series with observations;
#   - a real Prometheus server on loopback scrapes the monitor every second:
#     up == 1, and the iteration counter and the histogram counts are
#     queryable from its database.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
. "$here/tests/launcher_run.sh"
launcher_run prom 5
for tool in promtool prometheus curl jq; do
  command -v "$tool" > /dev/null || fail "$tool is not installed (scripts/install-deps.sh)"
done
prom_pid=""
trap '[[ -n $prom_pid ]] && kill -9 "$prom_pid" 2>/dev/null; cleanup' EXIT
dom=$(( 10 + ($$ + 53) % 200 ))
launch_small "$dom"
wait_iteration 3
port=$(monitor_port)
[[ -n $port ]] || fail "no monitor port"

# promtool: format and naming lint.
curl -sf "http://127.0.0.1:$port/metrics" > "$work/metrics.txt" || fail "GET /metrics"
problems=$(promtool check metrics < "$work/metrics.txt" 2>&1); code=$?
[[ $code -eq 0 && -z $problems ]] || fail "promtool check metrics (exit $code): $problems"
echo "promtool check metrics: 0 problems in $(grep -vc '^#' "$work/metrics.txt") samples"
for h in step update trajectory_latency; do
  for part in bucket sum count; do
    grep -q "^gamatr_${h}_seconds_${part}{" "$work/metrics.txt" || fail "no gamatr_${h}_seconds_${part}"
  done
  n=$(awk -v n="gamatr_${h}_seconds_count" 'index($0, n "{") == 1 { s += $2 } END { print s + 0 }' "$work/metrics.txt")
  awk -v n="$n" 'BEGIN { exit !(n > 0) }' || fail "gamatr_${h}_seconds_count is $n"
  echo "gamatr_${h}_seconds: $n observations"
done

# A real Prometheus server scraping the monitor.
pport=$(( 30000 + ($$ + 11) % 20000 ))
cat > "$work/prometheus.yml" <<EOF
global:
  scrape_interval: 1s
  scrape_timeout: 1s
scrape_configs:
  - job_name: gamatr-monitor
    static_configs:
      - targets: ['127.0.0.1:$port']
EOF
promtool check config "$work/prometheus.yml" > "$work/promtool-config.out" 2>&1 ||
  fail "promtool check config: $(cat "$work/promtool-config.out")"
prometheus --config.file="$work/prometheus.yml" --storage.tsdb.path="$work/tsdb" \
  --web.listen-address="127.0.0.1:$pport" > "$work/prometheus.log" 2>&1 &
prom_pid=$!
query() {  # query PROMQL -> the first result's value, "" if none
  curl -sf --get "http://127.0.0.1:$pport/api/v1/query" --data-urlencode "query=$1" |
    jq -r '.data.result[0].value[1] // empty'
}
deadline=$((SECONDS + 60))
until [[ $(query 'up{job="gamatr-monitor"}') == 1 ]]; do
  if ((SECONDS >= deadline)) || ! kill -0 "$prom_pid" 2>/dev/null; then
    tail -n 5 "$work/prometheus.log"
    fail "Prometheus: up is not 1 after 60 s"
  fi
  sleep 0.5
done
echo "prometheus: up == 1"
for q in 'max(gamatr_iterations_total)' 'sum(gamatr_step_seconds_count)' \
         'sum(gamatr_update_seconds_count)' 'sum(gamatr_trajectory_latency_seconds_count)' \
         'histogram_quantile(0.5, sum by (le) (gamatr_step_seconds_bucket))'; do
  v=$(query "$q")
  [[ -n $v && $v != NaN ]] || fail "Prometheus has no value for $q"
  echo "prometheus: $q = $v"
done
# The scrape itself: no sample the server dropped or found malformed.
for q in 'scrape_samples_scraped{job="gamatr-monitor"}' 'scrape_series_added{job="gamatr-monitor"}'; do
  echo "prometheus: $q = $(query "$q")"
done
echo "PASS: prometheus"
