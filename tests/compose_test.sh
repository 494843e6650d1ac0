#!/usr/bin/env bash
# The compose test: builds a runtime image (the binaries built here plus the
# runtime packages), brings the process set up with docker-compose over
# podman's Docker API (`--scale sim=4`, paper-2x8: two workers) on host
# networking, waits for two policy versions, and tears it down.
# GAMATR_COMPOSE_IMAGE=name runs an image already built instead (e.g. one
# from deploy/Dockerfile). See docs/deploy.md. Needs root (installs podman
# if missing).
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
BIN="${GAMATR_BIN:-$here/build/bin}"
log() { echo "compose_test: $*"; }
fail() { log "FAIL: $*"; [[ -n ${DOCKER_HOST:-} ]] && docker-compose -f "$here/deploy/docker-compose.yml" -p "$project" logs --tail 20 2>/dev/null; exit 1; }

# 1. Host set-up (idempotent).
need=()
for p in podman runc debootstrap docker-compose uidmap; do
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
data=$(mktemp -d /tmp/gamatr-compose-data-XXXX)
ctx=$(mktemp -d /tmp/gamatr-compose-ctx-XXXX)
cleanup() {
  docker-compose -f "$here/deploy/docker-compose.yml" -p "$project" down -t 20 >/dev/null 2>&1
  kill "$svc" 2>/dev/null; wait "$svc" 2>/dev/null
  rm -rf "$ctx" "$data" "$sock"
}
trap cleanup EXIT
for i in $(seq 50); do [[ -S $sock ]] && break; sleep 0.2; done

# 4. The runtime image from the binaries built here.
mkdir -p "$ctx/build/bin" "$ctx/scripts"
cp "$BIN"/gamatr-learner "$BIN"/gamatr-sim "$BIN"/gamatr-bus "$ctx/build/bin/"
cp "$here/scripts/install-deps.sh" "$ctx/scripts/"
cp -r "$here/deploy" "$ctx/deploy"
export GAMATR_CONTEXT="$ctx" GAMATR_DOCKERFILE=deploy/Dockerfile.runtime \
       GAMATR_IMAGE=localhost/gamatr-runtime:test BASE=localhost/debian:bookworm \
       GAMATR_DATA="$data" GAMATR_DOMAIN=$(( ($$ % 100) + 120 )) GAMATR_PREFIX="cmp$$" \
       GAMATR_ITERATIONS=50 GAMATR_ENVS=2 \
       GAMATR_SETS="--min-workers 2 --set T_max=40 --set train.actor_hidden=32 --set train.critic_hidden=32 --set train.embed=16"
t0=$SECONDS
if [[ -n ${GAMATR_COMPOSE_IMAGE:-} ]]; then
  podman image exists "$GAMATR_COMPOSE_IMAGE" || fail "no image $GAMATR_COMPOSE_IMAGE"
  export GAMATR_IMAGE="$GAMATR_COMPOSE_IMAGE"
  log "using the image $GAMATR_IMAGE"
else
  docker-compose -f "$here/deploy/docker-compose.yml" -p "$project" build >/tmp/gamatr-compose-build-$$.log 2>&1 \
    || { tail -20 /tmp/gamatr-compose-build-$$.log; fail "image build"; }
  log "image built in $((SECONDS - t0)) s"
fi

# 5. Up with four sims: two workers of M = 2.
docker-compose -f "$here/deploy/docker-compose.yml" -p "$project" up -d --scale sim=4 >/dev/null 2>&1 || fail "up"
deadline=$((SECONDS + 180))
until docker-compose -f "$here/deploy/docker-compose.yml" -p "$project" logs learner 2>/dev/null | grep -q 'iter 2/.*version 2  groups 2'; do
  ((SECONDS < deadline)) || fail "no policy version 2 within 180 s"
  sleep 1
done
logs=$(docker-compose -f "$here/deploy/docker-compose.yml" -p "$project" logs learner 2>/dev/null)
echo "$logs" | grep -E 'iter [12]/' | sed 's/^/  /'
echo "$logs" | grep -q 'worker 1 agent 1' || fail "the four sims did not form two workers"
running=$(docker-compose -f "$here/deploy/docker-compose.yml" -p "$project" ps 2>/dev/null | grep -c ' Up')
log "$running containers up"
docker-compose -f "$here/deploy/docker-compose.yml" -p "$project" down -t 20 >/dev/null 2>&1 || fail "down"
[[ -s $data/checkpoint.pt ]] || fail "no checkpoint written at shutdown"
log "PASS (two policy versions, two workers, checkpoint at shutdown) in $((SECONDS - t0)) s"
