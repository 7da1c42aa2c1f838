#!/usr/bin/env bash
# Rewrites the generated parts of the documentation (the manifest key table in
# runner/README.md) from the built runner. A test fails when they differ.
set -euo pipefail
cd "$(dirname "$0")/.."
runner=${1:-build/runner/runner}
readme=runner/README.md
table=$("$runner" keys)
awk -v table="$table" '
  /<!-- keys:begin -->/ { print; print table; skip = 1; next }
  /<!-- keys:end -->/ { skip = 0 }
  !skip { print }' "$readme" > "$readme.tmp"
mv "$readme.tmp" "$readme"
