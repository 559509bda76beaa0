#!/usr/bin/env bash
# Durable files: a short resumable run of the five processes (launch/run-local.sh
# --checkpoint-dir) under strace, which records every fsync and rename of every thread. Each
# checkpoint, run state and result file must be fsynced (as its temporary file) before its
# rename, and its folder fsynced after the rename, before the thread renames anything else;
# result.json is renamed before result.pb (files.h: the .pb last). The same run with the
# bench-only SAIC_BENCH_NO_FSYNC=1 must fail the same check: the check can fail. Stale temporary
# files planted before the run are removed at start and logged.
#   durable_test.sh ROOT BUILD_DIR DOMAIN
root=$1 build=$2 domain=$3
source "$(dirname "$0")/lib.sh"
command -v strace >/dev/null || fail "no strace (tools/setup.sh installs it)"

cat >"$workdir/durable.pbtxt" <<'CFG'
format_version: 1
name: "durable"
environment { grid: 4 goal: 6 }
training { episodes: 2000 lanes: 4 }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG

# Under the sanitizers (tools/sanitize.sh sets ASAN_OPTIONS) the traced processes run without
# LeakSanitizer, which cannot work under ptrace and ends every process with a fatal error; the
# other tests check leaks.
asan=()
[[ -n ${ASAN_OPTIONS:-} ]] && asan=("ASAN_OPTIONS=$ASAN_OPTIONS:detect_leaks=0")

# run NAME [ENV...]: the run under strace, one trace file per thread in $workdir/NAME/trace.<tid>.
run() {
  local name=$1
  shift
  mkdir -p "$workdir/$name"
  start "$name" 120 env "${asan[@]}" "$@" strace -f -ff --seccomp-bpf -qq -y -e signal=none \
    -e trace=fsync,fdatasync,rename,renameat,renameat2 -o "$workdir/$name/trace" \
    bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/durable.pbtxt" \
    --scheme pac --bits 1 --seed 1 --domain "$domain" --timeout-s 20 --checkpoint-every 100 \
    --out "$workdir/$name/out" --checkpoint-dir "$workdir/$name/ckpt"
  finish "$name" >/dev/null || fail "the run $name failed: $(tail -n 3 "$workdir/$name"/out/*.log)"
}

# check NAME: prints what it checked; non-zero with the first violation. Per thread, in order:
# `fsync(fd</dir/.x.tmp.pid>)` must come before `rename("/dir/.x.tmp.pid", "/dir/x")`, and
# `fsync(fd</dir>)` after it and before the thread's next rename (or its end).
check() {
  local name=$1
  awk -v ckpt="$workdir/$name/ckpt/" -v out="$workdir/$name/out/" '
    function dir(p) { sub(/\/[^\/]*$/, "", p); return p }
    function open_rename(where) {
      if (pending != "") { print "no fsync of " dir(pending) " after renaming " pending " " where; bad = 1; exit 1 }
    }
    FNR == 1 { open_rename("(thread ended)"); delete synced }
    /^(fsync|fdatasync)\(/ && / = 0$/ {
      p = $0; sub(/^[a-z]+\([0-9]+</, "", p); sub(/>\).*/, "", p)
      synced[p] = 1
      if (pending != "" && p == dir(pending)) pending = ""
    }
    /^rename(at2?)?\(/ && / = 0$/ {
      open_rename("(next rename)")
      n = split($0, q, "\"")
      from = q[2]; to = q[4]
      if (index(to, ckpt) != 1 && index(to, out) != 1) next
      if (!(from in synced)) { print "no fsync of " from " before its rename to " to; bad = 1; exit 1 }
      pending = to
      if (to ~ /\.ckpt$/) ckpts++
      else if (to ~ /\/run\.pb$/) runs++
      else results++
      if (to ~ /\/result\.json$/) json_at = ++renames
      if (to ~ /\/result\.pb$/) { pb_at = ++renames; if (json_at == 0 || json_at > pb_at) { print "result.pb renamed before result.json"; bad = 1; exit 1 } }
    }
    END {
      if (bad) exit 1
      open_rename("(thread ended)")
      printf "%d checkpoints, %d run states, %d result files fsynced before and after their renames\n", ckpts, runs, results
      if (ckpts < 10 || runs < 1 || !pb_at) { print "too few files traced"; exit 1 }
    }' "$workdir/$name"/trace.*
}

# Temporary files a killed writer left (pid $dead ran and ended): removed at start, and logged.
true &
dead=$!
wait "$dead"
mkdir -p "$workdir/flushed/ckpt/environment" "$workdir/flushed/out"
stale=("$workdir/flushed/ckpt/environment/.run.pb.tmp.$dead" "$workdir/flushed/out/.result.pb.tmp.$dead")
for f in "${stale[@]}"; do echo x >"$f"; done
run flushed
check flushed || fail "the durable run: see above"
for f in "${stale[@]}"; do
  [[ ! -e $f ]] || fail "the stale $f is still there"
  grep -q "removed $f" "$workdir"/flushed/out/*.log || fail "no log of the removal of $f"
done
echo "the stale temporary files were removed and logged"
run unflushed SAIC_BENCH_NO_FSYNC=1
if why=$(check unflushed); then fail "the check passed without fsyncs: $why"; fi
echo "without fsyncs the check fails, as it must: $why"
echo "PASS"
