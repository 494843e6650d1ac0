#!/usr/bin/env bash
# The compose test: builds a runtime image (the binaries built here plus the
# runtime packages), brings the process set up with docker-compose over
# podman's Docker API (`--scale sim=4`, paper-2x8: two workers, and the
# monitor) on host networking or a bridge network (GAMATR_COMPOSE_FILE),
# waits for two policy versions, kills the
# learner's process (SIGKILL from the host): its container restarts, the
# learner resumes from the checkpoint in the named volume and training goes
# on with the same sims; then it tears the set down. GAMATR_COMPOSE_FAILOVER=1
# brings the failover profile up too (learner-standby): after the kill the
# standby takes over from the checkpoint in the volume (the time from the
# kill is printed) and the learner's container, restarted, stands by.
# GAMATR_COMPOSE_IMAGE=name runs an image already built instead (e.g. one
# from deploy/Dockerfile). See docs/deploy.md. Needs root (installs podman
# if missing).
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
# GAMATR_COMPOSE_FILE: deploy/docker-compose.yml (host networking, the
# loopback config) or deploy/docker-compose.bridge.yml (a podman bridge
# network, the LAN config with unicast peers by service name).
compose="$here/${GAMATR_COMPOSE_FILE:-deploy/docker-compose.yml}"
[[ -f $compose ]] || { echo "compose_test: no compose file $compose"; exit 1; }
# GAMATR_COMPOSE_SECURE=1 adds deploy/docker-compose.secure.yml: DDS
# Security, each service with its role's credentials (deploy/pki.sh).
files=(-f "$compose")
failover=${GAMATR_COMPOSE_FAILOVER:-}
profile=()
[[ -n $failover ]] && profile=(--profile failover)
[[ -n ${GAMATR_COMPOSE_SECURE:-} ]] && files+=(-f "$here/deploy/docker-compose.secure.yml")
BIN="${GAMATR_BIN:-$here/build/bin}"
log() { echo "compose_test: $*"; }
fail() { log "FAIL: $*"; [[ -n ${DOCKER_HOST:-} ]] && docker-compose "${files[@]}" -p "$project" logs --tail 20 2>/dev/null; exit 1; }

# 1. Host set-up (idempotent).
need=()
for p in podman runc debootstrap docker-compose uidmap golang-github-containernetworking-plugin-dnsname; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if ((${#need[@]})); then
  log "installing ${need[*]}"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null \
    || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null; } \
    || fail "cannot install ${need[*]}"
fi
mkdir -p /etc/containers
[[ -f /etc/containers/containers.conf ]] || printf '[containers]\ndefault_ulimits = []\n[engine]\nruntime = "runc"\n' > /etc/containers/containers.conf

# 2. A local Debian 12 base image.
if ! podman image exists localhost/debian:bookworm; then
  log "building the Debian 12 base image with debootstrap"
  # The mirror is this machine's own apt source (deb822 or one-line form).
  mirror=$(awk '/^URIs:/{print $2; exit}' /etc/apt/sources.list.d/*.sources 2>/dev/null)
  [[ -n $mirror ]] || mirror=$(awk '$1 == "deb" {for (i = 2; i <= NF; i++) if ($i ~ /^(https?|file):/) {print $i; exit}}' \
    /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null | head -n 1)
  [[ -n $mirror ]] || fail "no Debian mirror in this machine's apt sources (/etc/apt/sources.list, /etc/apt/sources.list.d/): debootstrap needs one"
  rootfs=$(mktemp -d /tmp/gamatr-rootfs-XXXX)
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >/dev/null || fail "debootstrap from $mirror"
  tar -C "$rootfs" -c . | podman import - localhost/debian:bookworm >/dev/null || fail "podman import"
  rm -rf "$rootfs"
fi

# 3. The Docker API socket.
sock=/tmp/gamatr-podman-$$.sock
podman system service --time=0 "unix://$sock" &
svc=$!
export DOCKER_HOST="unix://$sock"
project="gamatr$$"

ctx=$(mktemp -d /tmp/gamatr-compose-ctx-XXXX)
cleanup() {
  docker-compose "${files[@]}" -p "$project" "${profile[@]}" down -v -t 20 >/dev/null 2>&1
  kill "$svc" 2>/dev/null; wait "$svc" 2>/dev/null
  rm -rf "$ctx" "$sock"
}
trap cleanup EXIT
for i in $(seq 50); do [[ -S $sock ]] && break; sleep 0.2; done

# 4. The runtime image from the binaries built here.
mkdir -p "$ctx/build/bin" "$ctx/scripts"
cp "$BIN"/gamatr-learner "$BIN"/gamatr-sim "$BIN"/gamatr-monitor "$BIN"/gamatr-bus "$ctx/build/bin/"
cp "$here/scripts/install-deps.sh" "$ctx/scripts/"
cp -r "$here/deploy" "$ctx/deploy"
if [[ -n ${GAMATR_COMPOSE_SECURE:-} ]]; then
  "$here/deploy/pki.sh" "$ctx/pki" --bin "$BIN" > /dev/null || fail "pki.sh"
  export GAMATR_PKI="$ctx/pki"
fi
export GAMATR_CONTEXT="$ctx" GAMATR_DOCKERFILE=deploy/Dockerfile.runtime \
       GAMATR_IMAGE=localhost/gamatr-runtime:test BASE=localhost/debian:bookworm \
       GAMATR_DOMAIN=$(( ($$ % 100) + 120 )) GAMATR_PREFIX="cmp$$" \
       GAMATR_ITERATIONS=400 GAMATR_ENVS=2 GAMATR_HTTP_PORT=$(( 20000 + $$ % 20000 )) \
       GAMATR_SETS="--min-workers 2 --set T_max=40 --set train.actor_hidden=32 --set train.critic_hidden=32 --set train.embed=16"
t0=$SECONDS
if [[ -n ${GAMATR_COMPOSE_IMAGE:-} ]]; then
  podman image exists "$GAMATR_COMPOSE_IMAGE" || fail "no image $GAMATR_COMPOSE_IMAGE"
  export GAMATR_IMAGE="$GAMATR_COMPOSE_IMAGE"
  log "using the image $GAMATR_IMAGE"
else
  docker-compose "${files[@]}" -p "$project" build >/tmp/gamatr-compose-build-$$.log 2>&1 \
    || { tail -20 /tmp/gamatr-compose-build-$$.log; fail "image build"; }
  log "image built in $((SECONDS - t0)) s"
fi

# 5. Up with four sims: two workers of M = 2.
docker-compose "${files[@]}" -p "$project" "${profile[@]}" up -d --scale sim=4 >/dev/null 2>&1 || fail "up"
deadline=$((SECONDS + 180))
until docker-compose "${files[@]}" -p "$project" logs learner 2>/dev/null | grep -q 'iter 2/.*version 2  groups 2'; do
  ((SECONDS < deadline)) || fail "no policy version 2 within 180 s"
  sleep 1
done
logs=$(docker-compose "${files[@]}" -p "$project" logs learner 2>/dev/null)
echo "$logs" | grep -E 'iter [12]/' | sed 's/^/  /'
echo "$logs" | grep -q 'worker 1 agent 1' || fail "the four sims did not form two workers"
dc() { docker-compose "${files[@]}" -p "$project" "${profile[@]}" "$@"; }
running=$(dc ps 2>/dev/null | grep -c ' Up')
log "$running containers up"
want=6; [[ -n $failover ]] && want=7
[[ $running -eq $want ]] || fail "expected $want containers (learner${failover:+, learner-standby}, monitor, 4 sims), $running up"
curl -sf "http://127.0.0.1:$GAMATR_HTTP_PORT/metrics" | grep -q '^gamatr_iterations_total{' \
  || fail "the monitor's /metrics has no gamatr_iterations_total"
if [[ -n ${GAMATR_COMPOSE_SECURE:-} ]]; then
  # The run's heartbeats: read with the monitor's credentials, not without.
  seen=$("$BIN/gamatr-bus" echo hello --count 1 --timeout 20 --secure "$GAMATR_PKI/monitor" 2>&1 | grep '^echo:')
  [[ $seen == "echo: 1 samples, 0 rejected" ]] || fail "a secure reader on the host: $seen"
  seen=$("$BIN/gamatr-bus" echo hello --timeout 5 2>&1 | grep '^echo:')
  [[ $seen == "echo: 0 samples, 0 rejected" ]] || fail "a reader without credentials: $seen"
  log "secure: the host reads the run's heartbeats with the monitor's credentials, 0 samples without"
fi

# 6. The learner crashes: SIGKILL of its process from the host.
cid=$(dc ps -q learner 2>/dev/null | head -n 1)
lpid=$(podman inspect --format '{{.State.Pid}}' "$cid")
killed_at=$(dc logs learner 2>/dev/null | grep -E '^.*iter [0-9]+/' | tail -n 1 | sed -E 's/.*iter ([0-9]+)\/.*/\1/')
log "killing the learner (pid $lpid on the host) after iteration $killed_at"
t_kill=$(date +%s.%N)
kill -9 "$lpid"
deadline=$((SECONDS + 120))
# Without a standby the learner's container comes back and resumes. With
# one, a learner resumes: the standby, or the restarted learner if it
# came back before the dead one's lease ran out (a new reader never hears a
# dead writer's latched Hello); the other stands by.
learners=(learner); [[ -n $failover ]] && learners+=(learner-standby)
taker=""
until [[ -n $taker ]]; do
  ((SECONDS < deadline)) || fail "no learner resumed within 120 s of the kill"
  for l in "${learners[@]}"; do
    dc logs "$l" 2>/dev/null | grep -q 'resumed from /data/checkpoint.pt' && { taker=$l; break; }
  done
  [[ -n $taker ]] || sleep 0.1
done
# Progress after the restart: two iterations past the one it resumed at.
resumed=$(dc logs "$taker" 2>/dev/null | grep -oE 'resumed from /data/checkpoint.pt at iteration [0-9]+' | tail -n 1 | grep -oE '[0-9]+$')
target=$((resumed + 2))
until dc logs "$taker" 2>/dev/null | grep -qE "iteration $((resumed)) .* on 2 worker"; do
  ((SECONDS < deadline)) || fail "no iteration on both workers after the resume"
  sleep 0.1
done
# From the kill to that start, by the start's log time (the containers'
# clock is the host's, both UTC).
at=$(dc logs --no-color "$taker" 2>/dev/null | grep -E "iteration $((resumed)) .* on 2 worker" | tail -n 1 |
     sed -E 's/.*\[([0-9-]+ [0-9:.]+)\].*/\1/')
took=$(awk -v a="$(TZ=UTC date -d "$at" +%s.%N)" -v b="$t_kill" 'BEGIN { printf "%.2f", a - b }')
until dc logs "$taker" 2>/dev/null | grep -qE "iter $target/"; do
  ((SECONDS < deadline)) || fail "no iteration $target after the restart"
  sleep 1
done
if [[ -n $failover ]]; then
  other=learner; [[ $taker == learner ]] && other=learner-standby
  dc logs "$other" 2>/dev/null | grep -q 'standing by' || fail "$other is not standing by"
  dc logs "$other" 2>/dev/null | grep -q 'resumed from' && fail "both learners resumed"
  log "failover: $taker resumed at $resumed and started it on both workers $took s after the kill; $other stands by"
fi
restarts=$(podman inspect --format '{{.RestartCount}}' "$cid")
[[ $restarts -ge 1 ]] || fail "learner container restart count $restarts"
for s in $(dc ps -q sim 2>/dev/null); do
  [[ $(podman inspect --format '{{.RestartCount}}' "$s") -eq 0 ]] || fail "a sim container restarted"
done
dc logs "$taker" 2>/dev/null | grep -E 'resumed from|iter '"$target"'/' | sed 's/^/  /'
log "learner killed after iteration >= $killed_at, restarted $restarts time(s), resumed at $resumed; training went on to iteration $target with the same sims"

dc down -t 20 >/dev/null 2>&1 || fail "down"
vol=$(podman volume inspect "${project}_gamatr-data" --format '{{.Mountpoint}}' 2>/dev/null)
[[ -n $vol && -s $vol/checkpoint.pt ]] || fail "no checkpoint in the named volume ($vol)"
[[ -s $vol/monitor.db ]] || fail "no monitor database in the named volume ($vol)"
log "PASS (two policy versions, two workers, monitor, learner crash survived, checkpoint and database in the volume) in $((SECONDS - t0)) s"
