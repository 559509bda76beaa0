#!/usr/bin/env bash
# Chaos: a resumable run (launch/run-local.sh --checkpoint-dir --restart) while a seeded script
# kill -9s a randomly chosen process at random moments, at least KILLS times, every process
# (environment, channel, both agents, the coordinator) at least once; run-local.sh starts each
# victim again and the coordinator resumes the run from the common checkpoint. The final
# Q-tables, codebooks and objective must be identical to saic-lab train's (which equal the
# uninterrupted run's: dds_system_equivalence), and the uninterrupted run is timed beside it
# for the time lost.
#   chaos_test.sh ROOT BUILD_DIR DOMAIN [KILLS=20] [SEED=1]
root=$1 build=$2 domain=$3 kills=${4:-20} seed=${5:-1}
source "$(dirname "$0")/lib.sh"

cat >"$workdir/chaos.pbtxt" <<'CFG'
format_version: 1
name: "chaos"
environment { grid: 4 goal: 6 }
training { episodes: 60000 lanes: 4 }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG
# SAIC with the rate set {1, 2}: phase 1 (centralized), phase 2 for B = 1 and B = 2
# (decentralized), greedy execution; the files compared are the B = 2 run's. Greedy execution
# (300k episodes, about 15 s) is long enough for the last kills to come before the run's end
# (with 20000 episodes a fresh-clone CI run once ended after 19 kills).
run=(bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/chaos.pbtxt"
     --scheme saic --bits 2 --rate-set "1 2" --greedy-episodes 300000 --seed 3 --domain "$domain"
     --timeout-s 20 --checkpoint-every 500)

# The uninterrupted run (checkpoints on, nobody killed): its time is the reference.
t0=$(date +%s.%N)
start calm 300 "${run[@]}" --out "$workdir/calm" --checkpoint-dir "$workdir/calm_ckpt" --restart
finish calm >/dev/null || fail "the uninterrupted run failed: $(tail -n 3 "$workdir"/calm/*.log)"
calm_s=$(echo "$(date +%s.%N) - $t0" | bc)

# The chaos run.
t0=$(date +%s.%N)
start chaos 600 "${run[@]}" --out "$workdir/chaos" --checkpoint-dir "$workdir/chaos_ckpt" \
  --restart --max-restarts $((3 * kills))
names=(environment channel agent1 agent2 coordinator)
pattern() {  # the process's command line
  case $1 in
    environment) echo "saic-environment .*--domain $domain " ;;
    channel) echo "saic-channel .*--domain $domain " ;;
    agent1) echo "saic-agent --id 1 .*--domain $domain " ;;
    agent2) echo "saic-agent --id 2 .*--domain $domain " ;;
    coordinator) echo "saic-coordinator .*--domain $domain " ;;
  esac
}
log=$workdir/chaos/coordinator.log
# Controls started so far (the coordinator's log is appended to across its restarts), and the
# kind of the last one.
starts() {  # (0 before the log exists)
  local n
  n=$(grep -c 'started (' "$log" 2>/dev/null) || true
  echo "${n:-0}"
}
kind_now() { grep -o 'started ([a-z_]*' "$log" 2>/dev/null | tail -1 | sed 's/.*(//'; }
alive() { kill -0 "${pid[chaos]}" 2>/dev/null; }
RANDOM=$seed
# Every process once, in a random order, then random choices.
order=("${names[@]}")
for ((i = ${#order[@]} - 1; i > 0; i--)); do
  j=$((RANDOM % (i + 1))) t=${order[i]}
  order[i]=${order[j]} order[j]=$t
done
while ((${#order[@]} < kills)); do order+=("${names[RANDOM % 5]}"); done
# The first 40 % of the kills in the centralized phase (phase 1), the rest once the
# decentralized phases have begun. After each kill the script waits for the run to resume
# (a new control started) and then lets it run 0.6 to 1.6 s, more than a checkpoint interval:
# the run moves on between kills, however slow the machine.
first_part=$((kills * 2 / 5))
for _ in $(seq 1 300); do (($(starts) > 0)) && break; alive || break; sleep 0.1; done
done_kills=0
declare -A hit=() in_phase=()
for victim in "${order[@]}"; do
  sleep "$(printf '0.%03d' $((600 + RANDOM % 400)))"
  sleep "$(printf '0.%03d' $((RANDOM % 600)))"
  if ((done_kills == first_part)); then  # on to the decentralized phases
    for _ in $(seq 1 3000); do [[ $(kind_now) == centralized ]] || break; alive || break; sleep 0.1; done
    sleep 0.5
  fi
  alive || break
  victim_pid=""
  for _ in $(seq 1 50); do  # it may be starting again after the previous kill
    victim_pid=$(pgrep -f "$(pattern "$victim")" | head -1 || true)
    [[ -n $victim_pid ]] && break
    sleep 0.1
  done
  [[ -n $victim_pid ]] || fail "$victim is not running (after $done_kills kills)"
  kind=$(kind_now)
  before=$(starts)
  kill -KILL "$victim_pid" 2>/dev/null || continue
  done_kills=$((done_kills + 1))
  hit[$victim]=$((${hit[$victim]:-0} + 1))
  in_phase[$kind]=$((${in_phase[$kind]:-0} + 1))
  printf 'kill %2d: %-11s at %5.1f s, in the %s phase\n' "$done_kills" "$victim" \
    "$(echo "$(date +%s.%N) - $t0" | bc)" "$kind"
  # Resumed: a control started after the kill (or the run is over).
  for _ in $(seq 1 600); do (($(starts) > before)) && break; alive || break; sleep 0.1; done
  alive && (($(starts) <= before)) && fail "no control started within 60 s of kill $done_kills"
done
finish chaos >"$workdir/chaos.out" || fail "the chaos run failed: $(tail -n 20 "$workdir/chaos.out")"
chaos_s=$(echo "$(date +%s.%N) - $t0" | bc)
((done_kills >= kills)) || fail "the run ended after $done_kills kills, fewer than $kills"
for n in "${names[@]}"; do ((${hit[$n]:-0} > 0)) || fail "$n was never killed"; done
for k in centralized decentralized; do
  ((${in_phase[$k]:-0} > 0)) || fail "no kill in the $k phase"
done

# The result: saic-lab's, file by file, and the same objective.
"$build/tools/lab/saic-lab" train --config "$workdir/chaos.pbtxt" --scheme saic --bits 2 --seed 3 \
  --lanes 4 --out "$workdir/lab" >"$workdir/lab.out" 2>&1 || fail "saic-lab train"
files=0
for path in "$workdir/lab"/*.pb; do
  f=$(basename "$path")
  [[ $f == result.pb ]] && continue
  cmp "$path" "$workdir/chaos/$f" || fail "$f differs from saic-lab's (or is missing)"
  cmp "$path" "$workdir/calm/$f" || fail "$f of the uninterrupted run differs"
  files=$((files + 1))
done
((files == 5)) || fail "$files files compared, expected 5"
# Greedy execution's returns, appended as they come and cut back on resume: the same file.
cmp "$workdir/calm/greedy_execution_returns.csv" "$workdir/chaos/greedy_execution_returns.csv" ||
  fail "greedy_execution_returns.csv differs from the uninterrupted run's"
lab=$(grep -o 'objective [0-9.]*' "$workdir/lab.out")
dds=$(grep -o 'objective [0-9.]*' "$workdir/chaos/coordinator.log" | tail -1)
[[ -n $lab && $lab == "$dds" ]] || fail "objective '$dds' after the kills vs '$lab' in-process"
resumes=$(grep -c 'the phase resumes from tick' "$workdir/chaos/coordinator.log" || true)
restarted=$(grep -c 'starting it again' "$workdir/chaos.out" || true)
echo "chaos: $done_kills kills survived (environment ${hit[environment]:-0}, channel" \
  "${hit[channel]:-0}, agent1 ${hit[agent1]:-0}, agent2 ${hit[agent2]:-0}, coordinator" \
  "${hit[coordinator]:-0}; in the centralized phase ${in_phase[centralized]:-0}, the" \
  "decentralized ${in_phase[decentralized]:-0}, greedy execution ${in_phase[greedy_execution]:-0})," \
  "$restarted restarts, $resumes holds and resumptions"
printf 'chaos: %.1f s with the kills, %.1f s uninterrupted: %.1f s lost (%.2f s per kill)\n' \
  "$chaos_s" "$calm_s" "$(echo "$chaos_s - $calm_s" | bc)" "$(echo "($chaos_s - $calm_s) / $done_kills" | bc -l)"
echo "chaos: $files Q-table and codebook files identical to saic-lab train's and to the" \
  "uninterrupted run's, greedy_execution_returns.csv to the uninterrupted run's; $dds"
