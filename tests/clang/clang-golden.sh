#!/usr/bin/env bash
# The ci manifest with the runner built by Debian's clang++ 14 from this source
# tree (scripts/clang-ci.sh --build-only: a no-op when that build is up to
# date), checked against the committed golden file; where it differs, names the
# first artifact that differs and its first file that differs from the g++
# run's (test ci_manifest_run).
#   clang-golden.sh CLANG_BUILD_DIR MANIFEST RUN_DIR GXX_RUN_DIR FIRST_DIFFERENCE
set -euo pipefail
[ $# -eq 5 ] || { echo "usage: clang-golden.sh CLANG_BUILD_DIR MANIFEST RUN_DIR GXX_RUN_DIR FIRST_DIFFERENCE" >&2; exit 2; }
build=$1 manifest=$2 run=$3 gxx_run=$4 first_difference=$5
source_dir=$(cd "$(dirname "$0")/../.." && pwd)

for tool in clang-14 clang++-14; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "MISSING TEST TOOL: $tool (looked for it on PATH=$PATH)." >&2
    echo "  Install it with \`bash scripts/install-deps.sh --tests\` (Debian package clang-14); no reconfigure needed." >&2
    exit 1
  fi
done

mkdir -p "$(dirname "$run")"
if ! bash "$source_dir/scripts/clang-ci.sh" --build-only --build-dir "$build" >"$run.build.log" 2>&1; then
  cat "$run.build.log" >&2
  echo "FAIL: the clang++ 14 build in $build failed (log above, and in $run.build.log)" >&2
  exit 1
fi
tail -n 1 "$run.build.log"
runner=$build/runner/runner
"$runner" --version | sed -n 's/^compiler: /clang runner: /p'
if ! "$runner" --version | grep -q '^compiler: Clang 14\.'; then
  echo "FAIL: $runner is not a clang++ 14 build:" >&2
  "$runner" --version >&2
  exit 1
fi

rm -rf "$run"
"$runner" run "$manifest" --out "$run" --plain --quiet
code=0
"$runner" golden "$manifest" --out "$run" || code=$?
[ "$code" -ne 0 ] || exit 0
golden=$(dirname "$manifest")/$(basename "$manifest" .toml).golden.json
"$first_difference" "$run" "$gxx_run" "$golden" || true
exit 1
