#!/usr/bin/env bash
# The throughput cost of DDS Security, measured side by side on this machine (loopback only):
# the same pac run (8 x 8 grid, B = 1) at L = 64 and L = 1 lanes, plain and secure
# (launch/run-local.sh --secure, identities from security/make-identities.sh), and with
# --protection-variants also secure with authentication and access control only (no payload or
# submessage protection). Prints the environment's lane-steps/s of phase 0 (centralized:
# environment <-> coordinator) and phase 1 (decentralized: environment -> agents -> channel ->
# agents -> environment) and each secure run's ratio to the plain one, the median of --repeat
# rounds (the runs of a round are interleaved, so a change of the machine's load hits every mode
# alike), and the time from the coordinator's start to phase 0 (discovery, and for the secure
# runs the handshakes: every pair of the five processes authenticates).
# Usage: security/bench.sh [--build DIR] [--episodes K] [--repeat N] [--protection-variants]
#                          [--domain 154]
#   L = 1 runs a tenth of the episodes (it is about 60x slower per lane-step).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SAIC_BUILD_DIR:-$root/build} episodes=20000 variants=0 domain=154 repeat=1
while (($#)); do
  case $1 in
    --build) build=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --protection-variants) variants=1; shift ;;
    --repeat) repeat=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "bench.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d -t saic_security_bench.XXXXXX)
trap '[[ -n ${SAIC_KEEP:-} ]] || rm -rf "$work"' EXIT
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); episodes $episodes (L = 64)," \
     "$((episodes / 10)) (L = 1); $repeat round(s)"

bash "$root/security/make-identities.sh" "$work/ids" >/dev/null
modes=(plain secure)
if ((variants)); then
  bash "$root/security/make-identities.sh" "$work/ids_none" --data-protection NONE \
    --metadata-protection NONE >/dev/null
  modes+=(auth_only)
fi
cat >"$work/perf.pbtxt" <<CFG
format_version: 1
name: "perf"
environment { grid: 8 goal: 22 }
training { episodes: $episodes }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG

# seconds HH:MM:SS.mmm of a spdlog line "[2026-12-17 01:44:22.408] ..."
stamp() { sed -E 's/^\[[0-9-]+ ([0-9:.]+)\].*/\1/' | awk -F: '{ printf "%.3f\n", $1 * 3600 + $2 * 60 + $3 }'; }
for round in $(seq 1 "$repeat"); do
  for lanes in 64 1; do
    k=$episodes
    ((lanes == 1)) && k=$((episodes / 10))
    for mode in "${modes[@]}"; do
      extra=()
      [[ $mode == secure ]] && extra=(--secure "$work/ids")
      [[ $mode == auth_only ]] && extra=(--secure "$work/ids_none")
      out=$work/$mode$lanes.$round
      "$root/launch/run-local.sh" --build "$build" --config "$work/perf.pbtxt" --scheme pac --bits 1 \
        --lanes "$lanes" --episodes "$k" --domain "$domain" --out "$out" --timeout-s 60 \
        "${extra[@]}" >/dev/null || { echo "bench.sh: the $mode L = $lanes run failed (logs: $out)" >&2; SAIC_KEEP=1; exit 1; }
      # "phase 0 done, 25022 steps in 6293 ticks, 2.099 s: 2999 ticks/s, 11923 lane-steps/s"
      grep -h 'phase [01] done' "$out/environment.log" |
        sed -E "s/.*phase ([01]) done.* ([0-9.]+) s: ([0-9]+) ticks\/s, ([0-9]+) lane-steps\/s.*/$mode $lanes \1 \2 \3 \4/" \
        >>"$work/rates.txt"
      t0=$(grep -m1 'saic-coordinator:' "$out/coordinator.log" | stamp)
      t1=$(grep -m1 'phase 0 started' "$out/coordinator.log" | stamp)
      echo "$mode $lanes $t0 $t1" | awk '{ printf "%s %s %.3f\n", $1, $2, $4 - $3 }' >>"$work/startup.txt"
      cmp -s "$work/plain$lanes.1/qtable_agent1.pb" "$out/qtable_agent1.pb" ||
        { echo "bench.sh: $mode L = $lanes learned another Q-table than plain" >&2; exit 1; }
    done
  done
done

median() { sort -n | awk '{ v[NR] = $1 } END { print NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
for mode in "${modes[@]}"; do
  for lanes in 64 1; do
    for p in 0 1; do
      r=$(awk -v m=$mode -v l=$lanes -v p=$p '$1 == m && $2 == l && $3 == p { print $6 }' "$work/rates.txt" | median)
      t=$(awk -v m=$mode -v l=$lanes -v p=$p '$1 == m && $2 == l && $3 == p { print $4 }' "$work/rates.txt" | median)
      echo "$mode $lanes $p $t x $r"
    done
  done
done >"$work/medians.txt"
awk '{ r[$1, $2, $3] = $6; t[$1, $2, $3] = $4; modes[$1] = 1 }
  END {
    printf "%-10s %5s  %-14s %14s %9s %8s\n", "mode", "lanes", "phase", "lane-steps/s", "seconds", "ratio"
    split("plain secure auth_only", order, " ")
    for (li = 1; li <= 2; ++li) {
      lanes = li == 1 ? 64 : 1
      for (p = 0; p <= 1; ++p)
        for (m = 1; m <= 3; ++m) {
          mode = order[m]
          if (!((mode, lanes, p) in r)) continue
          printf "%-10s %5d  %-14s %14d %9.2f %8s\n", mode, lanes, p == 0 ? "centralized" : "decentralized",
                 r[mode, lanes, p], t[mode, lanes, p],
                 mode == "plain" ? "1" : sprintf("%.3f", r[mode, lanes, p] / r["plain", lanes, p])
        }
    }
  }' "$work/medians.txt"
for mode in "${modes[@]}"; do
  printf "%-10s start to phase 0: median %s s\n" "$mode" \
    "$(awk -v m=$mode '$1 == m { print $3 }' "$work/startup.txt" | median)"
done
echo "(medians of $repeat round(s); ratio: lane-steps/s over plain's; every run learned the same Q-tables)"
[[ -z ${SAIC_KEEP:-} ]] || echo "runs kept in $work"
