#!/usr/bin/env bash
# Builds saic with AddressSanitizer and UndefinedBehaviorSanitizer (-DSAIC_SANITIZE=ON, GCC)
# into ${SAIC_ASAN_DIR:-build-asan} and runs ctest there. Extra arguments go to ctest, e.g.
# `tools/sanitize.sh -E dds` (skip the DDS tests) or `tools/sanitize.sh -R validate`.
#
# Any sanitizer report fails the test it happens in: ASan aborts by default, UBSan is made to
# abort too (halt_on_error), and leaks count (detect_leaks). The ctest output is kept in
# build-asan/sanitize.log; the last lines list every report found in it.
#
# No -Werror here: GCC's manual advises against combining it with sanitizers (they raise false
# positives, -Wmaybe-uninitialized above all); tools/test.sh is where warnings are errors.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SAIC_ASAN_DIR:-$root/build-asan}
jobs=${SAIC_JOBS:-$(nproc)}
"$root/tools/setup.sh"
start=$(date +%s)
# RelWithDebInfo: -O2 keeps the suite's learning tests fast, -g gives reports file and line.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++ -DSAIC_SANITIZE=ON -DSAIC_WERROR=OFF \
  -DSAIC_BUILD_TESTS=ON -DSAIC_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j "$jobs"
built=$(date +%s)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
log=$build/sanitize.log
status=0
# pipefail: the pipeline fails when ctest does.
(cd "$build" && ctest --output-on-failure -j "$jobs" "$@") 2>&1 | tee "$log" || status=$?
end=$(date +%s)
reports=$(grep -cE 'ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:' "$log" || true)
if ((reports > 0)); then
  echo "sanitize: $reports sanitizer report(s):"
  grep -E 'ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:|^    #[0-3] ' "$log" | head -n 40
fi
echo "sanitize: build $((built - start)) s, tests $((end - built)) s, $reports report(s), exit $status"
exit "$status"
