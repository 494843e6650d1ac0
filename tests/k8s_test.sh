#!/usr/bin/env bash
# The Kubernetes manifests (deploy/k8s) under `podman kube play`, host
# networking, on this machine: the ConfigMaps, the learner with its
# checkpoint claim, the monitor and two sims (podman plays one replica of a
# Deployment, so the test plays sim.yaml twice under two names: one worker
# of M = 2). It trains a few iterations, checks the checkpoint in the
# claim's volume and the monitor's /metrics, then tears everything down.
# The manifests are used as they are except for what a one-machine test
# must change: hostNetwork, the loopback Cyclone config, the image built
# from this build's binaries, a short run. Also checks that configmap.yaml
# is what make-configmap.sh writes. Needs root and podman (installed if
# missing); GAMATR_K8S_IMAGE=name uses an image already built.
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
BIN="${GAMATR_BIN:-$here/build/bin}"
k8s="$here/deploy/k8s"
log() { echo "k8s_test: $*"; }
work=$(mktemp -d /tmp/gamatr-k8s-XXXX)
tag="k8s$$"
# Container names: <deployment>-pod-0-<container>.
ctr() { case $1 in sim-*) echo "$tag-$1-pod-0-sim" ;; *) echo "$tag-$1-pod-0-$1" ;; esac; }
fail() { log "FAIL: $*"; for p in learner monitor sim-a sim-b; do podman logs "$(ctr $p)" 2>&1 | tail -n 5 | sed "s/^/  $p: /"; done; exit 1; }
cleanup() {
  for f in "$work"/play-*.yaml; do [[ -f $f ]] && podman kube down "$f" > /dev/null 2>&1; done
  podman volume rm -f "$tag-checkpoints" "$tag-monitor-db" > /dev/null 2>&1
  [[ -z ${GAMATR_K8S_IMAGE:-} ]] && podman rmi -f "localhost/gamatr-runtime:$tag" > /dev/null 2>&1
  [[ -z ${KEEP:-} ]] && rm -rf "$work"
}
trap cleanup EXIT

# 1. The generated ConfigMap is current.
diff <("$k8s/make-configmap.sh") "$k8s/configmap.yaml" > /dev/null || fail "deploy/k8s/configmap.yaml is stale (run deploy/k8s/make-configmap.sh)"

need=()
for p in podman runc catatonit; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p"); done
if ((${#need[@]})); then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" > /dev/null \
    || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" > /dev/null; } \
    || fail "cannot install ${need[*]}"
fi

# 2. The image: the binaries built here on the runtime packages.
image=${GAMATR_K8S_IMAGE:-localhost/gamatr-runtime:$tag}
if [[ -z ${GAMATR_K8S_IMAGE:-} ]]; then
  base=localhost/debian:bookworm
  podman image exists "$base" || fail "no $base image (tests/compose_test.sh builds it with debootstrap)"
  ctx="$work/ctx"; mkdir -p "$ctx/build/bin" "$ctx/scripts"
  cp "$BIN"/gamatr-learner "$BIN"/gamatr-sim "$BIN"/gamatr-monitor "$BIN"/gamatr-bus "$ctx/build/bin/"
  cp "$here/scripts/install-deps.sh" "$ctx/scripts/"; cp -r "$here/deploy" "$ctx/deploy"
  podman build -q -f "$ctx/deploy/Dockerfile.runtime" --build-arg BASE=$base -t "$image" "$ctx" > "$work/build.log" 2>&1 \
    || { tail -n 20 "$work/build.log"; fail "image build"; }
fi

# 3. The manifests for one machine.
dom=$(( 20 + $$ % 180 )) port=$(( 21000 + $$ % 20000 ))
sed -e "s/GAMATR_DOMAIN: \"42\"/GAMATR_DOMAIN: \"$dom\"/" -e "s/GAMATR_PREFIX: \"gamatr\"/GAMATR_PREFIX: \"$tag\"/" \
    -e 's/GAMATR_DDS_CONFIG: ""/GAMATR_DDS_CONFIG: "loopback"/' "$k8s/configmap.yaml" |
  awk -v d="$work" 'BEGIN { RS = "\n---\n" } { f = d "/cm-" NR ".yaml"; print > f; close(f) }'
configmaps="$work/cm-1.yaml,$work/cm-2.yaml"
one_machine() {  # one_machine FILE NAME: host network, this image, no Services
  awk 'BEGIN { RS = "\n---\n"; ORS = "\n---\n" } !/\nkind: Service\n/' "$1" |
    sed -e "s#image: localhost/gamatr-runtime:latest#image: $image#" \
        -e "s#^    spec:#    spec:\n      hostNetwork: true#" \
        -e "s#claimName: gamatr-#claimName: $tag-#" -e "s#^  name: gamatr-checkpoints#  name: $tag-checkpoints#" \
        -e "s#^  name: gamatr-monitor-db#  name: $tag-monitor-db#" \
        -e "s#^  name: \\(learner\\|monitor\\|sim\\)\$#  name: $tag-$2#"
}
one_machine "$k8s/learner.yaml" learner |
  sed -e 's/"300"/"100000"/' -e 's/--min-workers, "2"/--min-workers, "1", --set, T_max=40, --set, train.actor_hidden=32, --set, train.critic_hidden=32, --set, train.embed=16/' \
  > "$work/play-learner.yaml"
# (podman maps no container ports on the host network: the monitor listens
# on the host directly.)
one_machine "$k8s/monitor.yaml" monitor | sed -e '/^          ports:$/d' -e '/containerPort: 8080/d' \
  -e "s/\"8080\"/\"$port\"/; s/port: 8080/port: $port/g" > "$work/play-monitor.yaml"
for s in a b; do one_machine "$k8s/sim.yaml" "sim-$s" | sed 's/--envs, "4"/--envs, "2"/' > "$work/play-sim-$s.yaml"; done

# 4. Play: ConfigMaps passed to every pod.
for p in learner monitor sim-a sim-b; do
  podman kube play --configmap "$configmaps" "$work/play-$p.yaml" > "$work/play-$p.log" 2>&1 \
    || { cat "$work/play-$p.log"; fail "kube play $p"; }
done
log "played learner, monitor, 2 sims (image $image, domain $dom)"
deadline=$((SECONDS + 240))
until podman logs "$(ctr learner)" 2>&1 | grep -qE '^iter 3/'; do
  ((SECONDS < deadline)) || fail "no iteration 3 within 240 s"
  sleep 2
done
podman logs "$(ctr learner)" 2>&1 | grep -E '^iter [123]/' | sed 's/^/  /'
curl -sf "http://127.0.0.1:$port/metrics" | grep -q '^gamatr_iterations_total{' || fail "the monitor's /metrics"
vol=$(podman volume inspect --format '{{.Mountpoint}}' "$tag-checkpoints") || fail "no volume $tag-checkpoints"
deadline=$((SECONDS + 60))
until [[ -s $vol/learner.csv ]]; do ((SECONDS < deadline)) || fail "no learner.csv in the claim's volume"; sleep 1; done
log "trained to iteration 3 under podman kube play; /metrics answers; learner.csv in volume $tag-checkpoints"
echo "k8s: 1 passed, 0 failed"
