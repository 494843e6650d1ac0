#!/usr/bin/env bash
# Installs the Debian 12 packages gamatr needs to build, test and run.
# Idempotent: packages already present are skipped; safe to run repeatedly.
# Usage: scripts/install-deps.sh [--runtime]   (--runtime: only what the
# binaries need at run time, for slim container images)
set -euo pipefail

BUILD_PKGS=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libeigen3-dev libtorch-dev libopenblas0-serial
  cyclonedds-dev cyclonedds-tools
  libprotobuf-dev protobuf-compiler
  libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev
  nlohmann-json3-dev libyaml-cpp-dev libcli11-dev
  libsqlite3-dev sqlite3 libzstd-dev libxxhash-dev gnuplot-nox chromium libcpp-httplib-dev
  prometheus-cpp-dev libjs-chart.js prometheus curl jq
  procps iproute2 nftables openssl
  clang libclang-rt-14-dev
  python3-dev pybind11-dev python3-numpy python3-pytest
)
RUNTIME_PKGS=(
  libtorch1.13 libopenblas0-serial libddsc0debian libprotobuf32 libspdlog1.10 libfmt9
  libyaml-cpp0.7 libsqlite3-0 libzstd1 libxxhash0 libcpp-httplib0.11 libprometheus-cpp-core1.0 gnuplot-nox cyclonedds-tools procps
)

pkgs=("${BUILD_PKGS[@]}")
if [[ "${1:-}" == "--runtime" ]]; then pkgs=("${RUNTIME_PKGS[@]}"); fi

missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#pkgs[@]} packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
