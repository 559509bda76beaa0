#!/bin/bash
# Entrypoint of the saic image (docker/Dockerfile):
#   saic-entry CMD [ARG...]
# 1. Waits until every DDS peer named in SAIC_PEERS resolves (default: the five services of
#    docker/compose.yaml). Docker's DNS answers for a container only while it runs, and
#    docker/dds.xml names the peers, so a process must not create its participant before its
#    peers' names resolve. A name still unresolved after SAIC_PEER_WAIT_S seconds (default 30)
#    is an error (exit 69) that names the missing service. SAIC_PEERS= (empty) skips the wait.
# 2. Runs CMD. With SAIC_LOG=FILE its stdout and stderr also go to FILE (appended), so the logs
#    land in the mounted output folder as well as in `docker compose logs`. TERM and INT are
#    passed on to CMD; the exit status is CMD's.
# 3. With SAIC_HOLD_FOR=NAME, after CMD succeeded, waits until NAME no longer resolves (its
#    container stopped), at most SAIC_HOLD_S seconds (default 15). docker/compose.yaml sets it
#    to coordinator for the other services: all five end within milliseconds of each other, and
#    `up --exit-code-from coordinator` stops the rest as soon as one container exits, which
#    could otherwise interrupt the coordinator between its result and its last acknowledgement.
#    A failed CMD exits at once.
# 4. With SAIC_CHECKPOINT_DIR=DIR (docker/compose.yaml: /checkpoint, a folder mounted from the
#    host), a saic process (saic-environment, saic-channel, saic-agent, saic-coordinator) gets
#    --checkpoint-dir DIR: it writes DIR/<its name>/ (environment, channel, agent1, agent2,
#    coordinator) and, started again after a crash or a kill (the container's restart policy),
#    rejoins the run from there. Once CMD succeeded (the run is over) its folder is removed, so
#    that the next run starts afresh; after a failure it stays, and the same command resumes.
set -u
# resolves NAME: one lookup, at most 1 s (Docker's DNS takes up to 20 s to say that a name does
# not exist on an internal network), in the background so that a trapped signal is not held up.
resolves() { timeout 1 getent hosts "$1" >/dev/null 2>&1 & wait $!; }
peers=${SAIC_PEERS-environment channel agent-1 agent-2 coordinator}
wait_s=${SAIC_PEER_WAIT_S:-30}
start=$SECONDS
for p in $peers; do
  until resolves "$p"; do
    if ((SECONDS - start >= wait_s)); then
      echo "saic-entry: DDS peer '$p' does not resolve after ${wait_s} s (is its service up?)" >&2
      exit 69
    fi
    sleep 0.1
  done
done
(($#)) || set -- /bin/bash
# 1b. With SAIC_DDS_VIA=PEER (a container on more than one network: saic-web's), DDS uses only
#     the interface that leads to PEER (a service of the dds network), not the one Cyclone would
#     pick among them: the image's dds.xml with that interface named instead of autodetermine.
#     It also announces itself every second (SPDPInterval, 30 s by default): nobody names it as
#     a peer, so a peer that starts after it learns of it only from such an announcement.
if [[ -n ${SAIC_DDS_VIA:-} ]]; then
  via=$(getent hosts "$SAIC_DDS_VIA" | awk '{ print $1; exit }')
  dev=$(ip -o route get "$via" 2>/dev/null | awk '{ for (i = 1; i < NF; ++i) if ($i == "dev") print $(i + 1) }')
  [[ -n $dev ]] || { echo "saic-entry: no interface leads to $SAIC_DDS_VIA ($via)" >&2; exit 69; }
  sed -e "s|<NetworkInterface autodetermine=\"true\"/>|<NetworkInterface name=\"$dev\"/>|" \
    -e "s|<Discovery>|<Discovery><SPDPInterval>1s</SPDPInterval>|" \
    "${CYCLONEDDS_URI#file://}" >/tmp/saic-dds.xml
  grep -q "NetworkInterface name=\"$dev\"" /tmp/saic-dds.xml ||
    { echo "saic-entry: cannot name interface $dev in ${CYCLONEDDS_URI#file://}" >&2; exit 69; }
  export CYCLONEDDS_URI=file:///tmp/saic-dds.xml
  echo "saic-entry: DDS on $dev (towards $SAIC_DDS_VIA)" >&2
fi
# checkpoint_name CMD [ARG...]: the folder a saic process checkpoints into (its name in
# saic/dds/processes.h: environment, channel, agent<id>, coordinator), or nothing.
checkpoint_name() {
  local prog=${1##*/}
  shift
  case $prog in
    saic-environment | saic-channel | saic-coordinator) echo "${prog#saic-}" ;;
    saic-agent)
      while (($#)); do
        case $1 in
          --id) echo "agent${2:-}"; return ;;
          --id=*) echo "agent${1#--id=}"; return ;;
        esac
        shift
      done ;;
  esac
}
checkpoint=""
if [[ -n ${SAIC_CHECKPOINT_DIR:-} ]]; then
  name=$(checkpoint_name "$@")
  if [[ -n $name ]]; then
    mkdir -p "$SAIC_CHECKPOINT_DIR" || exit 73
    checkpoint=$SAIC_CHECKPOINT_DIR/$name
    set -- "$@" --checkpoint-dir "$SAIC_CHECKPOINT_DIR"
    if [[ -d $checkpoint ]]; then
      echo "saic-entry: $checkpoint exists: $name rejoins the run it left" |
        tee -a "${SAIC_LOG:-/dev/null}" >&2
    fi
  fi
fi
# forget_checkpoint: the run is over for CMD (it succeeded): its checkpoint folder goes.
forget_checkpoint() { [[ -z $checkpoint ]] || rm -rf "$checkpoint"; }
[[ -n ${SAIC_LOG:-} || -n ${SAIC_HOLD_FOR:-} || -n $checkpoint ]] || exec "$@"

fifo=$(mktemp -u /tmp/saic-entry.XXXXXX)
mkfifo "$fifo"
tee -a "${SAIC_LOG:-/dev/null}" <"$fifo" &
tee_pid=$!
"$@" >"$fifo" 2>&1 &
pid=$!
stopping=0
trap 'stopping=1; kill -TERM "$pid" 2>/dev/null' TERM
trap 'stopping=1; kill -INT "$pid" 2>/dev/null' INT
rc=0
wait "$pid" || rc=$?
# A trapped signal interrupts wait: wait again until CMD is reaped (a zombie still answers kill -0).
while kill -0 "$pid" 2>/dev/null; do rc=0; wait "$pid" || rc=$?; done
wait "$tee_pid" 2>/dev/null
rm -f "$fifo"
((rc != 0)) || forget_checkpoint
hold() {
  [[ -n ${SAIC_HOLD_FOR:-} ]] && ((rc == 0)) || return 0
  local until=$((SECONDS + ${SAIC_HOLD_S:-15}))
  while ((SECONDS < until && !stopping)) && resolves "$SAIC_HOLD_FOR"; do
    sleep 0.1
  done
}
hold
exit "$rc"
