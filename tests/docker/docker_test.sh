#!/usr/bin/env bash
# The five saic processes in containers (docker/compose.yaml, image from docker/build-image.sh),
# each case in its own Compose project (own private network), removed at the end.
# Usage: docker_test.sh ROOT BUILD_DIR CASE [DOMAIN (7)]
#   image:       the base (docker/build-base.sh, cached) and the image of BUILD_DIR's binaries
#                build, and every binary finds its libraries in it;
#   equivalence: `docker compose up --exit-code-from coordinator` runs a small experiment to
#                the end with exit code 0; its Q-tables, codebooks and result equal
#                `saic-lab train`'s on this host (same config, seed and lanes); a capture on the
#                project's bridge shows RTPS, nothing but unicast inside the private subnet;
#   team:        a team of three (docker/make-team.sh 3: the override with agent-3, the DDS peers
#                of all three): the run ends with exit code 0, one container per agent, and its
#                Q-tables, codebooks and result equal `saic-lab train --agents 3`'s;
#   rate:        during greedy execution `docker compose run --rm ctl channel set --bits 1` (and
#                back to 2) takes effect at a step boundary: both agents switch B in the next
#                step, and the truncations at the change are counted (as tests/dds switch);
#   disconnect:  `docker network disconnect` of agent 1 for SAIC_DISCONNECT_S seconds (3) in the
#                decentralized phase, then `connect` with the address it had: the run stalls,
#                recovers, ends with exit code 0, and its result still equals saic-lab train's.
#   kill:        a resumable run (the compose file's checkpoints and restart policy) in which
#                the coordinator's container is killed (SIGKILL) in the centralized phase and
#                agent 1's in the decentralized phase (SAIC_KILL_VICTIMS): Docker starts each
#                again, the run resumes from the common checkpoint and ends with exit code 0;
#                its result equals saic-lab train's and the uninterrupted run's, which is timed
#                beside it for the time lost per kill.
#   web:         the web service (profile web) beside a run: published on the host's 127.0.0.1
#                only; its state lists the five containers' processes; a POST without the
#                token is 401, with it the rate change is applied and both agents follow.
# Exit 77 (skipped) where Docker or Compose cannot be used.
root=$1 build=$2 case_name=$3
export SAIC_DOMAIN=${4:-7}  # docker/compose.yaml's processes and ctl
source "$(dirname "$0")/lib.sh"

cp "$root/tests/data/small.pbtxt" "$workdir/config/small.pbtxt"
lab=$build/tools/lab/saic-lab

# run_lab OUT ARGS...: the in-process reference run, on the host.
run_lab() {
  local out=$1
  shift
  "$lab" train --config "$workdir/config/small.pbtxt" --out "$out" "$@" >"$out.log" 2>&1 ||
    fail "saic-lab train: $(tail -n 3 "$out.log")"
}

case "$case_name" in
image)
  t=$(now)
  base=$("$root/docker/build-base.sh" 2>"$workdir/base.log") || fail "docker/build-base.sh: $(cat "$workdir/base.log")"
  echo "base $base in $(secs "$t") s: $(tail -n 1 "$workdir/base.log")"
  build_image
  docker run --rm --network none -e SAIC_PEERS= "$image" saic-coordinator --help >/dev/null ||
    fail "saic-coordinator does not run in the image"
  check_build_unchanged
  echo "ok: $image holds this build's seven binaries, every library found"
  ;;

equivalence)
  build_image
  export SAIC_CONFIG=small.pbtxt SAIC_SCHEME=pac SAIC_BITS=1 SAIC_SEED=3 SAIC_TIMEOUT_S=20
  export SAIC_COORDINATOR_ARGS="--lanes 4"
  compose up --no-start >"$workdir/create.log" 2>&1 || fail "compose up --no-start: $(cat "$workdir/create.log")"
  net=${project}_dds
  bridge=br-$(docker network inspect -f '{{.Id}}' "$net" | cut -c1-12)
  subnet=$(docker network inspect -f '{{range .IPAM.Config}}{{.Subnet}}{{end}}' "$net")
  gateway=$(docker network inspect -f '{{range .IPAM.Config}}{{.Gateway}}{{end}}' "$net")
  [[ $(docker network inspect -f '{{.Internal}}' "$net") == true ]] || fail "$net is not internal"
  capture=0
  if command -v tshark >/dev/null; then
    timeout 150 tshark -q -i "$bridge" -w "$workdir/run.pcap" >"$workdir/tshark.log" 2>&1 &
    tshark_pid=$!
    bg_pids+=("$tshark_pid")
    for _ in $(seq 1 100); do grep -qs 'Capturing on' "$workdir/tshark.log" && break; sleep 0.1; done
    grep -qs 'Capturing on' "$workdir/tshark.log" || fail "tshark does not capture on $bridge: $(cat "$workdir/tshark.log")"
    capture=1
  else
    echo "note: tshark is not installed, no capture check (tools/setup.sh installs it)"
  fi
  t=$(now)
  rc=0
  timeout 150 "${compose_cmd[@]}" -p "$project" -f "$compose_file" up --exit-code-from coordinator \
    >"$workdir/up.log" 2>&1 || rc=$?
  elapsed=$(secs "$t")
  ((rc == 0)) || fail "docker compose up ended with exit code $rc after $elapsed s: $(tail -n 5 "$workdir/up.log")"
  for s in environment channel agent-1 agent-2 coordinator; do
    [[ -f $workdir/out/$(tr -d - <<<"$s").log ]] || fail "no log of $s in the output folder"
  done
  echo "compose run: exit code 0 in $elapsed s (containers up to the end of the run)"
  check_build_unchanged
  run_lab "$workdir/lab" --scheme pac --bits 1 --seed 3 --lanes 4
  compare_with_lab "$workdir/out" "$workdir/lab" "$workdir/lab.log"
  if ((capture)); then
    sleep 1
    kill -INT "$tshark_pid" 2>/dev/null || true
    wait "$tshark_pid" 2>/dev/null || true
    # One pass over the capture: protocols and addresses of every frame.
    tshark -r "$workdir/run.pcap" -T fields -E separator=' ' -e frame.protocols -e ip.src -e ip.dst \
      >"$workdir/frames.txt" 2>/dev/null || fail "tshark could not read the capture"
    # Every IPv4 packet between containers of the private subnet (not the host's gateway
    # address, not the broadcast address), none to
    # a multicast address, no DNS (lookups stay in the containers, see docker/compose.yaml), no
    # IPv6 from the containers (they have none; the host's kernel sends its link-local ICMPv6,
    # multicast listener reports and neighbour solicitations, on every new bridge port: counted).
    read -r frames rtps outside mcast dns v6 icmp6 <<<"$(awk -v net="$subnet" -v gw="$gateway" '
      function ip2n(a,  p) { split(a, p, "."); return ((p[1] * 256 + p[2]) * 256 + p[3]) * 256 + p[4] }
      BEGIN { split(net, s, "/"); base = ip2n(s[1]); size = 2 ^ (32 - s[2]) }
      { n++; pr = ":" $1 ":"
        if (pr ~ /:rtps:/) rtps++
        if (pr ~ /:dns:/) dns++
        if (pr ~ /:ipv6:/) { if (pr ~ /:icmpv6:/) icmp6++; else v6++ }
        if (pr ~ /:ip:/) for (i = 2; i <= 3; i++) {
          k = split($i, addr, ",")  # an ICMP error quotes the packet it answers: two addresses
          for (j = 1; j <= k; j++) {
            a = ip2n(addr[j])
            if (a >= ip2n("224.0.0.0") && a < ip2n("240.0.0.0") || addr[j] == "255.255.255.255") mcast++
            else if (a < base || a >= base + size || a == base + size - 1 || addr[j] == gw) {
              outside++; bad[addr[j]] = 1
            }
          }
        } }
      END { printf "%d %d %d %d %d %d %d\n", n, rtps, outside, mcast, dns, v6, icmp6
            for (b in bad) print b > "/dev/stderr" }' "$workdir/frames.txt" 2>"$workdir/outside.txt")"
    ((rtps > 100)) || fail "only $rtps RTPS packets among $frames captured on $bridge"
    ((outside == 0)) || fail "$outside packets to or from addresses that are not containers of $subnet: $(sort -u "$workdir/outside.txt" | tr '\n' ' ')"
    ((mcast == 0)) || fail "$mcast multicast or broadcast IP packets on $bridge"
    ((dns == 0)) || fail "$dns DNS packets left the containers"
    ((v6 == 0)) || fail "$v6 IPv6 packets (not ICMPv6) on $bridge"
    echo "capture on $bridge: $frames frames, $rtps RTPS, all unicast between containers of $subnet; no multicast, no DNS, no IPv6 but the host kernel's $icmp6 link-local ICMPv6"
  fi
  ;;

team)
  build_image
  sed 's/^environment { grid: 4 goal: 6 }/environment { grid: 4 goal: 6 agents: 3 }/; s/^name: "small"/name: "team"/' \
    "$workdir/config/small.pbtxt" >"$workdir/config/team.pbtxt"
  grep -q 'agents: 3' "$workdir/config/team.pbtxt" || fail "team.pbtxt: $(cat "$workdir/config/team.pbtxt")"
  "$root/docker/make-team.sh" 3 --out "$workdir" 2>"$workdir/team.log" || fail "make-team.sh: $(cat "$workdir/team.log")"
  export SAIC_CONFIG=team.pbtxt SAIC_SCHEME=pac SAIC_BITS=1 SAIC_SEED=3 SAIC_TIMEOUT_S=20
  export SAIC_COORDINATOR_ARGS="--lanes 4"
  compose_file_team=$workdir/team.yaml
  t=$(now)
  rc=0
  timeout 150 "${compose_cmd[@]}" -p "$project" -f "$compose_file" -f "$compose_file_team" \
    up --exit-code-from coordinator >"$workdir/up.log" 2>&1 || rc=$?
  elapsed=$(secs "$t")
  ((rc == 0)) || fail "docker compose up (team of 3) ended with exit code $rc after $elapsed s: $(tail -n 5 "$workdir/up.log")"
  for s in agent-1 agent-2 agent-3; do
    [[ -n $("${compose_cmd[@]}" -p "$project" -f "$compose_file" -f "$compose_file_team" ps -q "$s") ]] ||
      fail "no container of $s"
    grep -q "saic-agent ${s#agent-}: config" "$workdir/out/$(tr -d - <<<"$s").log" || fail "no log of $s"
  done
  echo "compose run of a team of 3: exit code 0 in $elapsed s, a container per agent"
  check_build_unchanged
  cp "$workdir/config/team.pbtxt" "$workdir/config/small.pbtxt"  # (run_lab reads small.pbtxt)
  run_lab "$workdir/lab" --scheme pac --bits 1 --seed 3 --lanes 4
  compare_with_lab "$workdir/out" "$workdir/lab" "$workdir/lab.log"
  ;;

rate)
  build_image
  cat >"$workdir/config/exact.pbtxt" <<'CFG'
format_version: 1
environment { grid: 4 goal: 6 }
training { episodes: 1500 lanes: 4 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
codebook { q_source: EXACT }
CFG
  export SAIC_CONFIG=exact.pbtxt SAIC_SCHEME=pac SAIC_BITS=2 SAIC_SEED=3 SAIC_TIMEOUT_S=10
  export SAIC_COORDINATOR_ARGS="--rate-set 1 2 --greedy-episodes ${SAIC_GREEDY_EPISODES:-200000}"
  timeout 200 "${compose_cmd[@]}" -p "$project" -f "$compose_file" up --exit-code-from coordinator \
    >"$workdir/up.log" 2>&1 &
  up_pid=$!
  bg_pids+=("$up_pid")
  await_log "$workdir/out/agent1.log" 'greedy execution, trained B: 1 2' 90 ||
    fail "no greedy execution: $(tail -n 5 "$workdir/up.log")"
  ctl() { compose run --rm -T ctl "$@" 2>>"$workdir/ctl.err"; }
  t=$(now)
  before=$(ctl channel show | grep -oE 'truncated [0-9]+' | head -1 | grep -oE '[0-9]+') ||
    fail "ctl channel show: $(tail -n 3 "$workdir/ctl.err")"
  echo "ctl channel show (a container started for it): $(secs "$t") s"
  ctl channel set --bits 1 >"$workdir/set1.txt" || fail "ctl channel set --bits 1: $(cat "$workdir/set1.txt") $(tail -n 3 "$workdir/ctl.err")"
  down=$(grep -oE 'applied from tick [0-9]+' "$workdir/set1.txt" | grep -oE '[0-9]+$') ||
    fail "no step in: $(cat "$workdir/set1.txt")"
  sleep 1
  ctl channel set --bits 2 >"$workdir/set2.txt" || fail "ctl channel set --bits 2: $(cat "$workdir/set2.txt")"
  up=$(grep -oE 'applied from tick [0-9]+' "$workdir/set2.txt" | grep -oE '[0-9]+$') ||
    fail "no step in: $(cat "$workdir/set2.txt")"
  sleep 1
  after=$(ctl channel show | grep -oE 'truncated [0-9]+' | head -1 | grep -oE '[0-9]+') || fail "ctl channel show"
  kill -0 "$up_pid" 2>/dev/null || fail "the run ended before the checks: greedy execution too short (SAIC_GREEDY_EPISODES)"
  for a in 1 2; do
    grep -q "B = 1 from tick $((down + 1)) " "$workdir/out/agent$a.log" ||
      fail "agent $a did not switch to B = 1 at step $((down + 1)): $(grep 'B = ' "$workdir/out/agent$a.log")"
    grep -q "B = 2 from tick $((up + 1)) " "$workdir/out/agent$a.log" ||
      fail "agent $a did not switch back to B = 2 at step $((up + 1)): $(grep 'B = ' "$workdir/out/agent$a.log")"
  done
  n=$((after - before))
  ((n >= 1 && n <= 16)) || fail "$n truncations counted around the change (expected 1..16)"
  echo "rate change from the ctl container: down at step $down, agents at $((down + 1)); up at $up, agents at $((up + 1)); $n truncations counted"
  rc=0
  wait "$up_pid" || rc=$?
  ((rc == 0)) || fail "docker compose up ended with exit code $rc: $(tail -n 5 "$workdir/up.log")"
  [[ -s $workdir/out/greedy_execution_returns.csv ]] || fail "no greedy_execution_returns.csv"
  echo "the run ended with exit code 0 ($(($(wc -l <"$workdir/out/greedy_execution_returns.csv") - 1)) greedy episodes)"
  ;;

disconnect)
  build_image
  gap=${SAIC_DISCONNECT_S:-3}
  episodes=${SAIC_DISCONNECT_EPISODES:-40000}
  # Codebooks from Q* (no centralized phase): the whole run is the decentralized phase, where
  # every step goes agent -> channel -> agent.
  cat >"$workdir/config/exact.pbtxt" <<'CFG'
format_version: 1
environment { grid: 4 goal: 6 }
training { episodes: 1500 lanes: 4 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
codebook { q_source: EXACT }
CFG
  export SAIC_CONFIG=exact.pbtxt SAIC_SCHEME=pac SAIC_BITS=1 SAIC_SEED=3 SAIC_TIMEOUT_S=30
  export SAIC_COORDINATOR_ARGS="--lanes 4 --episodes $episodes"
  # A subnet of our choosing (an override of the network), so that agent-1 can come back with
  # the address it had (`docker network connect --ip` needs a configured subnet): its peers
  # know it by that address. Docker would otherwise hand out the lowest free one.
  created=0
  for _ in 1 2 3 4 5; do
    subnet=10.231.$(( $(od -An -N1 -tu1 /dev/urandom) )).0/24
    printf 'networks:\n  dds:\n    ipam:\n      config:\n        - subnet: %s\n' "$subnet" >"$workdir/subnet.yaml"
    if "${compose_cmd[@]}" -p "$project" -f "$compose_file" -f "$workdir/subnet.yaml" up --no-start \
         >"$workdir/create.log" 2>&1; then created=1; break; fi
    grep -q -i overlap "$workdir/create.log" || break
  done
  ((created)) || fail "compose up --no-start: $(cat "$workdir/create.log")"
  compose() { "${compose_cmd[@]}" -p "$project" -f "$compose_file" -f "$workdir/subnet.yaml" "$@"; }
  t0=$(now)
  timeout 200 "${compose_cmd[@]}" -p "$project" -f "$compose_file" -f "$workdir/subnet.yaml" \
    up --exit-code-from coordinator >"$workdir/up.log" 2>&1 &
  up_pid=$!
  bg_pids+=("$up_pid")
  await_log "$workdir/out/agent1.log" 'phase [0-9]* (pac' 90 ||
    fail "the decentralized phase did not start: $(tail -n 5 "$workdir/up.log")"
  sleep 2
  net=${project}_dds
  victim=$(container agent-1)
  ip_before=$(docker inspect -f "{{(index .NetworkSettings.Networks \"$net\").IPAddress}}" "$victim")
  t=$(now) cut_at=$(date +%T.%3N)
  docker network disconnect "$net" "$victim" || fail "docker network disconnect"
  cut_cmd=$(secs "$t") cut_done=$(date +%T.%3N)
  sleep "$gap"
  t_connect=$(now)
  ended_early=0
  kill -0 "$up_pid" 2>/dev/null || ended_early=1
  docker network connect --ip "$ip_before" "$net" "$victim" 2>"$workdir/connect.err" || ((ended_early)) ||
    fail "docker network connect: $(cat "$workdir/connect.err")"
  back_at=$(date +%T.%3N)
  ip_after=$(docker inspect -f "{{(index .NetworkSettings.Networks \"$net\").IPAddress}}" "$victim")
  echo "agent-1 ($ip_before) off the network: disconnect from $cut_at to $cut_done ($cut_cmd s), ${gap} s, connect until $back_at ($(secs "$t_connect") s); $(secs "$t") s in all; back as ${ip_after:-(not running)}"
  rc=0
  wait "$up_pid" || rc=$?
  echo "--- what the processes said from the decentralized phase on (Cyclone's 'ddsi_udp_conn_write ... failed' lines of the cut left out)"
  for f in coordinator agent1 agent2 environment channel; do
    awk '/phase [0-9]+ \(/ { on = 1 } on && !/ddsi_udp_conn_write/' "$workdir/out/$f.log" | sed "s/^/$f: /"
  done
  writes=$(grep -c 'ddsi_udp_conn_write' "$workdir/out/agent1.log" || true)
  echo "agent 1's Cyclone reported $writes failed sends while cut off"
  if ((rc != 0)); then
    why=$(grep -hE 'error' "$workdir/out/coordinator.log" | tail -1)
    fail "the run did not survive a ${gap} s disconnection: docker compose up ended with exit code $rc (coordinator $(exit_code coordinator), agent-1 $(exit_code agent-1)) after $(secs "$t0") s; the coordinator: ${why:-nothing}"
  fi
  [[ $ip_before == "$ip_after" ]] || fail "agent-1 came back with another address ($ip_after, was $ip_before)"
  for s in environment channel agent-1 agent-2 coordinator; do
    r=$(restarts "$s")
    ((r == 0)) || fail "$s was restarted $r times"
  done
  echo "the run stalled, recovered and ended with exit code 0 after $(secs "$t0") s"
  check_build_unchanged
  "$lab" train --config "$workdir/config/exact.pbtxt" --out "$workdir/lab" --scheme pac --bits 1 \
    --seed 3 --lanes 4 --episodes "$episodes" >"$workdir/lab.log" 2>&1 || fail "saic-lab train: $(tail -n 3 "$workdir/lab.log")"
  compare_with_lab "$workdir/out" "$workdir/lab" "$workdir/lab.log"
  ;;

kill)
  build_image
  episodes=${SAIC_KILL_EPISODES:-20000}
  # victims: SERVICE:PHASE, killed 2 s into that phase (the coordinator's "phase N started (KIND").
  victims=${SAIC_KILL_VICTIMS:-coordinator:centralized agent-1:decentralized}
  # Learned Q (a centralized phase, then the decentralized one), as tests/dds/chaos_test.sh.
  cat >"$workdir/config/kill.pbtxt" <<'CFG'
format_version: 1
name: "kill"
environment { grid: 4 goal: 6 }
training { episodes: 40000 lanes: 4 }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG
  export SAIC_CONFIG=kill.pbtxt SAIC_SCHEME=pac SAIC_BITS=1 SAIC_SEED=3 SAIC_TIMEOUT_S=30
  export SAIC_CHECKPOINT_EVERY=${SAIC_KILL_CHECKPOINT_EVERY:-500} SAIC_RESTART_WAIT_S=60
  export SAIC_COORDINATOR_ARGS="--lanes 4 --episodes $episodes"
  # run_resumable NAME: `up -d` with NAME's output and checkpoint folders, then docker/wait.sh in
  # the background (its pid in wait_pid); t_up is when `up` began.
  run_resumable() {
    export SAIC_OUT=$workdir/$1 SAIC_CHECKPOINT=$workdir/$1_checkpoint
    mkdir -p "$SAIC_OUT" "$SAIC_CHECKPOINT"
    t_up=$(now)
    compose up -d >"$workdir/$1_up.log" 2>&1 || fail "compose up -d ($1): $(cat "$workdir/$1_up.log")"
    "$root/docker/wait.sh" -p "$project" --timeout-s 240 >"$workdir/$1_wait.log" 2>&1 &
    wait_pid=$!
    bg_pids+=("$wait_pid")
  }
  # finish_resumable NAME: waits for docker/wait.sh; fails unless the coordinator ended with 0.
  finish_resumable() {
    local rc=0
    wait "$wait_pid" || rc=$?
    run_s=$(secs "$t_up")
    ((rc == 0)) || fail "the $1 run ended with the coordinator's exit code $rc after $run_s s: $(cat "$workdir/$1_wait.log")"
    [[ -z $(ls -A "$SAIC_CHECKPOINT") ]] ||
      fail "checkpoint folders left after the $1 run: $(ls "$SAIC_CHECKPOINT")"
  }

  # The uninterrupted run (checkpoints on, nobody killed): the reference for the time.
  run_resumable calm
  finish_resumable calm
  calm_s=$run_s
  for s in environment channel agent-1 agent-2 coordinator; do
    r=$(restarts "$s")
    ((r == 0)) || fail "$s was restarted $r times in the uninterrupted run"
  done
  echo "uninterrupted resumable run: exit code 0 in $calm_s s"
  compose down -t 2 >/dev/null 2>&1 || fail "compose down after the uninterrupted run"

  # The run with the kills. SIGKILL to the container's init (PID 1 of the container, from the
  # host): the container dies as in a crash or the kernel's OOM kill, exit code 137, and its
  # restart policy starts it again. (`docker kill` would not do: Docker takes it for a manual
  # stop and does not restart the container.)
  run_resumable killed
  # The containers, looked up once (a restart keeps the container; docker-compose is slow to ask
  # under load, and the decentralized phase lasts only some 15 s).
  declare -A cid=()
  for s in environment channel agent-1 agent-2 coordinator; do cid[$s]=$(container "$s"); done
  kills=0
  for v in $victims; do
    service=${v%%:*} kind=${v#*:}
    await_log "$SAIC_OUT/coordinator.log" "phase [0-9]* started ($kind" 120 ||
      fail "no $kind phase to kill $service in: $(tail -n 3 "$SAIC_OUT/coordinator.log")"
    phase=$(grep -o "phase [0-9]* started ($kind" "$SAIC_OUT/coordinator.log" | tail -1 | grep -o '[0-9]*')
    sleep 2
    c=${cid[$service]}
    before=$(docker inspect -f '{{.RestartCount}}' "$c")
    resumed_before=$(grep -c 'the phase resumes from tick' "$SAIC_OUT/coordinator.log" || true)
    pid=$(docker inspect -f '{{.State.Pid}}' "$c")
    ((pid > 0)) || fail "$service is not running"
    ! grep -q "phase $phase done" "$SAIC_OUT/coordinator.log" ||
      fail "phase $phase ($kind) ended before $service could be killed: a longer run (SAIC_KILL_EPISODES)"
    t_kill=$(now) since=$(date +%s.%N)
    kill -KILL "$pid"
    kills=$((kills + 1))
    back=""
    for _ in $(seq 1 300); do
      if [[ $(docker inspect -f '{{.RestartCount}} {{.State.Status}}' "$c") == "$((before + 1)) running" ]]; then
        back=$(secs "$t_kill")
        break
      fi
      sleep 0.1
    done
    [[ -n $back ]] || fail "$service was not started again within 30 s: $(docker inspect -f '{{.State.Status}} {{.State.ExitCode}}' "$c")"
    until (($(grep -c 'the phase resumes from tick' "$SAIC_OUT/coordinator.log" || true) > resumed_before)); do
      kill -0 "$wait_pid" 2>/dev/null || fail "the run ended before it resumed after the kill of $service: $(cat "$workdir/killed_wait.log")"
      (($(awk -v a="$t_kill" -v b="$(now)" 'BEGIN { print int((b - a) / 1e9) }') < 120)) ||
        fail "the run did not resume within 120 s of the kill of $service"
      sleep 0.1
    done
    resumed=$(secs "$t_kill")
    # The exit code of the killed incarnation (the container's state is the new one's by now).
    died=$(docker events --since "$since" --until "$(date +%s.%N)" --filter "container=$c" \
             --filter event=die --format '{{index .Actor.Attributes "exitCode"}}' | head -1)
    [[ $died == 137 ]] || fail "$service's container died with exit code '${died:-?}', not 137 (SIGKILL)"
    echo "kill $kills: $service (SIGKILL to its container, $kind phase): exit code $died, restarted by Docker, running again after $back s; the run resumed $resumed s after the kill: $(grep -o 'hold [0-9]*: newest checkpoints.*' "$SAIC_OUT/coordinator.log" | tail -1)"
  done
  finish_resumable killed
  killed_s=$run_s
  echo "--- the coordinator from the first kill on"
  awk '/restarted|lost|hold|resum|done in/' "$SAIC_OUT/coordinator.log" | sed 's/^/coordinator: /'
  cat "$workdir/killed_wait.log"
  for s in environment channel agent-1 agent-2 coordinator; do
    r=$(restarts "$s") want=0
    [[ " $victims " == *" $s:"* ]] && want=$(grep -o " $s:" <<<" $victims" | wc -l)
    ((r == want)) || fail "$s was restarted $r times, expected $want"
  done
  check_build_unchanged
  "$lab" train --config "$workdir/config/kill.pbtxt" --out "$workdir/lab" --scheme pac --bits 1 \
    --seed 3 --lanes 4 --episodes "$episodes" >"$workdir/lab.log" 2>&1 || fail "saic-lab train: $(tail -n 3 "$workdir/lab.log")"
  compare_with_lab "$workdir/calm" "$workdir/lab" "$workdir/lab.log" >/dev/null
  compare_with_lab "$workdir/killed" "$workdir/lab" "$workdir/lab.log"
  awk -v k="$killed_s" -v c="$calm_s" -v n="$kills" 'BEGIN {
    printf "kill: %.1f s with %d kills, %.1f s uninterrupted: %.1f s lost (%.1f s per kill)\n", k, n, c, k - c, (k - c) / n }'
  ;;

web)
  build_image
  export SAIC_SCHEME=pac SAIC_BITS=2 SAIC_SEED=3 SAIC_TIMEOUT_S=10
  export SAIC_COORDINATOR_ARGS="--rate-set 1 2 --greedy-episodes ${SAIC_GREEDY_EPISODES:-3000000}"
  export SAIC_WEB_PORT=$((20000 + RANDOM % 20000)) SAIC_WEB_TOKEN_FILE=$workdir/web-token
  head -c 24 /dev/urandom | base64 >"$SAIC_WEB_TOKEN_FILE"
  timeout 100 "${compose_cmd[@]}" -p "$project" -f "$compose_file" --profile web up -d \
    >"$workdir/up.log" 2>&1 || fail "up: $(tail -n 5 "$workdir/up.log")"
  await_log "$workdir/out/agent1.log" 'greedy execution, trained B: 1 2' 90 ||
    fail "no greedy execution: $(tail -n 5 "$workdir/out/coordinator.log")"
  sleep 1.5
  published=$(docker port "${project}_web_1" 2>/dev/null || docker port "${project}-web-1")
  [[ $published == "$SAIC_WEB_PORT/tcp -> 127.0.0.1:$SAIC_WEB_PORT" ]] ||
    fail "web is published as '$published', not on 127.0.0.1:$SAIC_WEB_PORT only"
  url=http://127.0.0.1:$SAIC_WEB_PORT
  names=$(curl -sf "$url/api/state" | grep -oE '"name":"[a-z0-9]+"' | tr '\n' ' ') || fail "GET /api/state"
  [[ $names == '"name":"environment" "name":"channel" "name":"agent1" "name":"agent2" "name":"coordinator" ' ]] ||
    fail "the state's processes: $names"
  code=$(curl -s -o /dev/null -w '%{http_code}' -X POST -H 'Content-Type: application/json' \
    -d '{"bits": 1}' "$url/api/channel")
  [[ $code == 401 ]] || fail "POST without the token: $code"
  answer=$(curl -s -X POST -H 'Content-Type: application/json' -d '{"bits": 1}' \
    -H "Authorization: Bearer $(cat "$SAIC_WEB_TOKEN_FILE")" "$url/api/channel")
  from=$(grep -oE '"from_tick":[0-9]+' <<<"$answer" | cut -d: -f2) || fail "POST with the token: $answer"
  for a in 1 2; do
    await_log "$workdir/out/agent$a.log" "B = 1 from tick $((from + 1)) " 10 ||
      fail "agent $a did not switch to B = 1 at step $((from + 1))"
  done
  echo "web: published on 127.0.0.1:$SAIC_WEB_PORT only, five processes, 401 without the token, rate change from step $from followed by both agents"
  ;;

*)
  fail "unknown case $case_name"
  ;;
esac
