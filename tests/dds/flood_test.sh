#!/usr/bin/env bash
# dds_flood: a participant that is not one of the run's joins after the start handshake and, for
# 30 s, writes as fast as it can well-formed samples (the run's own, altered, under the run's own
# keys: what a reader would believe but for the pinned writers) and malformed ones on every topic
# the system uses, in every partition (saic_dds_peer --role flood, flood.h). The run completes
# with the Q-table and codebook files of saic-lab's, every process counts the flood's samples as
# foreign_writer drops, and no process's RSS grows by more than 10 % while it lasts (sampled
# every second from /proc, against its value when the flood began; the limit is not checked
# under a sanitizer, whose allocator keeps freed memory).
#
#   flood_test.sh ROOT BUILD DOMAIN SANITIZED [--baseline]
# SANITIZED: ON when built with the sanitizers (the RSS limit is then reported, not checked).
# --baseline: the same run without the flood first, for the lane-steps/s against the flood's.
root=$1 build=$2 domain=$3 sanitized=$4 baseline=${5:-}
source "$(dirname "$0")/lib.sh"

cp "$root/tests/data/small.pbtxt" "$workdir/small.pbtxt"
# 60000 episodes: phase 1 outlasts the 30 s flood here; with the sanitizers (3-5 times slower)
# fewer, and the flood goes on into the later phases.
episodes=60000 flood_s=30
[[ $sanitized == ON ]] && episodes=20000
names=(environment channel agent1 agent2 coordinator)
run_args=(--config "$workdir/small.pbtxt" --scheme pac --bits 1 --seed 3 --episodes $episodes
          --lanes 4 --domain "$domain" --timeout-s 60)

# The lane-steps/s of a run's phase 1 (decentralized, the longest), from the environment's
# line at the phase's end.
rate() { grep -o 'phase 1 done, .* [0-9]* lane-steps/s' "$1" | grep -o '[0-9]* lane-steps/s' | awk '{ print $1 }'; }

if [[ $baseline == --baseline ]]; then
  start quiet 300 bash "$root/launch/run-local.sh" --build "$build" "${run_args[@]}" --out "$workdir/quiet"
  finish quiet >/dev/null || fail "the run without a flood failed: $(tail -n 3 "$workdir"/quiet/*.log)"
fi

start run 300 bash "$root/launch/run-local.sh" --build "$build" "${run_args[@]}" --out "$workdir/dds"
# After the handshake (each process names its peers' participants) and with phase 1 under way.
await_log "$workdir/dds/environment.log" 'phase 1 (' 120 "${pid[run]}" || fail "the run did not reach phase 1"
pids=()
for n in "${names[@]}"; do
  pattern="saic-$n .*--domain $domain "
  [[ $n == agent* ]] && pattern="saic-agent --id ${n#agent} .*--domain $domain "
  p=$(pgrep -f -- "$pattern" | head -n 1)
  [[ -n $p ]] || fail "no pid for $n ($pattern)"
  pids+=("$p")
done
rss() { awk '/^VmRSS/ { print $2 }' "/proc/$1/status" 2>/dev/null || echo 0; }
declare -A rss0 rssmax
for i in "${!names[@]}"; do rss0[${names[$i]}]=$(rss "${pids[$i]}"); rssmax[${names[$i]}]=${rss0[${names[$i]}]}; done
start flood $((flood_s + 30)) "$build/tests/dds/saic_dds_peer" --role flood --domain "$domain" --seconds $flood_s
for _ in $(seq 1 $((flood_s + 2))); do
  kill -0 "${pid[flood]}" 2>/dev/null || break
  line=
  for i in "${!names[@]}"; do
    r=$(rss "${pids[$i]}")
    line+=" $r"
    ((r > rssmax[${names[$i]}])) && rssmax[${names[$i]}]=$r
  done
  echo "$line" >>"$workdir/rss.txt"  # kB, per second: ${names[*]}
  sleep 1
done
finish flood >/dev/null || fail "the flood failed: $(tail -n 5 "$workdir/flood.log")"
grep 'flood: run' "$workdir/flood.log"
finish run >/dev/null || fail "the run under the flood failed: $(tail -n 3 "$workdir"/dds/*.log)"

"$build/tools/lab/saic-lab" train "${run_args[@]:0:10}" --out "$workdir/lab" >"$workdir/lab.out" 2>&1 ||
  fail "saic-lab train: $(tail -n 3 "$workdir/lab.out")"
same_files "$workdir/lab" "$workdir/dds" "the run under the flood"
lab=$(grep -o 'objective [0-9.]*' "$workdir/lab.out")
dds=$(grep -o 'objective [0-9.]*' "$workdir/dds/coordinator.log" | tail -1)
[[ -n $lab && $lab == "$dds" ]] || fail "objective '$dds' under the flood vs '$lab' in-process"

# Every process dropped the flood's samples as foreign (the status it names shows them too).
for n in "${names[@]}"; do
  grep -q 'foreign_writer' "$workdir/dds/$n.log" || fail "$n counted no foreign_writer drop: $(grep dropped "$workdir/dds/$n.log" | head -n 3)"
done
for n in "${names[@]}"; do
  growth=$(awk -v a="${rss0[$n]}" -v b="${rssmax[$n]}" 'BEGIN { printf "%.1f", (a > 0 ? 100 * (b - a) / a : 0) }')
  echo "$n: RSS ${rss0[$n]} kB when the flood began, at most ${rssmax[$n]} kB during it (+$growth %)"
  [[ $sanitized == ON ]] && continue
  awk -v g="$growth" 'BEGIN { exit !(g <= 10) }' || fail "$n's RSS grew by $growth % during the flood"
done
with=$(rate "$workdir/dds/environment.log")
echo "flood: lane-steps/s of phase 1 under the flood: ${with:-?}"
if [[ $baseline == --baseline ]]; then
  without=$(rate "$workdir/quiet/environment.log")
  echo "flood: without it: ${without:-?} (ratio $(awk -v a="$with" -v b="$without" 'BEGIN { printf "%.2f", (b > 0 ? a / b : 0) }'))"
fi
echo "flood: the run completed as saic-lab's ($dds, $compared files identical) under $flood_s s of flood"
