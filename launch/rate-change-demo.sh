#!/usr/bin/env bash
# The runtime rate change, shown: trains SAIC for every B of the rate set over DDS, then runs
# greedy execution while saic-ctl changes the channel's budget; plots the return over time with
# the changes marked (docs/rate_change.png by default).
#   launch/rate-change-demo.sh [--out DIR] [--png FILE] [--domain 9] [--build DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out="$root/results/rate_change" png="$root/docs/rate_change.png" domain=9
build="${SAIC_BUILD_DIR:-$root/build}"
while (($#)); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --png) png=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "usage: $0 [--out DIR] [--png FILE] [--domain D] [--build DIR]" >&2; exit 2 ;;
  esac
done
ctl="$build/tools/ctl/saic-ctl"
rm -rf "$out" && mkdir -p "$out"
"$root/launch/run-local.sh" --build "$build" --config "$root/launch/configs/best.pbtxt" \
  --scheme saic --bits 4 --rate-set "1 2 3 4" --greedy-episodes 1500000 --lanes 64 \
  --domain "$domain" --out "$out" --timeout-s 60 >"$out/run.txt" 2>&1 &
run=$!
trap 'kill "$run" 2>/dev/null || true' EXIT
echo "rate-change-demo: training B = 1..4 over DDS (logs in $out)"
until grep -q 'greedy execution, trained' "$out/agent1.log" 2>/dev/null; do
  kill -0 "$run" 2>/dev/null || { echo "the run ended early: $(cat "$out/run.txt")" >&2; exit 1; }
  sleep 0.5
done
echo "rate-change-demo: greedy execution; changing the budget 4 -> 2 -> 4 -> 1 -> 4"
: >"$out/changes.txt"
for c in 2 4 1 4; do
  sleep 4
  "$ctl" --domain "$domain" channel set --bits "$c" | tee -a "$out/changes.txt"
done
wait "$run" || { echo "the run failed: $(cat "$out/run.txt")" >&2; exit 1; }
trap - EXIT
# Moving average of the return (2,000 episodes) against the step each episode ended in.
awk -F, 'NR > 1 { print $3, $2 }' "$out/greedy_execution_returns.csv" | sort -n -k1,1 |
  awk -v w=2000 '{ r[NR % w] = $2; s += $2; if (NR > w) s -= old[NR % w]; old[NR % w] = $2
                   if (NR >= w && NR % 200 == 0) print $1, s / w }' >"$out/returns_ma.dat"
marks=""
while read -r line; do
  step=$(grep -oE 'applied from tick [0-9]+' <<<"$line" | grep -oE '[0-9]+$')
  bits=$(grep -oE 'budget [0-9]+' <<<"$line" | grep -oE '[0-9]+$')
  marks+="set arrow from $step, graph 0 to $step, graph 1 nohead dt 2 lc rgb 'red'
set label 'C = $bits' at $step, graph 0.95 offset 0.5,0 tc rgb 'red'
"
done <"$out/changes.txt"
jstar=$(grep -oE 'J\* [0-9.]+' "$out/coordinator.log" | head -1 | grep -oE '[0-9.]+$' || true)
gnuplot <<GP
set terminal pngcairo size 1000,550 font 'Sans,11'
set output '$png'
set title 'SAIC over DDS, greedy execution: agents switch to the largest trained B <= C (B = 1..4)'
set xlabel 'lockstep step (64 lanes)'
set ylabel 'return, moving average of 2,000 episodes'
set grid
set key bottom right
$marks
plot '$out/returns_ma.dat' using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'return'${jstar:+, $jstar with lines lc rgb 'black' title 'J*'}
GP
echo "rate-change-demo: wrote $png"
