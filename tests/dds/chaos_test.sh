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
training { episodes: 40000 lanes: 4 }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG
run=(bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/chaos.pbtxt"
     --scheme saic --bits 2 --seed 3 --domain "$domain" --timeout-s 20 --checkpoint-every 500)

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
RANDOM=$seed
# Every process once, in a random order, then random choices.
order=("${names[@]}")
for ((i = ${#order[@]} - 1; i > 0; i--)); do
  j=$((RANDOM % (i + 1))) t=${order[i]}
  order[i]=${order[j]} order[j]=$t
done
# Then random choices, until KILLS kills and both phases (centralized, decentralized) were hit
# (at most 2 KILLS).
while ((${#order[@]} < 2 * kills)); do order+=("${names[RANDOM % 5]}"); done
sleep 2  # the run under way
done_kills=0
declare -A hit=() in_phase=()
for victim in "${order[@]}"; do
  ((done_kills >= kills && ${in_phase[centralized]:-0} > 0 && ${in_phase[decentralized]:-0} > 0)) &&
    break
  # A random moment: 0.3 to 1.8 s after the last kill.
  sleep "$(printf '0.%03d' $((RANDOM % 1000)))"
  sleep "$(printf '0.%03d' $((300 + RANDOM % 500)))"
  kill -0 "${pid[chaos]}" 2>/dev/null || break
  victim_pid=""
  for _ in $(seq 1 50); do  # it may be starting again after the previous kill
    victim_pid=$(pgrep -f "$(pattern "$victim")" | head -1 || true)
    [[ -n $victim_pid ]] && break
    sleep 0.1
  done
  [[ -n $victim_pid ]] || fail "$victim is not running (after $done_kills kills)"
  phase=$(grep -o 'phase [0-9]* started ([a-z_]*' "$workdir/chaos/coordinator.log" | tail -1 || true)
  kill -KILL "$victim_pid" 2>/dev/null || continue
  done_kills=$((done_kills + 1))
  hit[$victim]=$((${hit[$victim]:-0} + 1))
  kind=${phase##*(}
  in_phase[$kind]=$((${in_phase[$kind]:-0} + 1))
  printf 'kill %2d: %-11s at %5.1f s (coordinator: %s)\n' "$done_kills" "$victim" \
    "$(echo "$(date +%s.%N) - $t0" | bc)" "$phase"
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
lab=$(grep -o 'objective [0-9.]*' "$workdir/lab.out")
dds=$(grep -o 'objective [0-9.]*' "$workdir/chaos/coordinator.log" | tail -1)
[[ -n $lab && $lab == "$dds" ]] || fail "objective '$dds' after the kills vs '$lab' in-process"
resumes=$(grep -c 'the phase resumes from tick' "$workdir/chaos/coordinator.log" || true)
restarted=$(grep -c 'starting it again' "$workdir/chaos.out" || true)
echo "chaos: $done_kills kills survived (environment ${hit[environment]:-0}, channel" \
  "${hit[channel]:-0}, agent1 ${hit[agent1]:-0}, agent2 ${hit[agent2]:-0}, coordinator" \
  "${hit[coordinator]:-0}; in the centralized phase ${in_phase[centralized]}, in the" \
  "decentralized ${in_phase[decentralized]}), $restarted restarts, $resumes holds and resumptions"
printf 'chaos: %.1f s with the kills, %.1f s uninterrupted: %.1f s lost (%.2f s per kill)\n' \
  "$chaos_s" "$calm_s" "$(echo "$chaos_s - $calm_s" | bc)" "$(echo "($chaos_s - $calm_s) / $done_kills" | bc -l)"
echo "chaos: $files Q-table and codebook files identical to saic-lab train's and to the" \
  "uninterrupted run's; $dds"
