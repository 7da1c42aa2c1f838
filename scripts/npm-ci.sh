#!/usr/bin/env bash
# Installs the Node.js tools (report rendering, the official MCAP check) from
# their committed lockfiles; skipped where node_modules is newer than the lockfile.
set -euo pipefail
cd "$(dirname "$0")/.."
for lock in $(git ls-files '*package-lock.json'); do
  dir=$(dirname "$lock")
  if [ ! -d "$dir/node_modules" ] || [ "$lock" -nt "$dir/node_modules" ]; then
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error && touch node_modules)
  fi
done
