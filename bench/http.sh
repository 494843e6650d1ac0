#!/usr/bin/env bash
# HTTP benchmark (not a test): a gamatr-monitor recording on a scratch
# database (a copy of --db if given, so the JSON views have a run to serve)
# takes C clients at once, each on one keep-alive connection, R requests
# each, for every path; --reps repetitions, the paths alternating; prints
# every run and the median p50 / p99 / requests per second per path.
#
#   bench/http.sh [--clients 50] [--requests 200] [--reps 3] [--db FILE]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
clients=50 requests=200 reps=3 db=""
while (($#)); do
  case $1 in
    --clients) clients=$2; shift 2 ;;
    --requests) requests=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --db) db=$2; shift 2 ;;
    *) echo "http.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d /tmp/gamatr-http-XXXX)
mon=""
trap '[[ -n $mon ]] && kill "$mon" 2>/dev/null; wait 2>/dev/null; rm -rf "$work"' EXIT
[[ -n $db ]] && cp "$db" "$work/m.db"
"$bin/gamatr-monitor" record --db "$work/m.db" --http-port 0 --domain $((200 + $$ % 30)) \
  > "$work/monitor.log" 2>&1 &
mon=$!
port=""
for _ in $(seq 100); do
  port=$(sed -nE 's|.*dashboard http://127.0.0.1:([0-9]+)/.*|\1|p' "$work/monitor.log")
  [[ -n $port ]] && break
  sleep 0.1
done
[[ -n $port ]] || { echo "http.sh: the monitor did not start"; cat "$work/monitor.log"; exit 1; }
paths=(/metrics / /api/curves /api/trace)
for ((r = 1; r <= reps; r++)); do
  for p in "${paths[@]}"; do
    "$bin/gamatr-monitor" bench-http --port "$port" --path "$p" --clients "$clients" \
      --requests "$requests" | tee -a "$work/runs.txt"
  done
done
echo "medians over $reps runs ($clients clients x $requests requests):"
for p in "${paths[@]}"; do
  grep -F "bench-http: $p," "$work/runs.txt" | awk -v p="$p" '
    { for (i = 1; i <= NF; ++i) { if ($i == "p50") a[NR] = $(i + 1); if ($i == "p99") b[NR] = $(i + 1); if ($i == "requests/s,") c[NR] = $(i - 1) } }
    function med(x, n,   i, j, t) { for (i = 1; i <= n; ++i) for (j = i + 1; j <= n; ++j) if (x[j] < x[i]) { t = x[i]; x[i] = x[j]; x[j] = t }
      return n % 2 ? x[(n + 1) / 2] : (x[n / 2] + x[n / 2 + 1]) / 2 }
    END { printf "%-12s p50 %.2f ms  p99 %.2f ms  %.0f requests/s\n", p, med(a, NR), med(b, NR), med(c, NR) }'
done
