#!/usr/bin/env bash
# Configures and builds saic (Release) into ${SAIC_BUILD_DIR:-build}. Extra args go to cmake.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SAIC_BUILD_DIR:-$root/build}
jobs=${SAIC_JOBS:-$(nproc)}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j "$jobs"
