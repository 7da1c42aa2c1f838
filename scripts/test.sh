#!/usr/bin/env bash
# Every test: install what is missing (with the test-only tools), build, run CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --tests
# Node.js checks (official MCAP implementation, report rendering) install from
# their lockfiles; `npm ci` is skipped when node_modules is newer than the lockfile.
for lock in $(git ls-files '*package-lock.json'); do
  dir=$(dirname "$lock")
  if [ ! -d "$dir/node_modules" ] || [ "$lock" -nt "$dir/node_modules" ]; then
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error && touch node_modules)
  fi
done
bash scripts/build.sh
cd build
ctest --output-on-failure -j "$(nproc)" --timeout 1500 "$@"
