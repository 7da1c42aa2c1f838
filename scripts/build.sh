#!/usr/bin/env bash
# Configures and builds the default (x86-64-v3, Release) tree in build/.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${PERNAV_BUILD_JOBS:-$(nproc)}
[ -f build/build.ninja ] || cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$jobs"
