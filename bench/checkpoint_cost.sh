#!/usr/bin/env bash
# The cost of resumable runs, measured side by side: the same run (8x8, pac B = 1: phase 0
# centralized, phase 1 decentralized) without --checkpoint-dir (plain), with it (durable: every
# checkpoint fsynced, core/include/saic/files.h) and with it but the fsyncs off (unflushed: the
# bench-only SAIC_BENCH_NO_FSYNC=1), in interleaved rounds; medians of each phase's lane-steps/s
# (the environment's own figure) and their ratios: durable / plain, unflushed / plain, and
# durable / unflushed (what the fsyncs cost).
# Usage: bench/checkpoint_cost.sh [--build DIR] [--episodes K] [--rounds 3] [--every 2000]
#                                 [--lanes "64 1"] [--domain 147]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SAIC_BUILD_DIR:-$root/build} episodes=20000 rounds=3 every=2000 lanes_list="64 1" domain=147
while (($#)); do
  case $1 in
    --build) build=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --every) every=$2; shift 2 ;;
    --lanes) lanes_list=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "checkpoint_cost.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d -t saic_ckpt_cost.XXXXXX)
trap 'rm -rf "$work"' EXIT
cat >"$work/perf.pbtxt" <<CFG
format_version: 1
name: "perf"
environment { grid: 8 goal: 22 }
training { episodes: $episodes }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); checkpoints every $every steps"
median() { sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
for lanes in $lanes_list; do
  k=$episodes
  ((lanes == 1)) && k=$((episodes / 10))
  for ((r = 1; r <= rounds; r++)); do
    for mode in plain durable unflushed; do
      extra=() flush=()
      [[ $mode != plain ]] && extra=(--checkpoint-dir "$work/ckpt_${lanes}_${mode}_$r" --checkpoint-every "$every")
      [[ $mode == unflushed ]] && flush=(SAIC_BENCH_NO_FSYNC=1)
      out=$work/run_${lanes}_${mode}_$r
      env "${flush[@]}" "$root/launch/run-local.sh" --build "$build" --config "$work/perf.pbtxt" \
        --scheme pac --bits 1 --lanes "$lanes" --episodes "$k" --domain "$domain" --out "$out" \
        --timeout-s 60 "${extra[@]}" >/dev/null
      for phase in 0 1; do
        grep -h "phase $phase done" "$out/environment.log" | grep -oE '[0-9]+ lane-steps/s' |
          awk '{ print $1 }' >>"$work/${lanes}_${mode}_$phase"
      done
    done
  done
  for phase in 0 1; do
    p=$(median <"$work/${lanes}_plain_$phase") d=$(median <"$work/${lanes}_durable_$phase")
    u=$(median <"$work/${lanes}_unflushed_$phase")
    awk -v l="$lanes" -v ph="$phase" -v p="$p" -v d="$d" -v u="$u" -v n="$rounds" 'BEGIN {
      printf "L = %2d, %-13s plain %8.0f, durable %8.0f, unflushed %8.0f lane-steps/s: durable/plain %.2f, unflushed/plain %.2f, durable/unflushed %.2f (medians of %d)\n",
             l, ph == 0 ? "centralized" : "decentralized", p, d, u, d / p, u / p, d / u, n }'
  done
done
