#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/: the config parser, the protobuf file readers, the
# wire-sample validators) with clang into ${SAIC_FUZZ_DIR:-build-fuzz}, runs each for a bounded
# time on a copy of its seed corpus (fuzz/corpus/<name>/ stays as it is), and prints a table:
# target, executions, crashes found, seconds.
#
#   tools/fuzz.sh [SECONDS_PER_TARGET (default 30)] [REGEX: only the targets it matches]
#
# Runs in libFuzzer's fork mode with crashes, timeouts and out-of-memory ignored, so a target
# keeps fuzzing after a finding and the count is of all of them. Each finding is saved as
# ${SAIC_FUZZ_ARTIFACTS:-build-fuzz/artifacts}/<name>-crash-<sha1> (or -timeout-, -oom-,
# -leak-); reproduce it with `build-fuzz/fuzz/saic_fuzz_<name> FILE` (SAIC_FUZZ_VERBOSE=1
# prints each verdict of a wire target). The logs are kept in build-fuzz/fuzz-logs/. Exits 1
# if anything was found.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-30}
filter=${2:-.}
build=${SAIC_FUZZ_DIR:-$root/build-fuzz}
jobs=${SAIC_JOBS:-$(nproc)}
artifacts=${SAIC_FUZZ_ARTIFACTS:-$build/artifacts}
logs=$build/fuzz-logs
[[ $seconds =~ ^[0-9]+$ && $seconds -gt 0 ]] || { echo "usage: $0 [seconds-per-target] [regex]" >&2; exit 2; }

"$root/tools/setup.sh"
# Only the fuzzers and what they link are built (no tests, benchmarks or processes).
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DSAIC_FUZZ=ON \
  -DSAIC_BUILD_TESTS=OFF -DSAIC_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j "$jobs" --target saic_fuzz

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$artifacts" "$logs"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

rows=()
found=0
for exe in "$build"/fuzz/saic_fuzz_*; do
  [[ -x $exe && ! -d $exe ]] || continue
  name=${exe##*/saic_fuzz_}
  [[ $name == seeds ]] && continue
  [[ $name =~ $filter ]] || continue
  corpus=$work/corpus/$name
  mkdir -p "$corpus"
  if [[ -d $root/fuzz/corpus/$name ]]; then cp -r "$root/fuzz/corpus/$name/." "$corpus/"; fi
  log=$logs/$name.log
  echo "fuzz: $name for ${seconds} s ($(ls "$corpus" | wc -l) seeds)"
  start=$(date +%s)
  # The file readers write their input to a file: keep those in the scratch folder.
  (cd "$work" && TMPDIR=$work "$exe" -fork=1 -ignore_crashes=1 -ignore_timeouts=1 \
     -ignore_ooms=1 -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
     -artifact_prefix="$artifacts/$name-" "$corpus" >"$log" 2>&1) || true
  end=$(date +%s)
  # The last status line of fork mode: "#N: cov: .. corp: .. oom/timeout/crash: a/b/c time: ..".
  last=$(grep -E '^#[0-9]+: cov:' "$log" | tail -n 1 || true)
  execs=$(sed -nE 's/^#([0-9]+):.*/\1/p' <<<"$last")
  otc=$(sed -nE 's#.*oom/timeout/crash: ([0-9]+)/([0-9]+)/([0-9]+).*#\1 \2 \3#p' <<<"$last")
  read -r ooms timeouts crashes <<<"${otc:-0 0 0}"
  cov=$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<<"$last")
  if [[ -z $execs ]]; then  # no status line: the target did not even start fuzzing
    execs=0 crashes="?"
    found=1
    echo "fuzz: $name did not run; see $log" >&2
  fi
  [[ $crashes == "?" || $((ooms + timeouts + crashes)) -eq 0 ]] || found=1
  rows+=("$(printf '%-24s %12s %8s %9s %9s %6s %7s' "$name" "$execs" "$crashes" "$timeouts" \
    "$ooms" "${cov:--}" "$((end - start))")")
done

echo
printf '%-24s %12s %8s %9s %9s %6s %7s\n' target executions crashes timeouts ooms cov seconds
for r in "${rows[@]}"; do echo "$r"; done
if ((found)); then
  echo "fuzz: findings in $artifacts (logs in $logs)"
  exit 1
fi
echo "fuzz: nothing found"
