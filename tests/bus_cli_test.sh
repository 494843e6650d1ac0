#!/usr/bin/env bash
# End-to-end checks of gamatr-bus: echo prints live samples, ping / pong and
# throughput print their result lines. Each run uses its own domain/prefix.
set -u
B="${GAMATR_BIN:?}/gamatr-bus"
dom=$(( ($$ % 150) + 40 ))
pre="cli$$"
fails=0 pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $1"; fails=$((fails + 1)); }

"$B" hello --domain $dom --prefix $pre --role echo-test > /dev/null 2>&1 &
hp=$!
out=$("$B" echo hello --count 1 --timeout 20 --domain $dom --prefix $pre 2>/dev/null)
kill $hp; wait $hp 2>/dev/null
echo "$out" | grep -q 'role: "echo-test"' && ok || bad "echo shows the hello sample: $out"
err=$("$B" echo nosuch --domain $dom --prefix $pre 2>&1); code=$?
[ $code -eq 2 ] && echo "$err" | grep -q "topic: unknown 'nosuch'" && ok || bad "echo unknown topic: $err"

"$B" pong --domain $dom --prefix $pre --timeout 60 > /dev/null 2>&1 &
pp=$!
out=$("$B" ping --domain $dom --prefix $pre --count 200 --warmup 20)
wait $pp
[ "$(echo "$out" | grep -c '^rtt_median_us: [0-9.]*$')" = 2 ] && ok || bad "ping median lines: $out"
[ "$(echo "$out" | grep -c '^rtt_p99_us: [0-9.]*$')" = 2 ] && ok || bad "ping p99 lines: $out"
echo "$out" | grep -q '^payload_bytes: 64$' && ok || bad "ping 64 B payload: $out"
echo "$out" | grep -q '^payload_bytes: 65536$' && ok || bad "ping 64 KB payload: $out"

out=$("$B" throughput --domain $dom --prefix $pre --count 50)
code=$?
[ $code -eq 0 ] && ok || bad "throughput exit $code"
echo "$out" | grep -q '^messages: 50 of 50 received, 0 rejected$' && ok || bad "throughput count: $out"
echo "$out" | grep -Eq '^MB_per_s: [0-9.]+$' && ok || bad "throughput MB/s: $out"

echo "$pass passed, $fails failed"
[ $fails -eq 0 ]
