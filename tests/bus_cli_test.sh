#!/usr/bin/env bash
# End-to-end checks of gamatr-bus: echo prints live samples, ping / pong and
# throughput print their result lines. Each run uses its own domain/prefix.
set -u
B="${GAMATR_BIN:?}/gamatr-bus"
dom=$(( ($$ % 150) + 40 ))
pre="cli$$"
fails=0 pass=0 topics_seen=0
TMPDIR_ECHO=$(mktemp -d)
trap 'rm -rf "$TMPDIR_ECHO"' EXIT
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $1"; fails=$((fails + 1)); }

"$B" hello --domain $dom --prefix $pre --role echo-test > /dev/null 2>&1 &
hp=$!
out=$("$B" echo hello --count 1 --timeout 20 --domain $dom --prefix $pre 2>/dev/null)
kill $hp; wait $hp 2>/dev/null
echo "$out" | grep -q 'role: "echo-test"' && ok || bad "echo shows the hello sample: $out"
err=$("$B" echo nosuch --domain $dom --prefix $pre 2>&1); code=$?
[ $code -eq 2 ] && echo "$err" | grep -q "topic: unknown 'nosuch'" && ok || bad "echo unknown topic: $err"

# Every topic of the table: a sample published with `publish` is printed by
# `echo` with its schema's fields. A new schema needs a line here.
while read -r name qos schema writers; do
  case $schema in
    gamatr.msg.PairingBroadcast|gamatr.msg.PolicyWeights|gamatr.msg.Control|gamatr.msg.EpisodeTrace)
      text="run: \"echo-$name\""; want="run: \"echo-$name\"" ;;
    gamatr.msg.TrajectorySegment)  # one step of one env, 1 GU, 1 feature
      text="run: \"echo-$name\" num_steps: 1 num_envs: 1 num_gus: 1 obs_dim: 1 env_ids: 7 obs: 0.5
        vel: [0, 0, 0] pairing: \"\\001\" allowed: \"\\001\" count_lo: \"\\001\\000\" count_hi: \"\\001\\000\"
        power: \"\\000\" bandwidth: \"\\000\" logp: 0 reward: 1 mean_rate: 1 std_rate: 0 done: \"\\000\""
      want="run: \"echo-$name\"" ;;
    gamatr.msg.Metric) text="source: \"echo-$name\" name: \"m\""; want="source: \"echo-$name\"" ;;
    gamatr.msg.Hello) text="role: \"echo-$name\" instance: \"i\""; want="role: \"echo-$name\"" ;;
    gamatr.msg.Probe) text="sequence: 4242"; want="sequence: 4242" ;;
    *) bad "no sample text for schema $schema of topic $name"; continue ;;
  esac
  "$B" echo "$name" --count 1 --timeout 20 --domain $dom --prefix $pre > "$TMPDIR_ECHO/$name.out" 2>&1 &
  ep=$!
  "$B" publish "$name" --text "$text" --key k1 --wait-readers 1 --linger 1 \
    --domain $dom --prefix $pre > /dev/null 2>&1 || bad "publish $name"
  wait $ep
  grep -q "^\[$name\] key=k1 .*$want" "$TMPDIR_ECHO/$name.out" && ok || bad "echo $name ($qos, $schema): $(cat "$TMPDIR_ECHO/$name.out")"
  topics_seen=$((topics_seen + 1))
done < <("$B" topics)
[ "$topics_seen" -ge 10 ] && ok || bad "topics listed: $topics_seen"
[ "$("$B" topics | awk '$4 == "learner" { print $1 }' | tr '\n' ' ')" = "weights control " ] && ok || bad "learner-only topics: $("$B" topics)"
err=$("$B" publish control --text "bogus_field: 1" --domain $dom --prefix $pre 2>&1); code=$?
[ $code -eq 2 ] && echo "$err" | grep -q "^gamatr-bus: error: --text: not a gamatr.msg.Control" && ok || bad "publish bad text: $code $err"

"$B" pong --domain $dom --prefix $pre --timeout 60 > /dev/null 2>&1 &
pp=$!
out=$("$B" ping --domain $dom --prefix $pre --count 200 --warmup 20)
wait $pp
[ "$(echo "$out" | grep -c '^rtt_median_us: [0-9.]*$')" = 2 ] && ok || bad "ping median lines: $out"
[ "$(echo "$out" | grep -c '^rtt_p99_us: [0-9.]*$')" = 2 ] && ok || bad "ping p99 lines: $out"
echo "$out" | grep -q '^payload_bytes: 64$' && ok || bad "ping 64 B payload: $out"
echo "$out" | grep -q '^payload_bytes: 65536$' && ok || bad "ping 64 KB payload: $out"
# Listener mode on both sides, and each side's mode against the other's.
for modes in "--listener --listener" "--listener -" "- --listener"; do
  read -r pm gm <<< "$modes"
  [[ $pm == - ]] && pm=""
  [[ $gm == - ]] && gm=""
  "$B" pong --domain $dom --prefix $pre --timeout 60 $pm > /dev/null 2>&1 &
  pp=$!
  out=$("$B" ping --domain $dom --prefix $pre --count 200 --warmup 20 $gm); code=$?
  wait $pp; pcode=$?
  [ $code -eq 0 ] && [ $pcode -eq 0 ] && [ "$(echo "$out" | grep -c '^samples: 200$')" = 2 ] &&
    ok || bad "ping ($gm) / pong ($pm): exit $code / $pcode: $out"
done

out=$("$B" throughput --domain $dom --prefix $pre --count 50)
code=$?
[ $code -eq 0 ] && ok || bad "throughput exit $code"
echo "$out" | grep -q '^messages: 50 of 50 received, 0 rejected$' && ok || bad "throughput count: $out"
echo "$out" | grep -Eq '^MB_per_s: [0-9.]+$' && ok || bad "throughput MB/s: $out"

echo "$pass passed, $fails failed"
[ $fails -eq 0 ]
