#!/usr/bin/env bash
# DDS Security end to end, with credentials made by deploy/pki.sh:
#   1. a launcher run with --secure trains (learner, monitor, 2 sims, each
#      with its role's identity);
#   2. outsiders - a participant without credentials and one whose identity
#      another CA signed - receive 0 samples of a live secure publisher,
#      and nothing they publish reaches a secure reader (which does receive
#      a secure sample published after theirs);
#   3. a sim identity that creates a `weights` writer is refused (an error
#      with the permissions named), while the learner's may;
#   4. an expired certificate is refused, with Cyclone's log line
#      "certificate has expired" and gamatr's message naming --secure;
#   5. a credentials directory with a file missing exits 2 naming it.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
B="$BIN/gamatr-bus"
. "$here/tests/launcher_run.sh"
launcher_run security 20
pass=0 failed=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; failed=$((failed + 1)); }
"$here/deploy/pki.sh" "$work/pki" --bin "$BIN" > /dev/null || fail "pki.sh"
"$here/deploy/pki.sh" "$work/other" --bin "$BIN" > /dev/null || fail "pki.sh (other CA)"
"$here/deploy/pki.sh" "$work/expired" --bin "$BIN" --expired sim > /dev/null || fail "pki.sh --expired"
pki="$work/pki"
dom=$(( 10 + ($$ + 31) % 200 ))
pre="sec$$"

# 1. A secure run trains.
launch_small "$dom" --secure "$pki"
wait_iteration 3
grep -q "DDS Security ($pki)" "$work/launch.out" && ok || bad "launcher did not report security"
kill -TERM "$launch_pid"; wait "$launch_pid" 2>/dev/null; launch_pid=""
grep -q "^gamatr-launch: stopped" "$work/launch.out" || grep -q "^gamatr-launch: completed" "$work/launch.out" || bad "launcher end: $(tail -n 2 "$work/launch.out")"
ok

# 2a. Outsiders read nothing of a live secure publisher.
dom2=$(( (dom + 7) % 200 + 10 ))
"$B" hello --domain $dom2 --prefix $pre --secure "$pki/learner" --role secure-learner > /dev/null 2>&1 &
hello_pid=$!
inside=$("$B" echo hello --domain $dom2 --prefix $pre --secure "$pki/monitor" --count 1 --timeout 20 2>&1 | tail -n 1)
[[ $inside == "echo: 1 samples, 0 rejected" ]] && ok || bad "secure reader: $inside"
plain=$("$B" echo hello --domain $dom2 --prefix $pre --timeout 6 2>&1 | tail -n 1)
[[ $plain == "echo: 0 samples, 0 rejected" ]] && ok || bad "reader without credentials: $plain"
other=$("$B" echo hello --domain $dom2 --prefix $pre --secure "$work/other/monitor" --timeout 6 2>&1 | tail -n 1)
[[ $other == "echo: 0 samples, 0 rejected" ]] && ok || bad "reader of another CA: $other"
kill $hello_pid 2>/dev/null; wait $hello_pid 2>/dev/null

# 2b. Nothing outsiders publish is received; a secure sample after theirs is.
"$B" echo metrics --domain $dom2 --prefix $pre --secure "$pki/monitor" --count 3 --timeout 25 > "$work/echo.out" 2>&1 &
echo_pid=$!
sleep 2
"$B" publish metrics --domain $dom2 --prefix $pre --key plain --text 'source: "plain" name: "m"' --linger 4 > /dev/null 2>&1
"$B" publish metrics --domain $dom2 --prefix $pre --secure "$work/other/sim" --key other --text 'source: "other" name: "m"' --linger 4 > /dev/null 2>&1
"$B" publish metrics --domain $dom2 --prefix $pre --secure "$pki/sim" --key inside --wait-readers 1 --text 'source: "inside" name: "m"' --linger 2 > /dev/null 2>&1 || bad "secure publish"
wait $echo_pid
grep -q "key=inside" "$work/echo.out" && ok || bad "secure sample not received: $(cat "$work/echo.out")"
grep -qE "key=(plain|other)" "$work/echo.out" && bad "an outsider's sample was received: $(cat "$work/echo.out")" || ok
grep -q "^echo: 1 samples, 0 rejected" "$work/echo.out" && ok || bad "secure reader count: $(tail -n 1 "$work/echo.out")"

# 3. Only the learner may publish weights.
out=$("$B" publish weights --domain $dom2 --prefix $pre --secure "$pki/sim" --text 'run: "x"' 2>&1); code=$?
[[ $code -ne 0 && $out == *"writer weights: not allowed by the permissions of this identity"* ]] && ok || bad "sim weights writer: $code $out"
out=$("$B" publish weights --domain $dom2 --prefix $pre --secure "$pki/learner" --text 'run: "x"' 2>&1) && ok || bad "learner weights writer: $out"

# 4. An expired certificate.
out=$("$B" echo hello --domain $dom2 --prefix $pre --secure "$work/expired/sim" --timeout 2 2>&1); code=$?
[[ $code -ne 0 && $out == *"certificate has expired"* && $out == *"cannot create participant"*"secure $work/expired/sim"* ]] && ok || bad "expired certificate: $code $out"
out=$("$BIN/gamatr-sim" --domain $dom2 --prefix $pre --secure "$work/expired/sim" 2>&1); code=$?
[[ $code -ne 0 && $out == *"certificate has expired"* ]] && ok || bad "sim with an expired certificate: $code $out"

# 5. A credentials directory with a file missing.
cp -r "$pki/sim" "$work/broken"; rm "$work/broken/permissions.p7s"
out=$("$BIN/gamatr-sim" --domain $dom2 --prefix $pre --secure "$work/broken" 2>&1); code=$?
[[ $code -eq 2 && $out == *"secure: $work/broken/permissions.p7s: missing"* ]] && ok || bad "missing file: $code $out"

echo "security: $pass passed, $failed failed"
[[ $failed -eq 0 ]]
