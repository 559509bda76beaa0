#!/usr/bin/env bash
# The machine's own steadiness, as a control for the soak's rate bound: one shell loop (one
# core, no I/O, no memory traffic) counts how far it gets in each window, back to back, and
# prints each window's count, the median and the largest deviation from it, in %. A machine
# whose bare CPU rate moves by more than a bound cannot show a pipeline of five processes
# within that bound.
#   bench/cpu_steadiness.sh [--seconds 120] [--window-s 10]
set -euo pipefail
seconds=120 window=10
while (($#)); do
  case $1 in
    --seconds) seconds=$2; shift 2 ;;
    --window-s) window=$2; shift 2 ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) echo "cpu_steadiness.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
((seconds >= 2 * window)) || { echo "cpu_steadiness.sh: --seconds must be at least two windows" >&2; exit 2; }
counts=()
for _ in $(seq 1 $((seconds / window))); do
  # The loop runs until timeout's SIGTERM, which makes it print its count and stop.
  counts+=("$(timeout -s TERM "$window" bash -c 'n=0; trap "echo \$n; exit 0" TERM; while :; do n=$((n + 1)); done' || true)")
done
printf '%s\n' "${counts[@]}" | sort -g | awk -v w="$window" -v all="${counts[*]}" '
  { v[NR] = $1 }
  END { m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2
        max = 0; for (i = 1; i <= NR; i++) { d = (v[i] - m) / m * 100; if (d < 0) d = -d; if (d > max) max = d }
        printf "cpu_steadiness: %d windows of %d s: %s\n", NR, w, all
        printf "cpu_steadiness: median %d loop iterations per window, largest deviation %.1f %%, min %d, max %d\n", m, max, v[1], v[NR] }'
