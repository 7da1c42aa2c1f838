#!/usr/bin/env bash
# The main job: install what is missing, build, run. Extra arguments go to the runner.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/npm-ci.sh
bash scripts/build.sh
if [ $# -gt 0 ]; then
  exec ./build/runner/runner "$@"
fi
exec ./build/runner/runner sim --scene living_room --episodes 3 --seed 1 --human-mode 1 --out out/sim
