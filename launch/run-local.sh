#!/usr/bin/env bash
# Starts the saic processes on this machine over DDS (loopback only: every process uses the
# project's configuration, launch/dds/loopback.xml, multicast off) and runs one experiment: the
# environment, the channel, one agent per agent of the team and the coordinator.
#   launch/run-local.sh --config F [--scheme pac] [--bits 1] [--seed 1] [--episodes K]
#                       [--lanes L] [--agents K] [--domain 7] [--out DIR] [--build DIR]
#                       [--timeout-s 60]
#                       [--rate-set "1 2 3" [--greedy-episodes E]] [--skip NAME] [--progress]
#                       [--dds-config FILE] [--secure DIR]
#                       [--checkpoint-dir DIR [--checkpoint-every N] [--restart]]
#                       [--progress-s S] [--web PORT]
# --checkpoint-dir DIR: a resumable run; every process checkpoints into DIR/<its name>/ every N
# lockstep steps (default 2000), and a process that dies and is started again (by hand, or by
# --restart, which starts any process that exits with an error or a signal again, at most
# --max-restarts times) resumes the run with the others; the result is the same.
# --dds-config FILE: the Cyclone DDS configuration every process uses (default
# launch/dds/loopback.xml); it must keep multicast off and name its unicast peers.
# --secure DIR: DDS Security; DIR is made by security/make-identities.sh and each process uses
# its own DIR/NAME.xml (identity, permissions, loopback settings; it replaces --dds-config).
# --agents K: a team of K agents (2..4), given to every process; without it the config's
# environment { agents } (else 2) decides, which every process reads itself. agent1 .. agentK
# are started.
# --skip NAME (environment, channel, agent<i>) leaves that process out, to be started by
# hand (a late joiner); the coordinator waits --timeout-s for it.
# --progress-s S: the environment logs the phase's progress and rate every S s (default 10; 0:
# never). One log per process in DIR; Ctrl-C stops everything; the exit code is non-zero if any
# process failed. Results: DIR/result.json and the Q-table and codebook files, as saic-lab's.
# --web PORT: saic-web too (the live view, http://127.0.0.1:PORT/, log DIR/web.log); the page
# stays up after the run, showing its result, until Ctrl-C.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
config="$root/launch/configs/best.pbtxt" scheme=pac bits=1 seed=1 episodes="" lanes="" domain=7
out="$root/results/dds" build="${SAIC_BUILD_DIR:-$root/build}" timeout_s=60 rate_set="" greedy_episodes=""
skip="" progress=0 dds_config="$root/launch/dds/loopback.xml" secure=""
checkpoint_dir="" checkpoint_every="" restart=0 max_restarts=100 progress_s="" web_port="" agents=""
while (($#)); do
  case $1 in
    --config) config=$2; shift 2 ;;
    --scheme) scheme=$2; shift 2 ;;
    --bits) bits=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --lanes) lanes=$2; shift 2 ;;
    --agents) agents=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --timeout-s) timeout_s=$2; shift 2 ;;
    --rate-set) rate_set=$2; shift 2 ;;          # e.g. "1 2 3": train each, then greedy execution
    --greedy-episodes) greedy_episodes=$2; shift 2 ;;
    --skip) skip=$2; shift 2 ;;                  # e.g. agent2: not started (start it by hand)
    --progress) progress=1; shift ;;             # print the run's progress every few seconds
    --dds-config) dds_config=$(realpath "$2"); shift 2 ;;
    --secure) secure=$(realpath "$2"); shift 2 ;;  # DDS Security: DIR/NAME.xml per process
    --checkpoint-dir) mkdir -p "$2"; checkpoint_dir=$(realpath "$2"); shift 2 ;;
    --checkpoint-every) checkpoint_every=$2; shift 2 ;;
    --restart) restart=1; shift ;;
    --max-restarts) max_restarts=$2; shift 2 ;;
    --progress-s) progress_s=$2; shift 2 ;;
    --web) web_port=$2; shift 2 ;;             # saic-web on 127.0.0.1:PORT, kept up after the run
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "run-local.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
given_agents=$agents
if [[ -z $agents ]]; then  # the config's team: its environment message's agents (default 2)
  agents=$(sed 's/#.*//' "$config" | tr '\n' ' ' | grep -o 'environment *:\? *{[^}]*}' |
    grep -o '[^_a-z]agents *: *[0-9]*' | grep -o '[0-9]*$' | head -1 || true)
  agents=${agents:-2}
fi
[[ $agents =~ ^[2-4]$ ]] || { echo "run-local.sh: --agents must be 2..4, got $agents" >&2; exit 2; }
agent_names=()
for ((i = 1; i <= agents; i++)); do agent_names+=("agent$i"); done
if [[ -n $secure ]]; then  # saic-ctl (--progress) runs as ctl, each process as itself (start)
  for n in environment channel "${agent_names[@]}" coordinator ctl ${web_port:+web}; do
    [[ -r $secure/$n.xml ]] || { echo "run-local.sh: no $secure/$n.xml (security/make-identities.sh DIR)" >&2; exit 2; }
  done
  dds_config=$secure/ctl.xml
fi
[[ -r $dds_config ]] || { echo "run-local.sh: cannot read DDS configuration $dds_config" >&2; exit 2; }
export CYCLONEDDS_URI="file://$dds_config"
if ((restart)) && [[ -z $checkpoint_dir ]]; then
  echo "run-local.sh: --restart needs --checkpoint-dir" >&2; exit 2
fi
common=(--config "$config" --domain "$domain")
[[ -n $given_agents ]] && common+=(--agents "$agents")  # (else every process reads the config's)
[[ -n $checkpoint_dir ]] && common+=(--checkpoint-dir "$checkpoint_dir")
pids=() names=()
declare -A cmds=()
restarts=0
launch() {  # launch NAME: (re)starts the process, its log appended to $out/NAME.log
  local name=$1
  local uri=$CYCLONEDDS_URI
  [[ -z $secure ]] || uri="file://$secure/$name.xml"
  local -a cmd
  eval "cmd=(${cmds[$name]})"
  CYCLONEDDS_URI=$uri "${cmd[@]}" >>"$out/$name.log" 2>&1 &
}
# NAME is the process's name in saic/dds/processes.h (environment, channel, agent<i>, coordinator):
# its status, checkpoint folder and security identity have that name too.
start() {  # start NAME CMD...: one process, its log in $out/NAME.log
  local name=$1; shift
  [[ $name == "$skip" ]] && return 0
  cmds[$name]=$(printf '%q ' "$@")
  : >"$out/$name.log"
  launch "$name"
  pids+=($!) names+=("$name")
}
web_pid=""
stop_all() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  sleep 0.5
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
}
stop_web() {
  [[ -n $web_pid ]] || return 0
  kill -TERM "$web_pid" 2>/dev/null || true
  for _ in 1 2 3 4 5 6 7 8 9 10; do kill -0 "$web_pid" 2>/dev/null || return 0; sleep 0.1; done
  kill -KILL "$web_pid" 2>/dev/null || true
}
trap 'echo "run-local.sh: interrupted, stopping"; stop_all; stop_web; exit 130' INT TERM

# The live view first, so that it sees the run from its start (not waited for with the others:
# it runs until Ctrl-C).
if [[ -n $web_port ]]; then
  web_uri=$CYCLONEDDS_URI
  [[ -z $secure ]] || web_uri="file://$secure/web.xml"
  CYCLONEDDS_URI=$web_uri "$build/web/saic-web" --domain "$domain" --port "$web_port" \
    >"$out/web.log" 2>&1 &
  web_pid=$!
  echo "run-local.sh: the live view at http://127.0.0.1:$web_port/ (log $out/web.log)"
fi

env_cmd=("$build/environment/saic-environment" "${common[@]}" --timeout-s "$timeout_s" --out "$out")
[[ -n $progress_s ]] && env_cmd+=(--progress-s "$progress_s")
start environment "${env_cmd[@]}"
start channel "$build/channel/saic-channel" "${common[@]}" --timeout-s "$timeout_s"
for ((i = 1; i <= agents; i++)); do
  start "agent$i" "$build/agents/saic-agent" --id "$i" "${common[@]}" --out "$out" \
    --timeout-s "$timeout_s"
done
coord=("$build/coordinator/saic-coordinator" "${common[@]}" --scheme "$scheme" --bits "$bits"
       --seed "$seed" --out "$out" --timeout-s "$timeout_s")
[[ -n $episodes ]] && coord+=(--episodes "$episodes")
[[ -n $lanes ]] && coord+=(--lanes "$lanes")
# shellcheck disable=SC2206
[[ -n $rate_set ]] && coord+=(--rate-set $rate_set)
[[ -n $greedy_episodes ]] && coord+=(--greedy-episodes "$greedy_episodes")
[[ -n $checkpoint_every ]] && coord+=(--checkpoint-every "$checkpoint_every")
start coordinator "${coord[@]}"
coordinator_pid=${pids[-1]}
echo "run-local.sh: domain $domain, logs in $out (${names[*]})"
if ((progress)); then
  # The coordinator's milestones as they come, and every 5 s the environment's own report
  # (saic-ctl status: phase, episodes finished, ticks/s).
  tail -n +1 --pid="$coordinator_pid" -f "$out/coordinator.log" 2>/dev/null |
    grep --line-buffered -E 'phase [0-9]+ (started|done)|J = ' |
    sed -u -E 's/^\[[^]]*\] \[[a-z]+\] /  /' &
  (
    t0=$(date +%s)
    while sleep 5 && kill -0 "$coordinator_pid" 2>/dev/null; do
      "$build/tools/ctl/saic-ctl" --domain "$domain" status --seconds 1 2>/dev/null |
        awk -v t=$(($(date +%s) - t0)) '$1 == "environment" && $5 == "running" {
          printf "  [%3d s] phase %s (%s): episode %s, %s ticks/s\n", t, $6, $7, $8, $9 }'
    done
  ) &
fi

# Wait for all; the first failure stops the rest.
status=0
while ((${#pids[@]})); do
  for k in "${!pids[@]}"; do
    pid=${pids[$k]}
    if ! kill -0 "$pid" 2>/dev/null; then
      rc=0; wait "$pid" || rc=$?
      if ((rc != 0 && restart && restarts < max_restarts)); then
        restarts=$((restarts + 1))
        echo "run-local.sh: ${names[$k]} exited ($rc); starting it again (restart $restarts)" >&2
        launch "${names[$k]}"
        pids[k]=$!
        [[ ${names[$k]} == coordinator ]] && coordinator_pid=$!
        continue
      fi
      if ((rc != 0)); then
        echo "run-local.sh: ${names[$k]} failed (exit $rc); see $out/${names[$k]}.log" >&2
        status=1
        unset "pids[$k]" "names[$k]"
        # Give the coordinator up to 10 s to notice and say who is missing, then stop the rest.
        if [[ ${names[$k]:-} != coordinator ]] && kill -0 "$coordinator_pid" 2>/dev/null; then
          for _ in $(seq 1 50); do kill -0 "$coordinator_pid" 2>/dev/null || break; sleep 0.2; done
          grep -h 'error' "$out/coordinator.log" | tail -1 >&2 || true
        fi
        stop_all
        pids=() names=()
        break
      fi
      unset "pids[$k]" "names[$k]"
    fi
  done
  sleep 0.2
done
((status == 0)) && grep -h 'objective' "$out/coordinator.log" | tail -1
if [[ -n $web_pid ]] && kill -0 "$web_pid" 2>/dev/null; then
  echo "run-local.sh: the run is over; the live view stays at http://127.0.0.1:$web_port/ until Ctrl-C"
  wait "$web_pid" || true
fi
exit $status
