#!/usr/bin/env bash
# Every test: install what is missing (with the test-only tools), build (g++ in
# build/, and the runner with clang++ 14 in build-clang/ for the test
# ci_manifest_clang_golden), run CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --tests
bash scripts/npm-ci.sh
bash scripts/build.sh
# Built here rather than inside CTest, where it would share the cores with
# other tests; the test rebuilds it if the sources changed since (a no-op here).
bash scripts/clang-ci.sh --build-only ||
  echo "test.sh: the clang++ 14 build failed; the test ci_manifest_clang_golden says why" >&2
cd build
ctest --output-on-failure -j "$(nproc)" --timeout 1500 "$@"
