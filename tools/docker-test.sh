#!/usr/bin/env bash
# The container tests (ctest label docker, tests/docker/): sets the build folder's
# SAIC_DOCKER_TESTS option (they are opt-in), builds what changed (unless --no-build), and runs
# them; extra arguments go to ctest (e.g. -R docker_equivalence, -V).
#   tools/docker-test.sh [--no-build] [CTEST ARGS...]
# The first run builds the Debian base image by debootstrap (a few minutes, from Debian's
# mirror); later runs find it cached (/var/cache/saic-docker) and take about a minute in all.
# Each test skips (exit 77) where `docker info` fails. Needs root (debootstrap, docker).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SAIC_BUILD_DIR:-$root/build}
do_build=1
if [[ ${1:-} == --no-build ]]; then do_build=0; shift; fi
if ((do_build)); then
  "$root/tools/build.sh" -DSAIC_DOCKER_TESTS=ON
else
  cmake -S "$root" -B "$build" -DSAIC_DOCKER_TESTS=ON >/dev/null
fi
cd "$build"
start=$(date +%s)
rc=0
ctest -L docker --output-on-failure "$@" || rc=$?
echo "docker-test: $(( $(date +%s) - start )) s"
exit "$rc"
