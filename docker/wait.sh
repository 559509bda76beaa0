#!/usr/bin/env bash
# Waits until the coordinator of a Compose project of docker/compose.yaml has exited for good
# (not while Docker restarts it), then until the other services have ended, prints every
# service's exit code and restart count, and exits with the coordinator's exit code (0: the
# result is written and everyone acknowledged the end of the run). For runs that ride out
# crashes: `up --exit-code-from coordinator` stops every container as soon as one exits, a
# restart policy notwithstanding.
#   docker compose -p saic -f docker/compose.yaml up -d
#   docker/wait.sh [-p saic] [--timeout-s 0]
# -p: the project (default $COMPOSE_PROJECT_NAME, else "docker", Compose's default for a file in
# docker/). --timeout-s S: give up after S seconds (exit 124), 0 = never. Exit 1 when the project
# has no coordinator container.
set -euo pipefail
project=${COMPOSE_PROJECT_NAME:-docker} timeout_s=0
while (($#)); do
  case $1 in
    -p | --project-name) project=$2; shift 2 ;;
    --timeout-s) timeout_s=$2; shift 2 ;;
    -h | --help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "wait.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
id() {  # id SERVICE: the service's container in the project
  docker ps -aq --filter "label=com.docker.compose.project=$project" \
    --filter "label=com.docker.compose.service=$1" | head -1
}
state() { docker inspect -f '{{.State.Status}}' "$1" 2>/dev/null || echo gone; }
coordinator=$(id coordinator)
[[ -n $coordinator ]] || { echo "wait.sh: project $project has no coordinator container" >&2; exit 1; }
start=$SECONDS
# expired: the time is up (a message and 124 then).
expired() { ((timeout_s > 0 && SECONDS - start >= timeout_s)); }
# Exited for good: Docker puts a container that its policy restarts into "restarting" at once.
until [[ $(state "$coordinator") =~ ^(exited|dead|gone)$ ]]; do
  expired && { echo "wait.sh: the coordinator of $project still runs after $timeout_s s" >&2; exit 124; }
  sleep 0.5
done
# The others end on their own within seconds (saic-entry's SAIC_HOLD_FOR) or after a failure.
for _ in $(seq 1 60); do
  busy=0
  for c in $(docker ps -aq --filter "label=com.docker.compose.project=$project"); do
    [[ $(state "$c") =~ ^(running|restarting)$ ]] &&
      [[ $(docker inspect -f '{{index .Config.Labels "com.docker.compose.service"}}' "$c") != ctl ]] &&
      busy=1
  done
  ((busy)) || break
  sleep 0.5
done
for s in environment channel agent-1 agent-2 coordinator; do
  c=$(id "$s")
  [[ -n $c ]] || continue
  docker inspect -f "$s: {{.State.Status}}, exit code {{.State.ExitCode}}, restarted {{.RestartCount}} times" "$c"
done
exit "$(docker inspect -f '{{.State.ExitCode}}' "$coordinator")"
