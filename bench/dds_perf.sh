#!/usr/bin/env bash
# DDS performance, measured side by side in one run on this machine (loopback only):
#   1. ddsperf's loopback round trip (the floor: one lockstep step needs about two round trips
#      on its critical path, environment -> agent -> channel -> agent -> environment);
#   2. our lockstep steps/s over DDS at L = 1 and L = 64 lanes, in the centralized phase
#      (environment <-> coordinator) and the decentralized phase (the full agent/channel path).
# Usage: bench/dds_perf.sh [build dir] [episodes]   (about 1 minute with the default 20000)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
episodes=${2:-20000}
work=$(mktemp -d -t saic_dds_perf.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; [[ -n ${SAIC_KEEP:-} ]] || rm -rf "$work"' EXIT
export CYCLONEDDS_URI="file://$root/launch/dds/loopback.xml"
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"

# 1. ddsperf ping-pong on its own domain, 10 s.
ddsperf -D 14 -i 149 pong >/dev/null 2>&1 &
pong=$!
ddsperf -D 10 -i 149 ping >"$work/ping.txt" 2>&1 || true
kill "$pong" 2>/dev/null || true
# ddsperf prints "... 50% 15.2us ..." once a second; take the last median.
median_us=$(grep -oE '50% [0-9.]+us' "$work/ping.txt" | tail -1 | sed -E 's/50% ([0-9.]+)us/\1/' || true)
echo "ddsperf: median half round trip ${median_us:-?} us (ddsperf prints half the round trip)"
if [[ -n ${median_us:-} ]]; then
  awk -v h="$median_us" 'BEGIN { rt = 2 * h; printf "  round trip %.1f us = %.0f round trips/s; floor for a step of 2 round trips: %.0f steps/s\n", rt, 1e6 / rt, 1e6 / (2 * rt) }'
fi

# 2. our processes.
cat >"$work/perf.pbtxt" <<CFG
format_version: 1
name: "perf"
environment { grid: 8 goal: 22 }
training { episodes: $episodes }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG
for lanes in 1 64; do
  # L = 1 runs a tenth of the episodes: it is about 60x slower per lane-step.
  k=$episodes
  ((lanes == 1)) && k=$((episodes / 10))
  "$root/launch/run-local.sh" --build "$build" --config "$work/perf.pbtxt" --scheme pac --bits 1 \
    --lanes "$lanes" --episodes "$k" --domain 148 --out "$work/run$lanes" --timeout-s 60 >/dev/null
  grep -h 'phase [01] done' "$work/run$lanes/environment.log" | sed -E 's/.*(phase [01] done.*)/\1/' |
    sed "s/^/  L = $lanes: /" | tee -a "$work/ours.txt"
done
# The ratios to the targets (bench/README.md): L = 1 against the floor (phase 1, the agents' path of two
# round trips; phase 0, the coordinator's, needs one), L = 64 in lane-steps/s.
awk -v h="${median_us:-0}" '
  { ls = $(NF - 1); phase = $5; lanes = $3 + 0 }
  lanes == 1 && h > 0 { printf "  L = 1, %s: %.0f steps/s = %.2f of the floor (target >= 0.40)\n",
                          phase == 0 ? "centralized" : "decentralized", ls, ls * 4 * h / 1e6 }
  lanes == 64 { printf "  L = 64, %s: %.0f lane-steps/s (target >= 300000)\n",
                  phase == 0 ? "centralized" : "decentralized", ls }' "$work/ours.txt"
