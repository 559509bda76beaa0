#!/usr/bin/env bash
# What checkpoints hold the lockstep thread, measured in the processes rather than from rates
# (bench/README.md#checkpoint-cost): the same run as checkpoint_cost.sh (8x8, pac B = 1), with
# the checkpoints written on the lockstep thread (sync: SAIC_BENCH_SYNC_CHECKPOINTS=1) or by the
# store's thread (durable), in interleaved rounds; per run, each phase's seconds and the
# cumulative milliseconds the checkpoints took of the environment's stepping thread and of the
# coordinator's listener thread (their logs: "checkpoints so far took X ms").
# Usage: bench/checkpoint_blocked.sh [--build DIR] [--rounds 2] [--every 2000] [--lanes "64 1"]
#                                    [--domain 147]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SAIC_BUILD_DIR:-$root/build} rounds=2 every=2000 lanes_list="64 1" domain=147
while (($#)); do
  case $1 in
    --build) build=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --every) every=$2; shift 2 ;;
    --lanes) lanes_list=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "checkpoint_blocked.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d -t saic_ckpt_blocked.XXXXXX)
trap 'rm -rf "$work"' EXIT
cat >"$work/perf.pbtxt" <<CFG
format_version: 1
name: "perf"
environment { grid: 8 goal: 22 }
training { episodes: 20000 }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); checkpoints every $every steps"
ms() { grep -h "checkpoints so far took" "$1" | grep -oE '[0-9.]+ ms' | tr -d ' ms' | tr '\n' ' '; }
for lanes in $lanes_list; do
  k=20000
  ((lanes == 1)) && k=2000
  for ((r = 1; r <= rounds; r++)); do
    for mode in sync durable; do
      flag=()
      [[ $mode == sync ]] && flag=(SAIC_BENCH_SYNC_CHECKPOINTS=1)
      out=$work/run_${lanes}_${mode}_$r
      env "${flag[@]}" "$root/launch/run-local.sh" --build "$build" --config "$work/perf.pbtxt" \
        --scheme pac --bits 1 --lanes "$lanes" --episodes "$k" --domain "$domain" --out "$out" \
        --timeout-s 60 --checkpoint-dir "$out/ckpt" --checkpoint-every "$every" >/dev/null
      seconds=$(grep -h "phase [01] done" "$out/environment.log" | grep -oE '[0-9.]+ s:' | tr -d ' s:' | tr '\n' ' ')
      echo "L = $lanes, $mode, round $r: phases [$seconds] s, environment [$(ms "$out/environment.log")] ms," \
        "coordinator [$(ms "$out/coordinator.log")] ms"
    done
  done
done
