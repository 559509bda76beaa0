#!/usr/bin/env bash
# The cost of resumable runs, measured side by side: the same run (8x8, pac B = 1: phase 0
# centralized, phase 1 decentralized) without --checkpoint-dir (plain) and with it, four ways:
# durable (every checkpoint fsynced, core/include/saic/files.h, by the store's thread: off the
# lockstep path) and unflushed (the same with the fsyncs off: the bench-only
# SAIC_BENCH_NO_FSYNC=1), and both with the checkpoints written on the lockstep path as before
# (sync, sync_unflushed: SAIC_BENCH_SYNC_CHECKPOINTS=1, core/include/saic/checkpoint.h), in
# interleaved rounds; medians of each phase's lane-steps/s (the environment's own figure) and
# their ratios: each over plain, and durable / unflushed, sync / sync_unflushed (what the
# fsyncs cost, off and on the lockstep path).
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
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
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
modes="plain durable unflushed sync sync_unflushed"
median() { sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
for lanes in $lanes_list; do
  k=$episodes
  ((lanes == 1)) && k=$((episodes / 10))
  for ((r = 1; r <= rounds; r++)); do
    for mode in $modes; do
      extra=() flush=()
      [[ $mode != plain ]] && extra=(--checkpoint-dir "$work/ckpt_${lanes}_${mode}_$r" --checkpoint-every "$every")
      [[ $mode == *unflushed ]] && flush+=(SAIC_BENCH_NO_FSYNC=1)
      [[ $mode == sync* ]] && flush+=(SAIC_BENCH_SYNC_CHECKPOINTS=1)
      out=$work/run_${lanes}_${mode}_$r
      env "${flush[@]}" "$root/launch/run-local.sh" --build "$build" --config "$work/perf.pbtxt" \
        --scheme pac --bits 1 --lanes "$lanes" --episodes "$k" --domain "$domain" --out "$out" \
        --timeout-s 60 "${extra[@]}" >/dev/null
      for phase in 0 1; do
        grep -h "phase $phase done" "$out/environment.log" | grep -oE '[0-9]+ lane-steps/s' |
          awk '{ print $1 }' >>"$work/${lanes}_${mode}_$phase"
      done
      rm -rf "$out" "$work/ckpt_${lanes}_${mode}_$r"
    done
  done
  for phase in 0 1; do
    line=$(printf 'L = %2d, %-13s' "$lanes" "$([[ $phase == 0 ]] && echo centralized || echo decentralized)")
    declare -A m=()
    for mode in $modes; do
      m[$mode]=$(median <"$work/${lanes}_${mode}_$phase")
      line+=$(printf ' %s %.0f,' "$mode" "${m[$mode]}")
    done
    ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a / b }'; }
    echo "$line lane-steps/s (medians of $rounds)"
    echo "  durable/plain $(ratio "${m[durable]}" "${m[plain]}"), durable/unflushed $(ratio "${m[durable]}" "${m[unflushed]}")," \
      "sync/plain $(ratio "${m[sync]}" "${m[plain]}"), sync/sync_unflushed $(ratio "${m[sync]}" "${m[sync_unflushed]}")," \
      "unflushed/plain $(ratio "${m[unflushed]}" "${m[plain]}"), sync/durable $(ratio "${m[sync]}" "${m[durable]}")"
  done
done
