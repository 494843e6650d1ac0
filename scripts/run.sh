#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs it.
# Until the distributed services land this is an in-process rollout of the
# paper-2x8 scenario with the built-in policies (the floor for learners).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
for policy in random nearest; do
  build/bin/gamatr-env rollout --scenario paper-2x8 --policy "$policy" \
    --episodes "${GAMATR_EPISODES:-10}" --seed "${GAMATR_SEED:-1}" "$@"
done
