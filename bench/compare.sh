#!/usr/bin/env bash
# Two builds side by side, interleaved in one run (the machine is shared and noisy: only ratios
# measured this way mean anything): bench/dds_perf.sh's ticks/s and lane-steps/s of each build's
# own scripts and binaries, and saic_bench's items/s (time per iteration where a benchmark has
# no items), ROUNDS rounds with the order alternating, then the median of each figure per build
# and the ratio new / old.
#   bench/compare.sh OLD_ROOT NEW_ROOT [ROUNDS] [EPISODES]
# A root is a source tree with its Release build in ROOT/build (the old one, e.g. a
# `git worktree add` of the commit before, built with tools/build.sh -DSAIC_BUILD_BENCH=ON).
# Set SAIC_COMPARE_SKIP=dds or =bench to leave one part out.
set -euo pipefail
old=$(cd "$1" && pwd)
new=$(cd "$2" && pwd)
rounds=${3:-3}
episodes=${4:-20000}
skip=${SAIC_COMPARE_SKIP:-}
work=$(mktemp -d -t saic_compare.XXXXXX)
trap '[[ -n ${SAIC_KEEP:-} ]] || rm -rf "$work"' EXIT
echo "compare: old $old, new $new, $rounds rounds, $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"

# One round of one build: "figure value" lines in $work/<build>.txt.
measure() {  # measure NAME ROOT ROUND
  local name=$1 root=$2 round=$3
  if [[ $skip != dds ]]; then
    "$root/bench/dds_perf.sh" "$root/build" "$episodes" >"$work/$name.dds.$round" 2>&1 ||
      echo "compare: $name dds_perf failed: $(tail -n 2 "$work/$name.dds.$round")" >&2
    # "  L = 64: phase 1 done, 1234 steps in 56 ticks, 1.2 s: 3456 ticks/s, 123456 lane-steps/s"
    sed -nE 's/.*L = ([0-9]+): phase ([01]) done.*: ([0-9.]+) ticks\/s, ([0-9.]+) lane-steps\/s.*/\1 \2 \3 \4/p' \
      "$work/$name.dds.$round" | while read -r lanes phase ticks lane_steps; do
      local kind=centralized
      ((phase == 1)) && kind=decentralized
      echo "dds_L${lanes}_${kind}_ticks_per_s $ticks"
      echo "dds_L${lanes}_${kind}_lane_steps_per_s $lane_steps"
    done >>"$work/$name.txt"
  fi
  if [[ $skip != bench ]]; then
    "$root/build/bench/saic_bench" --benchmark_min_time=0.5 --benchmark_format=json \
      >"$work/$name.bench.$round" 2>/dev/null ||
      echo "compare: $name saic_bench failed" >&2
    python3 - "$work/$name.bench.$round" >>"$work/$name.txt" <<'PY'
import json, sys
scale = {"ns": 1, "us": 1e3, "ms": 1e6, "s": 1e9}
for b in json.load(open(sys.argv[1]))["benchmarks"]:
    if "items_per_second" in b:
        print(f"bench_{b['name']}_items_per_s {b['items_per_second']}")
    else:
        print(f"bench_{b['name']}_ns_per_iteration {b['real_time'] * scale[b['time_unit']]}")
PY
  fi
}

for ((r = 1; r <= rounds; r++)); do
  if ((r % 2)); then
    measure old "$old" "$r"
    measure new "$new" "$r"
  else
    measure new "$new" "$r"
    measure old "$old" "$r"
  fi
  echo "compare: round $r of $rounds done"
done

# Medians per figure and build, and the ratio.
awk '
  function median(list,   n, a, i, j, t) {
    n = split(list, a, " ")
    for (i = 2; i <= n; i++) for (j = i; j > 1 && a[j - 1] + 0 > a[j] + 0; j--) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
  }
  FNR == 1 { build = FILENAME ~ /old\.txt$/ ? "old" : "new" }
  { v[build, $1] = v[build, $1] " " $2; if (!($1 in seen)) { seen[$1] = 1; order[++k] = $1 } }
  END {
    printf "%-52s %14s %14s %7s\n", "figure (median)", "old", "new", "new/old"
    for (i = 1; i <= k; i++) {
      f = order[i]
      if (v["old", f] == "" || v["new", f] == "") continue
      o = median(substr(v["old", f], 2)); n = median(substr(v["new", f], 2))
      # Time per iteration: smaller is better; the ratio is still new / old of the figure.
      printf "%-52s %14.6g %14.6g %7.3f\n", f, o, n, (o > 0 ? n / o : 0)
    }
  }' "$work/old.txt" "$work/new.txt"
