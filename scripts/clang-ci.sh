#!/usr/bin/env bash
# Builds the runner with Debian's clang++ 14 in build-clang/ and checks the ci
# manifest's golden file with that build: `scripts/clang-ci.sh [RUN_DIR]`.
# Exit 0 when every artifact matches experiments/ci.golden.json; otherwise
# `runner golden` names each artifact that differs.
set -euo pipefail
cd "$(dirname "$0")/.."
run=${1:-build-clang/ci-run}
cmake -S . -B build-clang -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_C_COMPILER=/usr/bin/clang-14 -DCMAKE_CXX_COMPILER=/usr/bin/clang++-14 \
  -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache \
  -DPERNAV_BUILD_TESTS=OFF -DPERNAV_BUILD_BENCH=OFF
cmake --build build-clang -j"${JOBS:-2}" --target runner
rm -rf "$run"
build-clang/runner/runner run experiments/ci.toml --out "$run" --plain --quiet
build-clang/runner/runner golden experiments/ci.toml --out "$run"
