#!/usr/bin/env bash
# Builds the runner with Debian's clang++ 14 (package clang-14) in its own tree
# and checks the ci manifest's golden file with that build:
#   scripts/clang-ci.sh [--build-only] [--build-dir DIR] [RUN_DIR]
# DIR defaults to build-clang, RUN_DIR to DIR/ci-run. Exit 0 when every
# artifact matches experiments/ci.golden.json; otherwise `runner golden` names
# each artifact that differs. --build-only configures and builds, no more (what
# scripts/test.sh does before CTest; the test ci_manifest_clang_golden runs it).
# ccache is the compiler launcher where it is installed, none elsewhere;
# PERNAV_CLANG_LAUNCHER=CMD overrides that. PERNAV_BUILD_JOBS: parallel jobs.
set -euo pipefail
cd "$(dirname "$0")/.."
build_only=0 dir=build-clang run=""
while [ $# -gt 0 ]; do
  case "$1" in
    --build-only) build_only=1 ;;
    --build-dir) dir=$2; shift ;;
    -*) echo "usage: clang-ci.sh [--build-only] [--build-dir DIR] [RUN_DIR]" >&2; exit 2 ;;
    *) run=$1 ;;
  esac
  shift
done
run=${run:-$dir/ci-run}

for tool in clang-14 clang++-14; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "clang-ci: $tool not found: install it with \`bash scripts/install-deps.sh --tests\` (Debian package clang-14)" >&2
    exit 1
  fi
done
if [ -n "${PERNAV_CLANG_LAUNCHER+set}" ]; then
  launcher=$PERNAV_CLANG_LAUNCHER
elif command -v ccache >/dev/null 2>&1; then
  launcher=ccache
else
  launcher=""
fi

# Configured every time (a no-op when nothing changed), so that the launcher
# follows what is installed now.
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_C_COMPILER="$(command -v clang-14)" -DCMAKE_CXX_COMPILER="$(command -v clang++-14)" \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" -DCMAKE_C_COMPILER_LAUNCHER="$launcher" \
  -DPERNAV_BUILD_TESTS=OFF -DPERNAV_BUILD_BENCH=OFF -DPERNAV_BUILD_PYTHON=OFF
cmake --build "$dir" -j "${PERNAV_BUILD_JOBS:-${JOBS:-$(nproc)}}" --target runner
[ "$build_only" -eq 0 ] || exit 0
rm -rf "$run"
"$dir/runner/runner" run experiments/ci.toml --out "$run" --plain --quiet
"$dir/runner/runner" golden experiments/ci.toml --out "$run"
