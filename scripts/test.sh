#!/usr/bin/env bash
# Every test: install what is missing (with the test-only tools), build, run CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --tests
bash scripts/npm-ci.sh
bash scripts/build.sh
cd build
ctest --output-on-failure -j "$(nproc)" --timeout 1500 "$@"
