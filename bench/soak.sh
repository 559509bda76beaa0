#!/usr/bin/env bash
# Soak, judged by work and not by the wall clock: one long decentralized phase of the five
# processes over DDS on loopback (launch/run-local.sh, 64 lanes, 8x8). Once every --interval-s,
# at the first of the environment's progress samples after it (topic saic_progress, read by one
# saic-ctl: the tick at that moment; the environment logs no progress line), every process is
# sampled from /proc: syscalls (syscr + syscw of
# /proc/PID/io), bytes (rchar + wchar), voluntary and involuntary context switches (summed over
# /proc/PID/task/*/status), CPU time (utime + stime of /proc/PID/stat) and RSS (VmRSS). The five
# run in lockstep, so the environment's ticks x lanes are every process's lane-steps; per
# interval each counter's delta is divided by the lane-steps done in it.
# Bounds, in every process: syscalls, bytes and voluntary context switches per lane-step each
# have a trend (least-squares slope x the run's length) within +-BOUND % of their median over
# the run's intervals, and RSS at and after --warmup-s stays within +-RSS-BOUND % of its median.
# CPU time per lane-step and lane-steps/s (wall clock) are reported, not judged; --rss-only
# judges RSS alone (the per-lane-step trends then reported only). Also reported: every syscall
# per lane-step (perf stat on the raw_syscalls:sys_enter tracepoint, where perf works; not with
# --no-perf), and each process's voluntary context switches and syscalls split by least squares
# into a part per second and a part per lane-step.
#   bench/soak.sh [--minutes 30 | --seconds S] [--interval-s 60] [--warmup-s 120]
#                 [--bound 5] [--rss-bound 5] [--rss-only] [--lanes 64] [--domain 157]
#                 [--out DIR (results/soak)] [--build DIR] [--png FILE (DIR/soak.png)]
#                 [--dds-config FILE (launch/dds/loopback.xml)] [--no-perf] [--analyze]
# The phase is given more episodes than it can finish in the time (codebooks from Q*, so there
# is no centralized phase before it); the run is stopped after the sample at S s, and a process
# that fails or stalls meanwhile fails the soak (exit 1; 0 if every bound holds). Writes
# DIR/soak.csv (the samples: one row per process and sample, the counters as read),
# DIR/per_step.csv (per process and interval: the counters' deltas per lane-step, RSS,
# lane-steps/s), DIR/summary.txt (the verdict table it prints), DIR/soak.png (gnuplot) and the
# processes' logs in DIR/run. --analyze makes the table and figure again from DIR's soak.csv
# (the same --seconds, --interval-s, --warmup-s and bounds as its run), without a run.
set -euo pipefail
# C numbers: EPOCHREALTIME, printf and awk take "." as the decimal point whatever the caller's locale.
export LC_ALL=C
root=$(cd "$(dirname "$0")/.." && pwd)
duration_s=1800 interval_s=60 warmup_s=120 bound=5 rss_bound=5 rss_only=0 use_perf=1 lanes=64
domain=157 analyze=0
out="$root/results/soak" build="${SAIC_BUILD_DIR:-$root/build}" png=""
dds_config=$root/launch/dds/loopback.xml
while (($#)); do
  case $1 in
    --minutes) duration_s=$(($2 * 60)); shift 2 ;;
    --seconds) duration_s=$2; shift 2 ;;
    --interval-s) interval_s=$2; shift 2 ;;
    --warmup-s) warmup_s=$2; shift 2 ;;
    --bound) bound=$2; shift 2 ;;
    --rss-bound) rss_bound=$2; shift 2 ;;
    --rss-only) rss_only=1; shift ;;
    --no-perf) use_perf=0; shift ;;
    --analyze) analyze=1; shift ;;
    --lanes) lanes=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --png) png=$2; shift 2 ;;
    --dds-config) dds_config=$(realpath "$2"); shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "soak.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
if ! [[ $interval_s =~ ^[1-9][0-9]*$ && $duration_s =~ ^[0-9]+$ ]]; then
  echo "soak.sh: --seconds and --interval-s are whole seconds" >&2; exit 2
fi
samples=$((duration_s / interval_s))
((samples >= 3 && duration_s > warmup_s + 2 * interval_s)) ||
  { echo "soak.sh: --seconds must exceed the warm-up by two intervals, and hold 3 of them" >&2; exit 2; }
mkdir -p "$out"
out=$(cd "$out" && pwd)
png=${png:-$out/soak.png}
names=(environment channel agent1 agent2 coordinator)
csv="$out/soak.csv"
if ((analyze)); then  # the table and the figure again, from a run's DIR/soak.csv
  [[ -r $csv && -r $out/run/load.txt ]] || { echo "soak.sh: --analyze: no $csv or $out/run/load.txt" >&2; exit 2; }
  { read -r load_start; read -r load_end; } <"$out/run/load.txt"
  head -1 "$csv" | grep -q ',all_syscalls$' || use_perf=0
else
rm -rf "$out/run"
mkdir -p "$out/run"

# The experiment: a workload that stays the same for as long as it runs, so that any drift is
# the processes' own. One decentralized phase (pac at B = 1 with its codebook from Q*,
# q_source EXACT: no centralized phase before it), the full per-step path through the
# environment, both agents and the channel, all lanes busy; hysteretic learners that keep
# learning but explore at epsilon 1 throughout, and the goal in a corner (cell 1 of 8x8), so
# episodes stay long (about 60 steps, many truncated at the cap of 100) instead of shortening as
# the policy improves. The phase has more episodes than the time allows (at most about 6,000
# episodes/s here at 64 lanes); the environment keeps no return per episode in a learning
# phase (its runner's record_returns is off), so nothing it holds grows with the episodes.
episodes=$((duration_s * 6000 + 500000))
cat >"$out/run/soak.pbtxt" <<CFG
format_version: 1
name: "soak"
environment { grid: 8 goal: 1 }
training { episodes: $episodes lanes: $lanes }
decentralized {
  alpha: 0.2 update: HYSTERETIC hysteretic_beta: 0.005
  exploration: EPSILON_GREEDY epsilon_start: 1.0 epsilon_end: 1.0
}
codebook { q_source: EXACT }
communication { bits: 1 budget: 1 }
CFG

run_pid=""
# shellcheck disable=SC2317  # (the EXIT trap's: reached)
cleanup() {
  local rc=$?
  [[ -z ${ctl_pid:-} ]] || kill -TERM "$ctl_pid" 2>/dev/null || true
  if [[ -n $run_pid ]] && kill -0 "$run_pid" 2>/dev/null; then
    kill -TERM "$run_pid" 2>/dev/null || true
    wait "$run_pid" 2>/dev/null || true
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

load_start=$(cut -d' ' -f1-3 /proc/loadavg)
# run-local.sh stops every process when it gets SIGTERM; `timeout` is the backstop.
timeout --kill-after=5 $((duration_s + 180)) bash "$root/launch/run-local.sh" --build "$build" \
  --dds-config "$dds_config" --config "$out/run/soak.pbtxt" --scheme pac --bits 1 --seed 1 \
  --domain "$domain" --out "$out/run" --timeout-s 60 --progress-s 0 \
  >"$out/run/run-local.log" 2>&1 &
run_pid=$!
declare -A pid
for n in "${names[@]}"; do  # the process of each name: the one that reads our config
  case $n in
    agent1) pat="saic-agent --id 1 --config $out/run/soak.pbtxt " ;;
    agent2) pat="saic-agent --id 2 --config $out/run/soak.pbtxt " ;;
    *) pat="saic-$n --config $out/run/soak.pbtxt " ;;
  esac
  for _ in $(seq 1 100); do
    pid[$n]=$(pgrep -f -- "$pat" | head -1 || true)
    [[ -z ${pid[$n]} ]] || break
    kill -0 "$run_pid" 2>/dev/null || break
    sleep 0.1
  done
  [[ -n ${pid[$n]} ]] || { echo "soak.sh: no $n process found:"; tail -n 5 "$out"/run/*.log; exit 1; }
done
echo "soak.sh: $duration_s s at $lanes lanes on domain $domain, a sample every $interval_s s" \
  "(RSS judged from $warmup_s s); load average at start: $load_start"
echo "  pids: $(for n in "${names[@]}"; do printf '%s %s  ' "$n" "${pid[$n]}"; done)"
# Every syscall (sendmsg, recvmsg, futex, ... which /proc/PID/io does not count), reported only:
# perf counts the raw_syscalls:sys_enter tracepoint of each process's threads in the kernel and
# prints the count every 0.2 s; it ends with its process. Its clock starts at launch (`date`).
declare -A perf_at=()
if ((use_perf)) && command -v perf >/dev/null &&
   perf stat -e raw_syscalls:sys_enter -x, true >/dev/null 2>&1; then
  for n in "${names[@]}"; do
    perf_at[$n]=$EPOCHREALTIME
    perf stat -e raw_syscalls:sys_enter -x, -I 200 -p "${pid[$n]}" -o "$out/run/perf-$n.csv" \
      >/dev/null 2>&1 &
  done
else
  use_perf=0
  echo "  (no perf: every syscall not counted)"
fi

# sample T TICK EPISODES: one row per process, the counters as /proc has them now. The main
# thread's status is one of the task/*/status files, so each thread's context switches are
# counted once; VmRSS (the process's) is the first of them.
echo "t_s,process,tick,lane_steps,episodes,syscr,syscw,rchar,wchar,vcsw,nvcsw,cpu_s,rss_kb,load1" >"$csv"
hz=$(getconf CLK_TCK)
sample() {
  local t=$1 tick=$2 episodes=$3 n p load row
  load=$(cut -d' ' -f1 /proc/loadavg)
  for n in "${names[@]}"; do
    p=${pid[$n]}
    # (a thread may end between the glob and the read: cat goes on without it)
    row=$(cat "/proc/$p/io" "/proc/$p/stat" "/proc/$p/task/"*/status 2>/dev/null |
      awk -v p="$p" -v hz="$hz" '
        $1 == "rchar:" { rc = $2 } $1 == "wchar:" { wc = $2 }
        $1 == "syscr:" { sr = $2 } $1 == "syscw:" { sw = $2 }
        index($0, p " (") == 1 { s = $0; sub(/^.*\) /, "", s); split(s, f, " ")
                                 cpu = (f[12] + f[13]) / hz; have = 1 }
        $1 == "VmRSS:" && rss == "" { rss = $2 }
        $1 == "voluntary_ctxt_switches:" { vc += $2 }
        $1 == "nonvoluntary_ctxt_switches:" { nvc += $2 }
        END { if (have && rss != "" && sr != "")
                printf "%s,%s,%s,%s,%d,%d,%.2f,%s", sr, sw, rc, wc, vc, nvc, cpu, rss }' || true)
    [[ -n $row ]] || { echo "soak.sh: $n (pid $p) is gone at t = $t s"; tail -n 3 "$out/run/$n.log"; exit 1; }
    echo "$t,$n,$tick,$((tick * lanes)),$episodes,$row,$load" >>"$csv"
  done
}

# When to sample, and the tick: the environment's progress samples (topic saic_progress, 4 a
# second, the tick and episodes done at that moment), read by one saic-ctl that joins as the run
# starts and is the only participant beside the five. The environment logs no progress line
# (--progress-s 0), so none of the five makes a read/write-family call for the soak: with the log
# line as the clock, its one counted call per sample was the soak's own. The first progress
# sample of phase 0 is sample 0; then the first at or after each further interval (the phase's
# clock: t counted from sample 0, EPOCHREALTIME). (saic-ctl ends with --seconds or the run.)
CYCLONEDDS_URI="file://$dds_config" stdbuf -oL "$build/tools/ctl/saic-ctl" --domain "$domain" \
  echo saic_progress --count 0 --seconds $((duration_s + 240)) >"$out/run/progress.txt" 2>"$out/run/ctl.log" &
ctl_pid=$!
exec {log_fd}< <(tail -n +1 -F --pid="$ctl_pid" "$out/run/progress.txt" 2>/dev/null |
  grep --line-buffered -E '^progress run [0-9]+ phase 0 ')
z="" k=0
while ((k <= samples)); do
  if ! IFS= read -r -t $((interval_s * 3 + 60)) -u "$log_fd" line; then
    kill -0 "$run_pid" 2>/dev/null && what="stalled (no progress sample for $((interval_s * 3 + 60)) s)" || what="ended"
    echo "soak.sh: the run $what after $k samples:"; tail -n 3 "$out"/run/*.log; exit 1
  fi
  now_us=${EPOCHREALTIME/./}  # (microseconds; bash's clock, no fork per sample)
  if [[ -z $z ]]; then
    z_us=$now_us z=${now_us:0:-6}.${now_us: -6}
  fi
  d_us=$((now_us - z_us))
  ((d_us >= k * interval_s * 1000000)) || continue
  t=$((d_us / 1000000)).$(printf '%03d' $((d_us / 1000 % 1000)))
  tick=$(sed -E 's/.* tick ([0-9]+) .*/\1/' <<<"$line")
  episodes=$(sed -E 's/.* episodes_done ([0-9]+) of .*/\1/' <<<"$line")
  sample "$t" "$tick" "$episodes"
  [[ $k == 0 ]] || printf '  [%6.0f s] tick %s, %s episodes, load %s\n' "$t" "$tick" "$episodes" \
    "$(cut -d' ' -f1 /proc/loadavg)"
  k=$((k + 1))
done
load_end=$(cut -d' ' -f1-3 /proc/loadavg)
kill -TERM "$ctl_pid" 2>/dev/null || true
ctl_pid=""
kill -TERM "$run_pid" 2>/dev/null || true
wait "$run_pid" 2>/dev/null || true
run_pid=""

# perf's counts at each sample: its cumulative count, interpolated linearly at the sample's time
# in perf's clock (the sample's time less perf's start), as the last column of soak.csv.
if ((use_perf)); then
  offs=""
  for n in "${names[@]}"; do offs+=" $(awk -v a="${perf_at[$n]}" -v z="$z" 'BEGIN { print a - z }')"; done
  perf_files=()
  for n in "${names[@]}"; do perf_files+=("$out/run/perf-$n.csv"); done
  awk -F, -v names="${names[*]}" -v offs="$offs" -v last_file="$csv" '
    BEGIN { n = split(names, N, " "); split(offs, O, " "); for (i = 1; i <= n; i++) off[N[i]] = O[i] }
    FILENAME != last_file {
      if ($0 ~ /^#/ || NF < 2 || $2 !~ /^[0-9]+$/) next
      q = FILENAME; sub(/.*perf-/, "", q); sub(/[.]csv$/, "", q); j = ++np_[q]; tt[q, j] = $1; cum[q, j] = cum[q, j - 1] + $2; next }
    FNR == 1 { print $0 ",all_syscalls"; next }
    { q = $2; tau = $1 - off[q]; j = (q in at) ? at[q] : 1
      while (j < np_[q] && tt[q, j] < tau) j++
      at[q] = j; v = ""
      if (np_[q] > 0 && tau <= tt[q, np_[q]] + 0.2) {
        t0 = (j > 1) ? tt[q, j - 1] : 0; c0 = (j > 1) ? cum[q, j - 1] : 0
        v = (tt[q, j] > t0 && tau < tt[q, j]) ? c0 + (cum[q, j] - c0) * (tau - t0) / (tt[q, j] - t0) : cum[q, j]
        v = sprintf("%.0f", v) }
      print $0 "," v }' "${perf_files[@]}" "$csv" >"$csv.tmp"
  mv "$csv.tmp" "$csv"
fi
printf '%s\n%s\n' "$load_start" "$load_end" >"$out/run/load.txt"
fi  # (the run, unless --analyze)

# Per process and interval: delta(counter) / delta(lane-steps); CPU in microseconds; RSS and the
# load at the interval's end; lane-steps/s over the interval (wall clock, from the log's stamps).
per_step="$out/per_step.csv"
awk -F, '
  BEGIN { print "t_s,process,lane_steps,syscalls,bytes,vcsw,nvcsw,cpu_us,rss_kb,lane_steps_per_s,load1,all_syscalls" }
  NR == 1 { next }
  $2 in t {
    d = $4 - ls[$2]
    if (d > 0)
      printf "%s,%s,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%s,%.0f,%s,%s\n", $1, $2, d,
             ($6 + $7 - sys[$2]) / d, ($8 + $9 - by[$2]) / d, ($10 - vc[$2]) / d,
             ($11 - nvc[$2]) / d, ($12 - cpu[$2]) * 1e6 / d, $13, d / ($1 - t[$2]), $14,
             ($15 != "" && all[$2] != "") ? sprintf("%.6g", ($15 - all[$2]) / d) : "" }
  { t[$2] = $1; ls[$2] = $4; sys[$2] = $6 + $7; by[$2] = $8 + $9; vc[$2] = $10; nvc[$2] = $11
    cpu[$2] = $12; all[$2] = $15 }' "$csv" >"$per_step"

# The verdict, per process. Each series: its median m over the run's intervals (RSS: over the
# samples at and after the warm-up); trend = least-squares slope against t x the run's length,
# in % of m; drift (RSS) = max |x - m| / m.
fail=0
{
  echo "soak: $duration_s s at $lanes lanes, one decentralized phase (pac B = 1, 8x8, goal 1, epsilon 1),"
  echo "a sample every $interval_s s from /proc; per lane-step = delta(counter) / delta(ticks x lanes) per interval"
  echo "bounds: trend of syscalls, bytes and voluntary context switches per lane-step within +-$bound % of the"
  echo "median$( ((rss_only)) && echo ' (reported only: --rss-only)'); RSS from $warmup_s s within +-$rss_bound % of its median; CPU and lane-steps/s reported"
  echo "load average at start: $load_start; at end: $load_end"
  echo
  awk -F, -v names="${names[*]}" -v run_s="$duration_s" -v warm="$warmup_s" -v b="$bound" \
      -v rb="$rss_bound" -v rss_only="$rss_only" '
    function median(a, n,   i, j, x, s) {  # of a[1..n], by insertion sort into s
      for (i = 1; i <= n; i++) { x = a[i]; for (j = i - 1; j >= 1 && s[j] > x; j--) s[j + 1] = s[j]; s[j + 1] = x }
      return (n % 2) ? s[(n + 1) / 2] : (s[n / 2] + s[n / 2 + 1]) / 2
    }
    function trend(a, tt, n, m,   i, st, sx, stt, stx, den, slope) {  # % of m over the run
      for (i = 1; i <= n; i++) { st += tt[i]; sx += a[i]; stt += tt[i] * tt[i]; stx += tt[i] * a[i] }
      den = n * stt - st * st; slope = (den > 0) ? (n * stx - st * sx) / den : 0
      if (m == 0) return (slope == 0) ? 0 : 1e9
      return slope * run_s / m * 100
    }
    function series(p, col, from,   n, i) {  # the column of process p into v[], its t into tv[]
      delete v; delete tv; n = 0
      for (i = 1; i <= rows; i++) if (proc[i] == p && t[i] >= from) { n++; v[n] = x[i, col]; tv[n] = t[i] }
      return n
    }
    function abs(y) { return y < 0 ? -y : y }
    function pct(y) { return (y >= 1e8) ? "inf" : sprintf("%+.2f%%", y) }
    NR == 1 { next }
    { rows++; t[rows] = $1; proc[rows] = $2; for (c = 3; c <= NF; c++) x[rows, c] = $c }
    END {
      printf "%-12s %3s | %9s %8s | %9s %8s | %9s %8s | %8s %8s | %7s %6s %7s | %8s %7s | %9s %6s | %s\n",
             "process", "n", "syscalls", "trend", "bytes", "trend", "vcsw", "trend", "CPU us", "trend",
             "RSS MB", "drift", "trend", "all sys", "trend", "lane-st/s", "trend", "verdict"
      np = split(names, P, " ")
      for (k = 1; k <= np; k++) {
        p = P[k]; verdict = "ok"; why = ""
        n = series(p, 4, 0)
        line = sprintf("%-12s %3d |", p, n)
        for (c = 4; c <= 6; c++) {  # syscalls, bytes, vcsw: judged
          series(p, c, 0); m = median(v, n); tr = trend(v, tv, n, m)
          ok = (abs(tr) <= b)
          if (!ok && !rss_only) { verdict = "FAIL"; why = why " " (c == 4 ? "syscalls" : c == 5 ? "bytes" : "vcsw") }
          line = line sprintf(" %9.4g %8s |", m, pct(tr) (ok ? "" : "!"))
        }
        series(p, 8, 0); m = median(v, n); line = line sprintf(" %8.4g %8s |", m, pct(trend(v, tv, n, m)))
        nr = series(p, 9, warm); m = median(v, nr); dr = 0
        for (i = 1; i <= nr; i++) if (abs(v[i] - m) / m * 100 > dr) dr = abs(v[i] - m) / m * 100
        if (dr > rb) { verdict = "FAIL"; why = why " RSS" }
        line = line sprintf(" %7.1f %5.2f%%%s %7s |", m / 1024, dr, (dr > rb ? "!" : " "), pct(trend(v, tv, nr, m)))
        na = 0; series(p, 12, 0); for (i = 1; i <= n; i++) if (v[i] != "") { na++; w[na] = v[i] + 0; tw[na] = tv[i] }
        if (na > 0) { m = median(w, na); line = line sprintf(" %8.4g %7s |", m, pct(trend(w, tw, na, m))) }
        else line = line sprintf(" %8s %7s |", "-", "-")
        series(p, 10, 0); m = median(v, n)
        line = line sprintf(" %9.0f %6s | %s%s", m, sprintf("%+.1f%%", trend(v, tv, n, m)), verdict, why)
        print line
        if (verdict != "ok") failed = 1
      }
      printf "\nmedian over the run'"'"'s intervals; trend = least-squares slope x %d s in %% of the median (! = beyond the bound);\n", run_s
      printf "syscalls = syscr + syscw, bytes = rchar + wchar (read/write-family calls on files, pipes, eventfds:\n"
      printf "not sendmsg/recvmsg on sockets), vcsw = voluntary context switches (all threads), per lane-step;\n"
      printf "CPU us = utime + stime per lane-step; RSS MB: median from %d s, drift = max |x - median|, trend over\n", warm
      printf "those samples; all sys: every syscall per lane-step (perf, raw_syscalls:sys_enter; reported only);\n"
      printf "lane-st/s: wall-clock lane-steps/s of the environment (reported only)\n"
      printf "\nsplit by least squares over the intervals, delta = a x seconds + b x lane-steps (reported only;\n"
      printf "per-s share = a / (a + b x the median lane-steps/s)):\n"
      printf "%-12s | %9s %11s %10s | %11s %11s %10s\n", "process", "vcsw a/s", "b/lane-step", "per-s share", "all sys a/s", "b/lane-step", "per-s share"
      for (k = 1; k <= np; k++) {
        p = P[k]; line = sprintf("%-12s |", p)
        n = series(p, 10, 0); r = median(v, n)
        for (c = 6; c <= 12; c += 6) {
          stt = stl = sll = stc = slc = 0; got = 0
          for (i = 1; i <= rows; i++) if (proc[i] == p && x[i, c] != "" && x[i, 10] > 0) {
            l = x[i, 3]; dt = l / x[i, 10]; dc = x[i, c] * l; got++
            stt += dt * dt; stl += dt * l; sll += l * l; stc += dt * dc; slc += l * dc }
          den = stt * sll - stl * stl
          if (got < 2 || den <= 0) { line = line sprintf(" %*s %11s %10s |", (c == 6 ? 9 : 11), "-", "-", "-"); continue }
          a = (stc * sll - stl * slc) / den; bb = (stt * slc - stl * stc) / den
          sh = (a + bb * r != 0) ? a / (a + bb * r) * 100 : 0
          line = line sprintf(" %*.4g %11.4g %9.1f%% |", (c == 6 ? 9 : 11), a, bb, sh)
        }
        print line
      }
      exit failed
    }' "$per_step" || fail=1
} >"$out/summary.txt"  # a group, not a pipeline: `fail` is set in this shell
cat "$out/summary.txt"

# The figure: each per-lane-step series and RSS as a share of its own median (the bounds
# dashed), and the wall-clock rate, against time. One block per process for gnuplot (index k).
dat="$out/run/per_step.dat"
for n in "${names[@]}"; do
  awk -F, -v n="$n" '$2 == n { print }' "$per_step"
  printf '\n\n'
done >"$dat"
if ((duration_s % 60 == 0)); then span="$((duration_s / 60)) min"; else span="$duration_s s"; fi
cols="4 5 6 7 8 9" perf_plot="set title 'every syscall per lane-step: not counted (no perf)'; plot 1 notitle"
if ((use_perf)); then
  cols+=" 12"
  perf_plot="set title 'every syscall per lane-step (perf; reported)'
plot for [k=1:5] \"$dat\" index (k - 1) using 1:(share(12, k)) with linespoints lw 1.5 pt k ps 0.6 title P[k], @band"
fi
gnuplot <<GP
set terminal pngcairo size 1200,1300 font "sans,10"
set output "$png"
set datafile separator ","
set multiplot layout 4,2 title "soak: $lanes lanes, $span, a sample every $interval_s s, sampled from /proc; each series / its median (dashed: +-$bound %; clipped at +-25 %)"
set grid
set key top left horizontal font ",9"
set xrange [0:$duration_s]
set xlabel "time since the phase started (s)"
array P[5] = ["environment", "channel", "agent1", "agent2", "coordinator"]
# each process's median of each column (RSS: from the warm-up on, as judged)
do for [k=1:5] {
  do for [c in "$cols"] {
    stats "$dat" index (k - 1) using (c == 9 && column(1) < $warmup_s ? NaN : column(c + 0)) nooutput
    eval sprintf("m%s_%d = STATS_median", c, k)
  }
}
m(c, k) = value(sprintf("m%d_%d", c, k))
share(c, k) = (m(c, k) != 0) ? column(c) / m(c, k) : NaN
set yrange [0.75:1.25]  # (a series beyond +-25 % leaves the panel)
band = sprintf("%f with lines dt 2 lc rgb 'gray40' notitle, %f with lines dt 2 lc rgb 'gray40' notitle", 1 - $bound / 100.0, 1 + $bound / 100.0)
set title "syscalls (syscr + syscw) per lane-step"
plot for [k=1:5] "$dat" index (k - 1) using 1:(share(4, k)) with linespoints lw 1.5 pt k ps 0.6 title P[k], @band
set title "bytes (rchar + wchar) per lane-step"
plot for [k=1:5] "$dat" index (k - 1) using 1:(share(5, k)) with linespoints lw 1.5 pt k ps 0.6 title P[k], @band
set title "voluntary context switches per lane-step"
plot for [k=1:5] "$dat" index (k - 1) using 1:(share(6, k)) with linespoints lw 1.5 pt k ps 0.6 title P[k], @band
$perf_plot
set title "involuntary context switches per lane-step (reported)"
plot for [k=1:5] "$dat" index (k - 1) using 1:(share(7, k)) with linespoints lw 1.5 pt k ps 0.6 title P[k], @band
set title "CPU time per lane-step (reported)"
plot for [k=1:5] "$dat" index (k - 1) using 1:(share(8, k)) with linespoints lw 1.5 pt k ps 0.6 title P[k], @band
set title "RSS (dashed: +-$rss_bound %; shaded: before $warmup_s s, not judged)"
band = sprintf("%f with lines dt 2 lc rgb 'gray40' notitle, %f with lines dt 2 lc rgb 'gray40' notitle", 1 - $rss_bound / 100.0, 1 + $rss_bound / 100.0)
set object 1 rect from 0, graph 0 to $warmup_s, graph 1 fc rgb "#eeeeee" fs solid behind
plot for [k=1:5] "$dat" index (k - 1) using 1:(share(9, k)) with linespoints lw 1.5 pt k ps 0.6 title P[k], @band
unset object 1
set title "wall-clock lane-steps/s (reported)"
set yrange [0:*]
plot "$dat" index 0 using 1:10 with linespoints lw 2 pt 7 ps 0.6 notitle
unset multiplot
GP
echo "soak.sh: $csv, $per_step, $out/summary.txt, $png"
exit $fail
