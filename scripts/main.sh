#!/usr/bin/env bash
# The main job: install what is missing, build, and run the quick manifest
# (every stage and configuration of the paper at a reduced scale, about 4
# minutes on 2 cores after a 9-minute build), which ends with runs/quick/report/index.html.
# Extra arguments replace the runner's arguments.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/npm-ci.sh
bash scripts/build.sh
if [ $# -gt 0 ]; then
  exec ./build/runner/runner "$@"
fi
exec ./build/runner/runner run experiments/quick.toml --out runs/quick
