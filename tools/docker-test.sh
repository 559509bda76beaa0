#!/usr/bin/env bash
# The container tests (ctest label docker, tests/docker/): sets the build folder's
# SAIC_DOCKER_TESTS option (they are opt-in), builds what changed (unless --no-build), and runs
# them; extra arguments go to ctest (e.g. -R docker_equivalence, -V).
#   tools/docker-test.sh [--no-build] [CTEST ARGS...]
# The first run builds the Debian base image by debootstrap (a few minutes, from Debian's
# mirror); later runs find it cached (/var/cache/saic-docker) and take about a minute in all.
# Each test skips (exit 77) where `docker info` fails. Needs root (debootstrap, docker).
# The tests' Compose projects are named SAIC_DOCKER_PREFIX<8 hex digits>; unless the caller set
# SAIC_DOCKER_PREFIX, this run picks a prefix of its own (saicd<4 hex digits>) and, when it
# ends (failed, interrupted or not), removes every container and network of its projects that
# a test left behind (ctest's timeout kills a test without its cleanup).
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
export SAIC_DOCKER_PREFIX=${SAIC_DOCKER_PREFIX:-saicd$(od -An -N2 -tx2 /dev/urandom | tr -d ' ')}
# sweep: the containers and networks of this run's projects.
sweep() {
  local ids nets
  command -v docker >/dev/null && timeout 20 docker info >/dev/null 2>&1 || return 0
  ids=$(docker ps -a --filter label=com.docker.compose.project --format '{{.Label "com.docker.compose.project"}} {{.ID}}' |
    grep -E "^${SAIC_DOCKER_PREFIX}[0-9a-f]{8} " | cut -d' ' -f2 || true)
  [[ -z $ids ]] || { docker rm -f $ids >/dev/null 2>&1 || true; echo "docker-test: removed $(wc -w <<<"$ids") containers left behind"; }
  nets=$(docker network ls --format '{{.Name}}' | grep -E "^${SAIC_DOCKER_PREFIX}[0-9a-f]{8}_" || true)
  [[ -z $nets ]] || { docker network rm $nets >/dev/null 2>&1 || true; echo "docker-test: removed networks left behind: $nets"; }
}
trap sweep EXIT
trap 'exit 130' INT TERM
start=$(date +%s)
rc=0
ctest -L docker --output-on-failure "$@" || rc=$?
echo "docker-test: $(( $(date +%s) - start )) s (projects ${SAIC_DOCKER_PREFIX}*)"
exit "$rc"
