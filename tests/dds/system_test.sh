#!/usr/bin/env bash
# The distributed system end to end: the five real processes over DDS on loopback, started by
# launch/run-local.sh. Usage: system_test.sh ROOT BUILD_DIR DOMAIN CASE [EMPTY_DOMAIN (ctl)]
#   equivalence: small runs of pac, saic, centralized, nocomm, cic, full_information, saic with the
#                EMPIRICAL p and pac with moves that slip complete, and their Q-tables,
#                codebooks and objective are identical to `saic-lab train` with the same config,
#                seed and lanes;
#   agents:      teams of K > 2, one agent process each (run-local.sh --agents K): pac, saic and
#                cic with 3 agents, pac with 4 (ESAIC's 2-agent shortcut, shaped arrivals), and
#                a width per sender (pac
#                at [0, 2], saic at [1, 2, 0]), pac with 3 agents whose moves slip; Q-tables, codebooks, objective (and widths)
#                identical to `saic-lab train --agents K`; and a resumable run of three in
#                which agent 2 is killed (-9) and restarted ends with the same files;
#   pipeline:    launch/pipeline.sh (the main job) on a small config: DDS == in-process;
#   intruder:    a foreign participant writes bad samples all along: dropped, counted, shown in
#                saic-ctl status; the result is saic-lab's;
#   late:        agent 2 starts after its codebooks were published and gets them (durable);
#   killed:      kill -9 of an agent mid-run: the coordinator names it (liveliness of its
#                status) and the run ends non-zero within seconds, nothing left running.
#   progress:    what a live view reads: the environment's progress during the phases
#                (episodes done non-decreasing, windows with episodes, mean returns in
#                [0, 10]), each agent's width in saic-ctl status (the trained B in use, and 1
#                after the budget drops to 1), and saic-ctl results: J and J/J* of every
#                scheme and width, the run's result as the coordinator's result line says.
root=$1 build=$2 domain=$3 case_name=$4 empty_domain=${5:-}
source "$(dirname "$0")/lib.sh"

cp "$root/tests/data/small.pbtxt" "$workdir/small.pbtxt"

case "$case_name" in
equivalence)
  # saic with the EMPIRICAL p of eq. 14: the visits of phase 1 travel in the PhaseSummary.
  sed 's/^name: "small"/name: "small_empirical"/' "$workdir/small.pbtxt" >"$workdir/empirical.pbtxt"
  echo 'codebook { value_distribution: EMPIRICAL }' >>"$workdir/empirical.pbtxt"
  # pac where moves slip: the environment draws the slips from the same streams as saic-lab.
  sed 's/^name: "small"/name: "small_slip"/; s/^environment { grid: 4 goal: 6 }/environment { grid: 4 goal: 6 slip: 0.1 }/' \
    "$workdir/small.pbtxt" >"$workdir/slip.pbtxt"
  grep -q 'slip: 0.1' "$workdir/slip.pbtxt" || fail "slip.pbtxt: $(cat "$workdir/slip.pbtxt")"
  for case in pac saic centralized nocomm cic full_information saic:empirical pac:slip; do
    scheme=${case%%:*} config=$workdir/small.pbtxt name=$scheme
    [[ $case == *:empirical ]] && config=$workdir/empirical.pbtxt name=${scheme}_empirical
    [[ $case == *:slip ]] && config=$workdir/slip.pbtxt name=${scheme}_slip
    start run 120 bash "$root/launch/run-local.sh" --build "$build" --config "$config" \
      --scheme $scheme --bits 1 --seed 3 --domain "$domain" --out "$workdir/dds_$name" --timeout-s 20
    finish run || fail "the distributed $name run failed: $(tail -n 3 "$workdir"/dds_$name/*.log)"
    "$build/tools/lab/saic-lab" train --config "$config" --scheme $scheme --bits 1 \
      --seed 3 --out "$workdir/lab_$name" >"$workdir/lab_$name.out" 2>&1 || fail "saic-lab train"
    scheme=$name
    same_files "$workdir/lab_$scheme" "$workdir/dds_$scheme" "$scheme"
    files=$compared
    lab=$(grep -o 'objective [0-9.]*' "$workdir/lab_$scheme.out")
    dds=$(grep -o 'objective [0-9.]*' "$workdir/dds_$scheme/coordinator.log" | tail -1)
    [[ -n $lab && $lab == "$dds" ]] || fail "$scheme: objective '$dds' over DDS vs '$lab' in-process"
    echo "$scheme: $files identical Q-table and codebook files, $dds"
  done
  # The empirical p came from phase 1's visits (PhaseSummary), not the uniform default: the
  # codebooks' per-cell values differ.
  ! cmp -s "$workdir/dds_saic/codebook_agent1.pb" "$workdir/dds_saic_empirical/codebook_agent1.pb" ||
    fail "saic with EMPIRICAL p made the same codebook file as with UNIFORM p"
  # The slips were drawn: pac's tables differ from the run without them.
  ! cmp -s "$workdir/dds_pac/qtable_centralized.pb" "$workdir/dds_pac_slip/qtable_centralized.pb" ||
    fail "pac with slip 0.1 learned the same centralized Q-table as without"
  ;;
agents)
  # four agents the way the K-agent preset goes there: codebooks from the 2-agent task, shaped
  # arrivals learned by the agents on the goal (OWN_ARRIVALS: the environment sends each agent
  # its own reward)
  { sed 's/^name: "small"/name: "small_shortcut"/; s/^decentralized { /decentralized { reward_shaping: OWN_ARRIVALS /' \
      "$workdir/small.pbtxt"
    echo 'codebook { from_agents: 2 }'; } >"$workdir/shortcut.pbtxt"
  grep -q 'reward_shaping: OWN_ARRIVALS' "$workdir/shortcut.pbtxt" || fail "shortcut.pbtxt: $(cat "$workdir/shortcut.pbtxt")"
  # a width per sender (communication { bits: [...] }): a silent sender among two, and three
  # senders of three widths
  { sed 's/^name: "small"/name: "small_w02"/' "$workdir/small.pbtxt"
    echo 'communication { bits: [0, 2] budget: 2 }'; } >"$workdir/w02.pbtxt"
  { sed 's/^name: "small"/name: "small_w120"/; s/^environment { grid: 4 goal: 6 }/environment { grid: 4 goal: 6 agents: 3 }/' \
      "$workdir/small.pbtxt"
    echo 'communication { bits: [1, 2, 0] budget: 2 }'; } >"$workdir/w120.pbtxt"
  grep -q 'agents: 3' "$workdir/w120.pbtxt" || fail "w120.pbtxt: $(cat "$workdir/w120.pbtxt")"
  # three agents whose moves slip: the environment draws each agent's slips from its own stream
  sed 's/^name: "small"/name: "small_slip3"/; s/^environment { grid: 4 goal: 6 }/environment { grid: 4 goal: 6 agents: 3 slip: 0.1 }/' \
    "$workdir/small.pbtxt" >"$workdir/slip3.pbtxt"
  grep -q 'agents: 3 slip: 0.1' "$workdir/slip3.pbtxt" || fail "slip3.pbtxt: $(cat "$workdir/slip3.pbtxt")"
  # three agents whose centralized phase explores rarely left joint states (epsilon_visits)
  sed 's/^name: "small"/name: "small_visits3"/; s/^centralized { alpha: 1.0 }/centralized { alpha: 1.0 exploration: EPSILON_GREEDY epsilon_visits: 20 }/' \
    "$workdir/small.pbtxt" >"$workdir/visits3.pbtxt"
  grep -q 'epsilon_visits: 20' "$workdir/visits3.pbtxt" || fail "visits3.pbtxt: $(cat "$workdir/visits3.pbtxt")"
  for case in pac:3:1 saic:3:1 cic:3:1 pac:4:1:shortcut pac:2:2:w02 saic:3:2:w120 pac:3:1:slip3 \
    pac:3:1:visits3; do
    IFS=: read -r scheme k bits variant <<<"$case"
    config=$workdir/small.pbtxt name=${scheme}_$k
    [[ -n $variant ]] && config=$workdir/$variant.pbtxt name=${name}_$variant
    start run 120 bash "$root/launch/run-local.sh" --build "$build" --config "$config" \
      --agents "$k" --scheme "$scheme" --bits "$bits" --seed 3 --domain "$domain" \
      --out "$workdir/dds_$name" --timeout-s 20
    finish run || fail "the distributed $name run failed: $(tail -n 3 "$workdir"/dds_$name/*.log)"
    for ((i = 1; i <= k; i++)); do  # one process per agent
      grep -q "saic-agent $i: config" "$workdir/dds_$name/agent$i.log" || fail "$name: no agent $i"
    done
    widths=()  # (the lab takes the config's widths per sender without --bits)
    [[ $variant == w* ]] || widths=(--bits "$bits")
    "$build/tools/lab/saic-lab" train --config "$config" --agents "$k" --scheme "$scheme" \
      "${widths[@]}" --seed 3 --out "$workdir/lab_$name" >"$workdir/lab_$name.out" 2>&1 ||
      fail "saic-lab train: $(tail -n 3 "$workdir/lab_$name.out")"
    same_files "$workdir/lab_$name" "$workdir/dds_$name" "$name"
    files=$compared
    # every agent's Q-table, and a codebook per agent where the scheme has them
    ((files >= k + 1)) || fail "$name: only $files files to compare"
    lab=$(grep -o 'objective [0-9.]*' "$workdir/lab_$name.out")
    dds=$(grep -o 'objective [0-9.]*' "$workdir/dds_$name/coordinator.log" | tail -1)
    [[ -n $lab && $lab == "$dds" ]] || fail "$name: objective '$dds' over DDS vs '$lab' in-process"
    if [[ $variant == w* ]]; then  # the result names the widths, as saic-lab's
      diff <(tr -d ' \n' <"$workdir/lab_$name/result.json" | grep -o '"widths":\[[0-9,]*\]') \
        <(tr -d ' \n' <"$workdir/dds_$name/result.json" | grep -o '"widths":\[[0-9,]*\]') ||
        fail "$name: the result's widths differ"
    fi
    echo "$name: $files identical Q-table and codebook files, $dds"
  done
  # Resumable with three: agent 2 killed (-9) in the decentralized phase and started again;
  # the run resumes from the common checkpoint (every process's, per agent and link) and ends
  # byte-identical to saic-lab's.
  start resume 150 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --agents 3 --scheme saic --bits 1 --seed 5 --episodes 12000 --lanes 8 --domain "$domain" \
    --out "$workdir/dds_resume" --timeout-s 20 --checkpoint-dir "$workdir/ckpt" \
    --checkpoint-every 1000 --restart
  await_log "$workdir/dds_resume/agent2.log" '(saic B = 1)' 120 ||
    fail "the decentralized phase did not start: $(tail -n 3 "$workdir"/dds_resume/*.log)"
  # (killed once agent 2 holds a checkpoint of the phase: one file, written in the phase)
  for _ in $(seq 1 200); do compgen -G "$workdir/ckpt/agent2/*.ckpt" >/dev/null && break; sleep 0.05; done
  victim=$(pgrep -f "saic-agent --id 2 .*--out $workdir/dds_resume" | head -1 || true)
  [[ -n $victim ]] || fail "agent 2 is not running: $(tail -n 2 "$workdir"/dds_resume/*.log)"
  kill -KILL "$victim"
  finish resume || fail "the resumable run of three failed"
  grep -q 'hold .*the phase resumes from tick [1-9]' "$workdir/dds_resume/coordinator.log" ||
    fail "the run of three did not resume from a checkpoint: $(grep -h hold "$workdir/dds_resume/coordinator.log")"
  "$build/tools/lab/saic-lab" train --config "$workdir/small.pbtxt" --agents 3 --scheme saic \
    --bits 1 --seed 5 --episodes 12000 --lanes 8 --out "$workdir/lab_resume" \
    >"$workdir/lab_resume.out" 2>&1 || fail "saic-lab train: $(tail -n 3 "$workdir/lab_resume.out")"
  same_files "$workdir/lab_resume" "$workdir/dds_resume" "the resumed run of three"
  echo "three agents, agent 2 killed and restarted: $(grep -h 'hold .*resumes' "$workdir/dds_resume/coordinator.log" | sed 's/.*the phase/the phase/'), files identical"
  ;;
killed)
  start run 60 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --scheme pac --bits 1 --seed 3 --episodes 500000 --domain "$domain" --out "$workdir/dds" \
    --timeout-s 5
  # Wait until the run is under way (the centralized phase has started), then kill agent 2.
  await_log "$workdir/dds/agent2.log" 'phase 0 is centralized' ||
    fail "the run did not start: $(cat "$workdir"/dds/*.log)"
  sleep 1
  victim=$(pgrep -f "saic-agent --id 2 .*--out $workdir/dds" | head -1)
  [[ -n $victim ]] || fail "agent 2 is not running"
  t0=$(date +%s)
  kill -KILL "$victim"
  rc=0
  finish run || rc=$?
  t1=$(date +%s)
  ((rc != 0)) || fail "the run ended with status 0 after agent 2 was killed"
  grep -q "agent2 failed" "$workdir/run.log" || fail "the launch script did not name agent2"
  grep -q "agent2 is gone" "$workdir/dds/coordinator.log" ||
    fail "the coordinator did not name agent2: $(tail -n 3 "$workdir/dds/coordinator.log")"
  (( t1 - t0 <= 12 )) || fail "it took $((t1 - t0)) s to end the run"
  sleep 1
  ! pgrep -f "$workdir/dds" >/dev/null || fail "processes left behind: $(pgrep -af "$workdir/dds")"
  echo "agent 2 killed: reported after $((t1 - t0)) s, exit $rc, nothing left running"
  ;;
ctl)
  ctl="$build/tools/ctl/saic-ctl"
  start run 60 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --scheme pac --bits 1 --seed 3 --episodes 500000 --domain "$domain" --out "$workdir/dds" \
    --timeout-s 10
  await_log "$workdir/dds/agent2.log" 'phase 0 is centralized' || fail "the run did not start"
  "$ctl" --domain "$domain" status >"$workdir/status.txt" || fail "status: $(cat "$workdir/status.txt")"
  # All five, in the order of saic/dds/processes.h, and nothing else.
  names=$(awk 'NR > 1 && NF == 0 { exit } NR > 1 { printf "%s ", $1 }' "$workdir/status.txt")
  [[ $names == "environment channel agent1 agent2 coordinator " ]] ||
    fail "status lists '$names', not the five processes: $(cat "$workdir/status.txt")"
  for p in environment channel agent1 agent2 coordinator; do
    grep -qE "^$p +.* (ready|running) " "$workdir/status.txt" || fail "status lacks $p: $(cat "$workdir/status.txt")"
  done
  sleep 1.5  # the running processes report their progress about once a second
  "$ctl" --domain "$domain" status >"$workdir/status2.txt" || fail "status"
  # The environment and the coordinator (the centralized learner) step phase 0.
  for p in environment coordinator; do
    awk -v p=$p '$1 == p && $5 == "running" && $7 == "centralized" && $9 > 0 { ok = 1 }
         END { exit !ok }' "$workdir/status2.txt" ||
      fail "no running $p with ticks/s: $(cat "$workdir/status2.txt")"
  done
  # Below the table, the environment's progress of phase 0.
  grep -qE '^progress run 1 phase 0 kind centralized .* episodes_done [0-9]+ of 500000 ' \
    "$workdir/status2.txt" || fail "status shows no progress: $(cat "$workdir/status2.txt")"
  "$ctl" --domain "$domain" topics >"$workdir/topics.txt" || fail "topics"
  for t in saic_observation saic_code saic_delivered saic_action saic_phase_control saic_codebook \
           saic_phase_summary saic_qtable; do
    grep -q "^$t " "$workdir/topics.txt" || fail "topics lacks $t: $(cat "$workdir/topics.txt")"
  done
  grep -qE '^saic_observation .*agent1,agent2' "$workdir/topics.txt" || fail "partitions"
  "$ctl" --domain "$domain" echo saic_phase_control --count 1 >"$workdir/phase.txt" || fail "echo"
  grep -q 'kind centralized' "$workdir/phase.txt" || fail "echo phase: $(cat "$workdir/phase.txt")"
  "$ctl" --domain "$domain" echo saic_observation --agent 1 --count 3 >"$workdir/obs.txt" ||
    fail "echo observations"
  [[ $(grep -c '^observation run 1 agent 1 phase 0' "$workdir/obs.txt") -eq 3 ]] ||
    fail "echo observations: $(head -c 300 "$workdir/obs.txt")"
  [[ -n $empty_domain ]] || fail "the ctl case needs an EMPTY_DOMAIN"
  "$ctl" --domain "$empty_domain" status >/dev/null 2>&1 && fail "status on an empty domain succeeded"
  echo "saic-ctl: status, topics, echo ok"
  ;;
late)
  # Agent 2 starts only after the coordinator published every codebook of the run (q_source
  # EXACT: no learning phase before them): it gets them from the durable history
  # (transient-local), and the run ends as saic-lab's.
  sed 's/^name: "small"/name: "small_exact"/' "$workdir/small.pbtxt" >"$workdir/exact.pbtxt"
  echo 'codebook { q_source: EXACT }' >>"$workdir/exact.pbtxt"
  start run 90 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/exact.pbtxt" \
    --scheme saic --bits 1 --rate-set "1 2" --greedy-episodes 200 --seed 3 --domain "$domain" \
    --out "$workdir/dds" --timeout-s 30 --skip agent2
  # Both widths' codebooks of agent 2 are out before it exists.
  "$build/tools/ctl/saic-ctl" --domain "$domain" echo saic_codebook --agent 2 --count 2 \
    --seconds 20 >"$workdir/codebooks.txt" || fail "no codebook for agent 2: $(cat "$workdir/codebooks.txt")"
  for b in 1 2; do
    grep -q "^codebook run 1 agent 2 scheme .* bits $b version 1" "$workdir/codebooks.txt" ||
      fail "agent 2's B = $b codebook is not out: $(cat "$workdir/codebooks.txt")"
  done
  # saic-ctl codebook show validates them (any run, scheme, B and grid) and maps both.
  "$build/tools/ctl/saic-ctl" --domain "$domain" codebook show --agent 2 --seconds 2 \
    >"$workdir/show.txt" 2>&1 || fail "codebook show: $(cat "$workdir/show.txt")"
  [[ $(grep -c '^codebook run 1 agent 2 ' "$workdir/show.txt") -eq 2 &&
     $(grep -c '^ *+-' "$workdir/show.txt") -eq 2 ]] || fail "codebook show: $(cat "$workdir/show.txt")"
  ! grep -q 'dropped\|invalid' "$workdir/show.txt" || fail "codebook show dropped: $(cat "$workdir/show.txt")"
  pgrep -f "saic-agent --id 2 .*$workdir" >/dev/null && fail "agent 2 runs already"
  sleep 1
  start agent2 60 "$build/agents/saic-agent" --id 2 --config "$workdir/exact.pbtxt" \
    --domain "$domain" --out "$workdir/dds" --timeout-s 30
  finish run || fail "the run with a late agent 2 failed: $(tail -n 3 "$workdir"/dds/*.log "$workdir/agent2.log")"
  finish agent2 >/dev/null || fail "agent 2 failed: $(cat "$workdir/agent2.log")"
  "$build/tools/lab/saic-lab" train --config "$workdir/exact.pbtxt" --scheme saic --bits 1 \
    --seed 3 --out "$workdir/lab" >"$workdir/lab.out" 2>&1 || fail "saic-lab train"
  for f in qtable_agent1.pb qtable_agent2.pb codebook_agent2.pb; do
    cmp "$workdir/lab/$f" "$workdir/dds/$f" || fail "$f differs from saic-lab's"
  done
  lab=$(grep -o 'objective [0-9.]*' "$workdir/lab.out")
  dds=$(grep -o 'objective [0-9.]*' "$workdir/dds/coordinator.log" | tail -1)
  [[ -n $lab && $lab == "$dds" ]] || fail "objective '$dds' over DDS vs '$lab' in-process"
  echo "late agent 2: got the codebooks of B = 1, 2 published before it started; $dds as saic-lab"
  ;;
pipeline)
  # The main job's script on a small config: the distributed pipeline (B = 1, 2) and the
  # in-process sweep agree, and the table and figure are written.
  bash "$root/launch/pipeline.sh" --build "$build" --config "$workdir/small.pbtxt" --scheme pac \
    --rate-set "1 2" --lanes 4 --seed 2 --domain "$domain" --out "$workdir/pipeline" \
    >"$workdir/pipeline.log" 2>&1 || fail "pipeline.sh failed: $(tail -n 20 "$workdir/pipeline.log")"
  [[ $(grep -cE '^pac +[12] .* yes$' "$workdir/pipeline/table.txt") -eq 2 ]] ||
    fail "table: $(cat "$workdir/pipeline/table.txt")"
  grep -q 'phase 0 started' "$workdir/pipeline.log" || fail "no progress shown"
  [[ -s $workdir/pipeline/pipeline.png && -s $workdir/pipeline/lab/fig5.png ]] || fail "no figures"
  echo "pipeline: $(sed -n 3,4p "$workdir/pipeline/table.txt" | tr -s ' ' | tr '\n' ';')"
  ;;
intruder)
  # A participant that is not part of the run writes bad samples of run 1 on every per-step
  # topic in both agent partitions all along, and another one bad codebooks, Q-tables, phase
  # summaries, step results and channel settings: each reader drops and counts them (logged
  # without flooding, shown by saic-ctl status) and the run ends exactly as saic-lab's.
  start run 120 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --scheme pac --bits 1 --seed 3 --episodes 6000 --domain "$domain" --out "$workdir/dds" \
    --timeout-s 20
  start intruder 120 "$build/tests/dds/saic_dds_peer" --role intruder --domain "$domain" --seconds 100
  start control_intruder 120 "$build/tests/dds/saic_dds_peer" --role control-intruder \
    --domain "$domain" --seconds 100
  # Status while phase 0 runs (4-5 s here): polled, since the run may end at any moment.
  await_log "$workdir/dds/environment.log" 'phase 0 (' 120 "${pid[run]}" || fail "the run did not reach phase 0"
  seen=
  for _ in $(seq 1 30); do
    "$build/tools/ctl/saic-ctl" --domain "$domain" status --seconds 1 >"$workdir/status.txt" 2>&1 || true
    # the drops column: reason=count[,reason=count...]
    grep -qE ' [a-z_]+=[0-9]+' "$workdir/status.txt" && { seen=1; break; }
    kill -0 "${pid[run]}" 2>/dev/null || break
  done
  [[ -n $seen ]] || fail "no drops in status while the run was on: $(cat "$workdir/status.txt")"
  finish run || fail "the run with an intruder failed: $(tail -n 3 "$workdir"/dds/*.log)"
  "$build/tools/lab/saic-lab" train --config "$workdir/small.pbtxt" --scheme pac --bits 1 \
    --episodes 6000 --seed 3 --out "$workdir/lab" >"$workdir/lab.out" 2>&1 || fail "saic-lab train"
  for f in qtable_agent1.pb qtable_agent2.pb codebook_agent1.pb codebook_agent2.pb qtable_centralized.pb; do
    cmp "$workdir/lab/$f" "$workdir/dds/$f" || fail "$f differs from saic-lab's"
  done
  for p in environment channel agent1 agent2 coordinator; do
    grep -q 'dropped' "$workdir/dds/$p.log" || fail "$p dropped nothing: $(tail -n 3 "$workdir/dds/$p.log")"
    lines=$(grep -c 'dropped' "$workdir/dds/$p.log")
    ((lines < 60)) || fail "$p logged $lines drop lines: the log floods"
  done
  # The control intruder's samples, each by the reader of its type.
  for expect in "agent1:dropped codebook" "agent2:dropped codebook" "channel:dropped channel settings" \
                "coordinator:dropped Q-table" "coordinator:dropped phase summary" \
                "coordinator:dropped step results"; do
    grep -q "${expect#*:}" "$workdir/dds/${expect%%:*}.log" ||
      fail "${expect%%:*} did not drop the control intruder's ${expect#*dropped }: $(grep dropped "$workdir/dds/${expect%%:*}.log" | head -n 5)"
  done
  echo "intruder: $(grep -E ' [a-z_]+=[0-9]+' "$workdir/status.txt" | awk '{ print $1 }' | tr '\n' ' ')show drops in status; results equal saic-lab's"
  ;;
pcap)
  command -v tshark >/dev/null || fail "tshark is not installed (tools/setup.sh installs it)"
  start run 120 bash "$root/launch/capture.sh" --pcap "$workdir/run.pcap" --build "$build" \
    --config "$workdir/small.pbtxt" --scheme pac --bits 1 --seed 3 --episodes 300 \
    --domain "$domain" --out "$workdir/dds" --timeout-s 20
  finish run || fail "the captured run failed"
  topics=$(tshark -r "$workdir/run.pcap" -Y rtps -T fields -e rtps.param.topicName 2>/dev/null |
    tr ',' '\n' | sort -u)
  for t in saic_observation saic_code saic_delivered saic_action saic_phase_control saic_codebook; do
    grep -qx "$t" <<<"$topics" || fail "the capture does not show topic $t (saw: $topics)"
  done
  data=$(tshark -r "$workdir/run.pcap" -Y 'rtps.sm.id == 0x15' 2>/dev/null | wc -l)
  ((data > 100)) || fail "only $data RTPS DATA packets decoded"
  # Nothing but loopback in it.
  others=$(tshark -r "$workdir/run.pcap" -T fields -e ip.dst 2>/dev/null | sort -u | grep -v '^127\.' || true)
  [[ -z $others ]] || fail "traffic to $others"
  echo "pcap: RTPS with our topic names, $data DATA packets, loopback only"
  ;;
rate)
  # The codebooks from Q* (no centralized phase), B = 2, a long phase; then change the rate.
  cat >"$workdir/exact.pbtxt" <<'CFG'
format_version: 1
environment { grid: 4 goal: 6 }
training { lanes: 4 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
codebook { q_source: EXACT }
CFG
  ctl="$build/tools/ctl/saic-ctl"
  start run 90 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/exact.pbtxt" \
    --scheme pac --bits 2 --seed 3 --episodes 2000000 --domain "$domain" --out "$workdir/dds" \
    --timeout-s 10
  await_log "$workdir/dds/agent1.log" 'phase 0 (' || fail "the run did not start"
  sleep 1
  start watch 20 "$ctl" --domain "$domain" echo saic_delivered --count 0 --seconds 4
  sleep 1
  "$ctl" --domain "$domain" channel set --bits 1 >"$workdir/set1.txt" || fail "set: $(cat "$workdir/set1.txt")"
  from=$(grep -oE 'applied from tick [0-9]+' "$workdir/set1.txt" | grep -oE '[0-9]+$')
  [[ -n $from ]] || fail "no step in: $(cat "$workdir/set1.txt")"
  finish watch >/dev/null || true
  # Every delivery before that step carried 2 bits, every one from it on 1 bit: the change took
  # effect at a step boundary, in both directions at once.
  awk -v from="$from" '/^delivered/ {
      for (i = 1; i <= NF; i++) { if ($i == "tick") t = $(i+1); if ($i == "budget") b = $(i+1) + 0 }
      n++; if ((t < from && b != 2) || (t >= from && b != 1)) bad++
      if (t >= from) after++; else before++ }
    END { printf "deliveries %d (before %d, after %d), wrong budget %d\n", n, before, after, bad
          exit !(bad == 0 && before > 0 && after > 0) }' "$workdir/watch.log" ||
    fail "the budget did not change at tick $from"
  grep -q 'truncated' "$workdir/watch.log" || fail "no delivery marked truncated"
  "$ctl" --domain "$domain" channel show >"$workdir/show1.txt" || fail "show"
  trunc=$(grep -oE 'truncated [0-9]+' "$workdir/show1.txt" | head -1 | grep -oE '[0-9]+')
  ((trunc > 0)) || fail "no truncation counted: $(cat "$workdir/show1.txt")"
  # Impairments: erasure 0.25 and flips 0.1, measured over a whole second.
  "$ctl" --domain "$domain" channel set --bits 2 --erasure 0.25 --flip 0.1 >/dev/null || fail "set 2"
  sleep 3
  "$ctl" --domain "$domain" channel show >"$workdir/show2.txt" || fail "show 2"
  awk '/per second/ { for (i = 1; i <= NF; i++) { if ($i == "messages") m = $(i+1); if ($i == "bits") b = $(i+1);
                                                   if ($i == "erased") e = $(i+1); if ($i == "flipped") f = $(i+1) }
         printf "erasure %.4f (set 0.25), flips per carried bit %.4f (set 0.1), %d messages/s\n", e / m, f / b, m
         exit !(m > 1000 && e / m > 0.22 && e / m < 0.28 && f / b > 0.08 && f / b < 0.12) }' \
    "$workdir/show2.txt" || fail "impairment statistics: $(cat "$workdir/show2.txt")"
  echo "rate change at tick $from, $trunc truncations counted"
  ;;
switch)
  # Train B = 1 and 2, then greedy execution: when the budget drops to 1 the agents switch to
  # their B = 1 policy in the next step, and back when it rises.
  cat >"$workdir/exact.pbtxt" <<'CFG'
format_version: 1
environment { grid: 4 goal: 6 }
training { episodes: 1500 lanes: 4 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
codebook { q_source: EXACT }
CFG
  ctl="$build/tools/ctl/saic-ctl"
  start run 120 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/exact.pbtxt" \
    --scheme pac --bits 2 --seed 3 --rate-set "1 2" --greedy-episodes 3000000 --domain "$domain" \
    --out "$workdir/dds" --timeout-s 10
  await_log "$workdir/dds/agent1.log" 'greedy execution, trained B: 1 2' || fail "no greedy execution"
  sleep 1
  before=$("$ctl" --domain "$domain" channel show | grep -oE 'truncated [0-9]+' | head -1 | grep -oE '[0-9]+')
  "$ctl" --domain "$domain" channel set --bits 1 >"$workdir/set1.txt" || fail "set 1"
  down=$(grep -oE 'applied from tick [0-9]+' "$workdir/set1.txt" | grep -oE '[0-9]+$')
  sleep 1
  "$ctl" --domain "$domain" channel set --bits 2 >"$workdir/set2.txt" || fail "set 2"
  up=$(grep -oE 'applied from tick [0-9]+' "$workdir/set2.txt" | grep -oE '[0-9]+$')
  sleep 1
  after=$("$ctl" --domain "$domain" channel show | grep -oE 'truncated [0-9]+' | head -1 | grep -oE '[0-9]+')
  for a in 1 2; do
    grep -q "B = 1 from tick $((down + 1)) " "$workdir/dds/agent$a.log" ||
      fail "agent $a did not switch to B = 1 at tick $((down + 1)): $(grep 'B = ' "$workdir/dds/agent$a.log")"
    grep -q "B = 2 from tick $((up + 1)) " "$workdir/dds/agent$a.log" ||
      fail "agent $a did not switch back at tick $((up + 1))"
  done
  # Only the step of the change carries codes wider than the budget: 2 directions x 4 lanes
  # (a truncated episode's final observation may add one more per lane).
  n=$((after - before))
  ((n >= 1 && n <= 16)) || fail "$n truncations counted around the change (expected 1..16)"
  echo "switch: down at tick $down, agents at $((down + 1)); up at $up, agents at $((up + 1)); $n truncations"
  kill -TERM "${pid[run]}" 2>/dev/null || true  # (run-local.sh stops its processes)
  wait "${pid[run]}" 2>/dev/null || true
  # A budget per sender with three agents: `channel set --agent 2 --bits 1` carries agent 2's
  # codes under 1 bit and the others' under 2 (only agent 2's are truncated at the change). The
  # run trains B = 1 and 2 for all and the combination (2, 1, 2) of its config, so the largest
  # under every sender's budget is that one: agent 2 sends 1 bit from the next tick, the others
  # 2, and nothing is cut any more; back to 2 bits for all, B = 2 again.
  sed 's/^environment { grid: 4 goal: 6 }/environment { grid: 4 goal: 6 agents: 3 }/' \
    "$workdir/exact.pbtxt" >"$workdir/exact3.pbtxt"
  echo 'communication { combinations { bits: [2, 1, 2] } }' >>"$workdir/exact3.pbtxt"
  start run3 120 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/exact3.pbtxt" \
    --scheme pac --bits 2 --seed 3 --rate-set "1 2" --greedy-episodes 3000000 \
    --domain "$domain" --out "$workdir/dds3" --timeout-s 10
  await_log "$workdir/dds3/agent3.log" 'greedy execution, trained B: 1 2 2,1,2)' 90 "${pid[run3]}" ||
    fail "no greedy execution with three: $(tail -n 3 "$workdir"/dds3/*.log)"
  grep -q 'pac B = 2,1,2: J = ' "$workdir/dds3/coordinator.log" ||
    fail "the combination was not trained: $(grep 'J = ' "$workdir/dds3/coordinator.log")"
  sleep 1
  rc=0
  "$ctl" --domain "$domain" channel set --agent 4 --bits 1 >"$workdir/set4.txt" 2>&1 || rc=$?
  ((rc == 2)) || fail "--agent 4 of 3: exit $rc, expected 2: $(cat "$workdir/set4.txt")"
  grep -q 'the run has 3 agents' "$workdir/set4.txt" || fail "--agent 4 of 3: $(cat "$workdir/set4.txt")"
  before=$("$ctl" --domain "$domain" channel show | grep -oE 'truncated [0-9]+' | head -1 | grep -oE '[0-9]+')
  "$ctl" --domain "$domain" channel set --agent 2 --bits 1 >"$workdir/set3_1.txt" || fail "set --agent 2 1"
  grep -q 'budget 1 bits (per sender 2,1,2)' "$workdir/set3_1.txt" || fail "set --agent 2: $(cat "$workdir/set3_1.txt")"
  down=$(grep -oE 'applied from tick [0-9]+' "$workdir/set3_1.txt" | grep -oE '[0-9]+$')
  # What the team earns under (2, 1, 2): the progress samples' returns (a window's episodes
  # that began after the switch) against the exact J of that combination's policies.
  start progress3 20 "$ctl" --domain "$domain" echo saic_progress --count 0 --seconds 4
  sleep 1
  "$ctl" --domain "$domain" channel show >"$workdir/show3.txt" || fail "channel show"
  grep -q 'budget 1 bits (per sender 2,1,2)' "$workdir/show3.txt" || fail "channel show: $(cat "$workdir/show3.txt")"
  mid=$(grep -oE 'truncated [0-9]+' "$workdir/show3.txt" | head -1 | grep -oE '[0-9]+')
  "$ctl" --domain "$domain" status >"$workdir/status3.txt" || fail "status"
  bits3=$(awk 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "bits") c = i }
               $1 ~ /^agent[123]$/ { printf "%s=%s ", $1, $c }' "$workdir/status3.txt")
  [[ $bits3 == "agent1=2 agent2=1 agent3=2 " ]] || fail "status widths '$bits3': $(cat "$workdir/status3.txt")"
  grep -q '^budgets per sender: 2,1,2 (budget 1 bits, settings version' "$workdir/status3.txt" ||
    fail "status shows no budgets per sender: $(cat "$workdir/status3.txt")"
  sleep 1
  late=$("$ctl" --domain "$domain" channel show | grep -oE 'truncated [0-9]+' | head -1 | grep -oE '[0-9]+')
  ((late == mid)) || fail "codes still cut under the combination 2,1,2: $mid then $late truncations"
  finish progress3 >/dev/null || fail "no progress samples: $(cat "$workdir/progress3.log")"
  j212=$(grep -oE 'pac B = 2,1,2: J = [0-9.]+' "$workdir/dds3/coordinator.log" | awk '{ print $NF }')
  # (episodes last at most step_cap = 100 steps: a window after tick down + 102 is all (2, 1, 2);
  # the spread of the window means gives the returns' standard deviation)
  awk -v from=$((down + 102)) -v want="$j212" '/^progress run 1 phase .* kind greedy_execution / {
         for (i = 1; i < NF; ++i) v[$i] = $(i + 1)
         if (prev > from && v["ended"] > 0) { n[++w] = v["ended"]; m[w] = v["mean_return"]; total += n[w]; sum += n[w] * m[w] }
         prev = v["tick"] + 0 }
       END { if (w < 6 || total < 500) { print "too few windows after the switch: " w ", " total " episodes"; exit 1 }
             mean = sum / total
             for (k = 1; k <= w; ++k) ss += n[k] * (m[k] - mean) ^ 2
             se = sqrt(ss / (w - 1) / total) + 1e-4 * want  # (+ the 4 places the means are printed to)
             printf "greedy execution under 2,1,2: mean return %.4f over %d episodes (%d windows), exact J %.4f, se %.4f\n", mean, total, w, want, se
             exit !(mean - want < 5 * se && want - mean < 5 * se) }' "$workdir/progress3.log" >"$workdir/mc3.txt" ||
    fail "$(cat "$workdir/mc3.txt")"
  cat "$workdir/mc3.txt"
  "$ctl" --domain "$domain" channel set --agent 2 --bits 2 >"$workdir/set3_2.txt" || fail "set --agent 2 2"
  up=$(grep -oE 'applied from tick [0-9]+' "$workdir/set3_2.txt" | grep -oE '[0-9]+$')
  grep -q "budget 2 bits, erasure" "$workdir/set3_2.txt" || fail "back to one budget: $(cat "$workdir/set3_2.txt")"
  grep -q "settings version .* from tick $down: budget 1 bits (per sender 2,1,2)" "$workdir/dds3/channel.log" ||
    fail "the channel's log: $(grep settings "$workdir/dds3/channel.log")"
  for a in 1 2 3; do
    grep -q "B = 2,1,2 from tick $((down + 1)) (budget 2,1,2)" "$workdir/dds3/agent$a.log" ||
      fail "agent $a did not switch to 2,1,2 at tick $((down + 1)): $(grep 'B = ' "$workdir/dds3/agent$a.log")"
    grep -q "B = 2 from tick $((up + 1)) (budget 2)" "$workdir/dds3/agent$a.log" ||
      fail "agent $a did not switch back at tick $((up + 1)): $(grep 'B = ' "$workdir/dds3/agent$a.log")"
  done
  # At the change only agent 2's 2-bit codes were cut, once per receiver: 2 x 4 lanes (final
  # observations may add one per lane), where one budget of 1 for all would cut 3 x 2 x 4.
  n=$((mid - before))
  ((n >= 1 && n <= 16)) || fail "$n truncations with agent 2 at 1 bit (expected 1..16, only its codes)"
  echo "switch, three agents: agent 2 at 1 bit from tick $down ($n truncations), the combination 2,1,2 from $((down + 1)); back at $up, B = 2 from $((up + 1))"
  ;;
progress)
  ctl="$build/tools/ctl/saic-ctl"
  # pac B = 1 and 2 (the run's result: B = 2), then greedy execution with both.
  start run 120 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --scheme pac --bits 2 --rate-set "1 2" --episodes 4000 --greedy-episodes 3000000 --seed 3 \
    --domain "$domain" --out "$workdir/dds" --timeout-s 20
  # Every progress sample from the start to greedy execution (best effort: from when it matched).
  start progress 60 "$ctl" --domain "$domain" echo saic_progress --count 0 --seconds 25
  await_log "$workdir/dds/agent1.log" 'greedy execution, trained B: 1 2' 90 "${pid[run]}" ||
    fail "no greedy execution: $(tail -n 3 "$workdir"/dds/*.log)"
  sleep 1.5  # a status report of the phase (about once a second)
  # The width each agent uses: B = 2 (the largest trained <= the budget 2), then 1.
  agent_bits() {  # agent_bits FILE: "agent1=B agent2=B" from the status table's bits column
    awk 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "bits") c = i }
         $1 ~ /^agent[12]$/ { printf "%s=%s ", $1, $c }' "$1"
  }
  "$ctl" --domain "$domain" status >"$workdir/status2.txt" || fail "status"
  [[ $(agent_bits "$workdir/status2.txt") == "agent1=2 agent2=2 " ]] ||
    fail "status widths '$(agent_bits "$workdir/status2.txt")', expected 2: $(cat "$workdir/status2.txt")"
  "$ctl" --domain "$domain" channel set --bits 1 >/dev/null || fail "channel set --bits 1"
  await_log "$workdir/dds/agent2.log" 'B = 1 from tick' 20 || fail "agent 2 did not switch to B = 1"
  sleep 1.5
  "$ctl" --domain "$domain" status >"$workdir/status1.txt" || fail "status"
  [[ $(agent_bits "$workdir/status1.txt") == "agent1=1 agent2=1 " ]] ||
    fail "status widths '$(agent_bits "$workdir/status1.txt")', expected 1: $(cat "$workdir/status1.txt")"
  grep -q '^progress run 1 phase [0-9]* kind greedy_execution ' "$workdir/status1.txt" ||
    fail "status shows no progress of greedy execution: $(cat "$workdir/status1.txt")"
  # The results (durable: all of them, though written before this reader existed).
  "$ctl" --domain "$domain" results >"$workdir/results.txt" || fail "results: $(cat "$workdir/results.txt")"
  for row in "centralized 0" "pac 1" "pac 2"; do
    awk -v s="${row% *}" -v b="${row#* }" '$2 == s && $3 == b { ok = 1 } END { exit !ok }' \
      "$workdir/results.txt" || fail "results lack $row: $(cat "$workdir/results.txt")"
  done
  # The run's result as the coordinator's result line (and its result file) says it.
  line=$(grep -E '^scheme pac bits 2 seed 3: objective' "$workdir/dds/coordinator.log") ||
    fail "no result line in coordinator.log"
  want=$(sed -E 's/.*objective ([0-9.]+) normalized ([0-9.]+) .*/\1 \2/' <<<"$line")
  got=$(awk '$2 == "pac" && $3 == 2 && /the run.s result/ { print $4, $6 }' "$workdir/results.txt")
  [[ -n $got && $got == "$want" ]] || fail "results say J, J/J* '$got', the result line '$want'"
  json=$(tr -d ' \n' <"$workdir/dds/result.json")
  jf=$(grep -oE '"objective":[0-9.e+-]+' <<<"$json" | cut -d: -f2)
  awk -v a="$jf" -v b="${want% *}" 'BEGIN { exit !(a - b < 1e-9 && b - a < 1e-9) }' ||
    fail "result.json's objective $jf, saic_result's ${want% *}"
  finish progress >/dev/null || fail "no progress samples: $(cat "$workdir/progress.log")"
  # Per phase: episodes done never decrease, mean returns within [0, R2 = 10], and windows
  # with ended episodes; at least one learning phase seen with several samples.
  awk '/^progress run 1 phase/ {
         for (i = 1; i < NF; ++i) v[$i] = $(i + 1)
         phase = v["phase"]; kind = v["kind"]; done = v["episodes_done"]; n = v["ended"] + 0
         mean = v["mean_return"] + 0; ++samples[phase]
         if (phase in last && done + 0 < last[phase]) { print "episodes done fell in phase " phase; bad = 1 }
         last[phase] = done + 0
         if (mean < 0 || mean > 10) { print "mean return " mean " in phase " phase; bad = 1 }
         if (n > 0) ++windows[phase]
         if (kind != "greedy_execution" && samples[phase] >= 3) learning = 1
       }
       END { for (p in samples) printf "phase %s: %d samples, %d windows with episodes\n", p, samples[p], windows[p]
             if (!learning) print "no learning phase with 3 samples"
             for (p in samples) if (windows[p] == 0 && samples[p] >= 3) { print "phase " p ": no episodes ended"; bad = 1 }
             exit bad || !learning }' "$workdir/progress.log" >"$workdir/progress_check.txt" ||
    fail "progress: $(cat "$workdir/progress_check.txt"); $(head -n 5 "$workdir/progress.log")"
  echo "progress: $(tr '\n' ';' <"$workdir/progress_check.txt") widths 2 then 1 in status;" \
    "results: $(grep -c . "$workdir/results.txt") lines, the run's J/J* $got"
  ;;
*)
  fail "unknown case $case_name"
  ;;
esac
