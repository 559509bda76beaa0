#!/usr/bin/env bash
# Sets up, builds (Release, warnings as errors) and runs the whole ctest suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/tools/setup.sh"
"$root/tools/build.sh" -DSAIC_WERROR=ON -DSAIC_BUILD_TESTS=ON -DSAIC_BUILD_BENCH=ON
cd "${SAIC_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j "${SAIC_JOBS:-$(nproc)}" "$@"
