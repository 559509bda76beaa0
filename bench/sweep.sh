#!/usr/bin/env bash
# Wall time of the full sweep (every scheme x B = 1..6 x 10 seeds x 200k episodes per phase) for
# the paper's and the best preset, on all cores. Usage: bench/sweep.sh [build dir]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
lab="$build/tools/lab/saic-lab"
out=$(mktemp -d -t saic_sweep_bench.XXXXXX)
trap 'rm -rf "$out"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(cut -d' ' -f1-3 /proc/loadavg)"
for preset in paper best; do
  start=$(date +%s.%N)
  "$lab" sweep --config "$root/launch/configs/$preset.pbtxt" --bits 1-6 --seeds 10 --quiet \
    --out "$out/$preset" >/dev/null 2>&1
  end=$(date +%s.%N)
  rows=$(($(wc -l <"$out/$preset/sweep.csv") - 1))
  printf '%-6s full sweep: %6.1f s wall, %d policies, threads %d\n' "$preset" \
    "$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')" "$rows" "$(nproc)"
done
