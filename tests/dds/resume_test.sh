#!/usr/bin/env bash
# Resumed greedy execution and checkpoint sizes: a resumable run (launch/run-local.sh
# --checkpoint-dir --restart) of SAIC with the rate set {1, 2} and greedy execution, once
# uninterrupted and once with the environment kill -9ed during greedy execution, after some of
# that phase's checkpoints. The resumed environment cuts greedy_execution_returns.csv back to
# the length its checkpoint recorded and goes on from there: the file, the Q-tables and the
# codebooks equal the uninterrupted run's byte for byte. Every checkpoint file seen during both
# runs is sampled: within one phase of one process, a checkpoint late in the phase is at most
# 256 bytes larger than an early one (varints of counters and episode numbers grow, a lane may
# hold a final observation; format 3's environment checkpoints grew by 4 bytes per episode).
# In the killed run, a `saic-ctl channel set --agent 2 --bits 3` (agent 1 keeps the budget 2 it
# had, agent 2's 2-bit codes fit under 3, so the agents keep B = 2) precedes the kill, and once
# the run has resumed the channel is kill -9ed too: the restarted channel applies the settings
# of its run state, budgets per sender included, and still names the request that set them (the
# setter's id), and the files stay the uninterrupted run's.
#   resume_test.sh ROOT BUILD_DIR DOMAIN
root=$1 build=$2 domain=$3
source "$(dirname "$0")/lib.sh"

cat >"$workdir/resume.pbtxt" <<'CFG'
format_version: 1
name: "resume"
environment { grid: 4 goal: 6 }
training { episodes: 6000 lanes: 4 }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG
run=(bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/resume.pbtxt"
     --scheme saic --bits 2 --rate-set "1 2" --greedy-episodes 40000 --seed 3 --domain "$domain"
     --timeout-s 20 --checkpoint-every 200 --restart)

# sample NAME: every checkpoint file's path and size, as they come, into $workdir/NAME.sizes.
sample() {
  local dir=$workdir/$1_ckpt
  mkdir -p "$dir"
  while :; do
    stat -c '%n %s' "$dir"/*/*.ckpt 2>/dev/null || true
    sleep 0.05
  done >"$workdir/$1.sizes" &
  children+=($!)
}

sample calm
start calm 240 "${run[@]}" --out "$workdir/calm" --checkpoint-dir "$workdir/calm_ckpt"
finish calm >/dev/null || fail "the uninterrupted run failed: $(tail -n 3 "$workdir"/calm/*.log)"

sample killed
start killed 300 "${run[@]}" --out "$workdir/killed" --checkpoint-dir "$workdir/killed_ckpt"
log=$workdir/killed/coordinator.log
alive() { kill -0 "${pid[killed]}" 2>/dev/null; }
for _ in $(seq 1 1800); do
  grep -q 'started (greedy_execution' "$log" 2>/dev/null && break
  alive || fail "the run ended before greedy execution"
  sleep 0.1
done
grep -q 'started (greedy_execution' "$log" || fail "no greedy execution within 180 s"
ctl=$build/tools/ctl/saic-ctl
"$ctl" --domain "$domain" channel set --agent 2 --bits 3 >"$workdir/set.txt" ||
  fail "channel set: $(cat "$workdir/set.txt")"
chan_log=$workdir/killed/channel.log
applied=$(grep -o 'settings version 1 (request [0-9a-f]*) from tick' "$chan_log" | head -1)
request=$(sed -n 's/.*(request \([0-9a-f]*\)).*/\1/p' <<<"$applied")
[[ -n $request && $request != 0 ]] || fail "the channel logged no request id: $(grep settings "$chan_log")"
# Greedy execution's purpose: the phase of the uninterrupted run's last checkpoints (a store
# keeps only its newest phase's).
greedy=$(ls "$workdir/calm_ckpt/environment" | sed -n 's/-.*\.ckpt$//p' | sort -u)
[[ $greedy =~ ^[0-9a-f]{16}$ ]] || fail "no single phase in the uninterrupted run's last checkpoints: $greedy"
env_dir=$workdir/killed_ckpt/environment
ticks_of_greedy() {  # the ticks of the environment's checkpoints of greedy execution, newest last
  ls "$env_dir" | sed -n "s/^$greedy-0*\([0-9]*\)\.ckpt$/\1/p" | sort -n
}
kill_at() {  # kill_at TICK NAME: kill -9 saic-NAME once greedy execution's checkpoints reach TICK
  for _ in $(seq 1 600); do
    (($(ticks_of_greedy | tail -1) + 0 >= $1)) && break
    alive || fail "the run ended before its greedy execution reached tick $1"
    sleep 0.05
  done
  victim=$(pgrep -f "saic-$2 .*--domain $domain " | head -1 || true)
  [[ -n $victim ]] || fail "the $2 is not running"
  kill -KILL "$victim"
}
kill_at 1000 environment
echo "killed the environment in greedy execution, its newest checkpoint of the phase at tick $(ticks_of_greedy | tail -1)"
await_log "$log" 'the phase resumes from tick' 60 || fail "the coordinator did not resume the phase"
kill_at $(($(ticks_of_greedy | tail -1) + 400)) channel
echo "killed the channel in greedy execution after its settings version 1 (request $request)"
finish killed >"$workdir/killed.out" || fail "the resumed run failed: $(tail -n 20 "$workdir/killed.out")"

grep -q 'the phase resumes from tick' "$log" || fail "the coordinator did not resume the phase"
grep -q "settings version 1 (request $request) from before the restart" "$chan_log" ||
  fail "the restarted channel did not restore request $request: $(grep settings "$chan_log")"
(($(grep -c "settings version 1 (request $request) from tick [0-9]*: budget 2 bits (per sender 2,3)" "$chan_log") >= 2)) ||
  fail "the restarted channel did not apply version 1 (budgets 2,3) as request $request: $(grep settings "$chan_log")"
cut=$(grep -h 'greedy_execution_returns.csv cut back' "$workdir/killed/environment.log" | tail -1)
[[ -n $cut ]] || fail "the restarted environment did not cut greedy_execution_returns.csv back"
echo "resumed: ${cut#*environment: }"
cmp "$workdir/calm/greedy_execution_returns.csv" "$workdir/killed/greedy_execution_returns.csv" ||
  fail "greedy_execution_returns.csv differs from the uninterrupted run's"
rows=$(($(wc -l <"$workdir/killed/greedy_execution_returns.csv") - 1))
((rows == 40000)) || fail "$rows greedy episodes in the file, not 40000"
same_files "$workdir/calm" "$workdir/killed" "the resumed run"
((compared == 5)) || fail "$compared files compared, expected 5"
echo "greedy_execution_returns.csv ($rows episodes) and $compared Q-table and codebook files identical to the uninterrupted run's"

# Sizes: per process and phase, the range of sizes over the checkpoints seen.
sort -u "$workdir/calm.sizes" "$workdir/killed.sizes" | awk '
  { n = split($1, p, "/"); name = p[n]; who = p[n - 1]; split(name, q, "-"); sub(/\.ckpt$/, "", q[2])
    key = who " " q[1]; tick = q[2] + 0; size = $2
    if (!(key in lo_t) || tick < lo_t[key]) { lo_t[key] = tick; lo_s[key] = size }
    if (!(key in hi_t) || tick > hi_t[key]) { hi_t[key] = tick; hi_s[key] = size }
    if (!(key in min) || size < min[key]) min[key] = size
    if (!(key in max) || size > max[key]) max[key] = size }
  END {
    for (k in min) {
      printf "%-30s tick %6d: %7d bytes, tick %6d: %7d bytes (range %d)\n", k, lo_t[k], lo_s[k], hi_t[k], hi_s[k], max[k] - min[k]
      if (max[k] - min[k] > 256) { print "  grows: " k; bad = 1 }
      if (k ~ /^environment / && hi_t[k] >= 5 * lo_t[k]) far++
    }
    if (bad) exit 1
    if (far < 2) { print "fewer than two environment phases sampled far apart"; exit 1 }
  }' | sort || fail "a checkpoint grows with the episodes of its phase (see above)"
echo "PASS"
