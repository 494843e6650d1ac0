#!/usr/bin/env bash
# The main job: installs what is missing, builds, and trains ga-matr on
# paper-2x8 over DDS with every service a separate process on localhost
# (deploy/gamatr-launch: one learner, 2 workers x 2 sims). Arguments are
# passed to the launcher (e.g. --iterations 100 --workers 4).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
exec deploy/gamatr-launch --algo ga-matr --scenario paper-2x8 "$@"
