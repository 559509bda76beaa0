#!/usr/bin/env bash
# Soak: one long decentralized phase of the five processes over DDS on
# loopback (launch/run-local.sh, 64 lanes, 8x8), sampled every --interval-s: each process's RSS
# (VmRSS in /proc/PID/status) and its lockstep steps/s (saic-ctl status, the rate of the
# process's last progress report, about a 1 s window). The environment also logs its own rate
# over each --interval-s window (saic-environment --progress-s): those windows, back to back,
# are the rate that is checked. After the warm-up, the drift of each series is its largest
# deviation from its own median, in %; RSS beyond --rss-bound (any process) fails the soak, and
# so does the environment's windowed rate beyond --rate-bound unless --no-rate-check (the short
# CI version: on a shared machine the rate moves with other work).
# --no-status samples RSS only: no saic-ctl participant joins the domain every interval.
#   bench/soak.sh [--minutes 10 | --seconds S] [--out DIR (results/soak)] [--build DIR]
#                 [--domain 157] [--lanes 64] [--interval-s 10] [--warmup-s 60]
#                 [--rss-bound 5] [--rate-bound 5] [--no-rate-check] [--no-status] [--png FILE]
#                 [--dds-config FILE (launch/dds/loopback.xml)]
# The phase is given more episodes than it can finish in the time (codebooks from Q*, so there
# is no centralized phase before it); the run is stopped when the time is up, and a process
# that fails meanwhile fails the soak. Writes DIR/soak.csv (one row per sample), DIR/summary.txt
# (the table it prints), DIR/rate.csv (the environment's windows), DIR/soak.png (gnuplot: RSS
# per process and steps/s over time) and the processes' logs in DIR/run.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
duration_s=600 out="$root/results/soak" build="${SAIC_BUILD_DIR:-$root/build}" domain=157
lanes=64 interval_s=10 warmup_s=60 rss_bound=5 rate_bound=5 check_rate=1 sample_status=1 png=""
dds_config=$root/launch/dds/loopback.xml
while (($#)); do
  case $1 in
    --minutes) duration_s=$(($2 * 60)); shift 2 ;;
    --seconds) duration_s=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --lanes) lanes=$2; shift 2 ;;
    --interval-s) interval_s=$2; shift 2 ;;
    --warmup-s) warmup_s=$2; shift 2 ;;
    --rss-bound) rss_bound=$2; shift 2 ;;
    --rate-bound) rate_bound=$2; shift 2 ;;
    --no-rate-check) check_rate=0; shift ;;
    --no-status) sample_status=0 check_rate=0; shift ;;  # RSS only, no saic-ctl participant
    --png) png=$2; shift 2 ;;
    --dds-config) dds_config=$(realpath "$2"); shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "soak.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
((duration_s > warmup_s + 2 * interval_s)) ||
  { echo "soak.sh: --seconds must exceed the warm-up by two intervals at least" >&2; exit 2; }
mkdir -p "$out"
out=$(cd "$out" && pwd)
png=${png:-$out/soak.png}
ctl="$build/tools/ctl/saic-ctl"
names=(environment channel agent1 agent2 coordinator)
rm -rf "$out/run"
mkdir -p "$out/run"

# The experiment: a workload that stays the same for as long as it runs, so that any drift is
# the processes' own. One decentralized phase (pac at B = 1 with its codebook from Q*,
# q_source EXACT: no centralized phase before it), the full per-step path through the
# environment, both agents and the channel, all 64 lanes busy; hysteretic learners that keep
# learning but explore at epsilon 1 throughout, and the goal in a corner (cell 1 of 8x8), so
# episodes stay long (about 60 steps, many truncated at the cap of 100) instead of shortening as
# the policy improves. The phase has more episodes than the time allows (at most about 6,000
# episodes/s here at 64 lanes); the environment preallocates 4 bytes per episode for the
# returns, so that memory is taken at the start, not during the soak.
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
cleanup() {
  local rc=$?
  if [[ -n $run_pid ]] && kill -0 "$run_pid" 2>/dev/null; then
    kill -TERM "$run_pid" 2>/dev/null || true
    wait "$run_pid" 2>/dev/null || true
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

load_start=$(uptime)
# run-local.sh stops every process when it gets SIGTERM; `timeout` is the backstop.
timeout --kill-after=5 $((duration_s + 120)) bash "$root/launch/run-local.sh" --build "$build" \
  --dds-config "$dds_config" --config "$out/run/soak.pbtxt" --scheme pac --bits 1 --seed 1 --domain "$domain" \
  --out "$out/run" --timeout-s 60 --progress-s "$interval_s" >"$out/run/run-local.log" 2>&1 &
run_pid=$!
# t = 0 when the environment starts the phase.
for _ in $(seq 1 300); do
  grep -q 'phase 0 (' "$out/run/environment.log" 2>/dev/null && break
  kill -0 "$run_pid" 2>/dev/null || { echo "soak.sh: the run ended before its phase began:"; tail -n 5 "$out"/run/*.log; exit 1; }
  sleep 0.1
done
grep -q 'phase 0 (' "$out/run/environment.log" || { echo "soak.sh: the phase did not start in 30 s"; exit 1; }
declare -A pid
for n in "${names[@]}"; do  # the process of each name: the one that reads our config
  case $n in
    agent1) pat="saic-agent --id 1 --config $out/run/soak.pbtxt " ;;
    agent2) pat="saic-agent --id 2 --config $out/run/soak.pbtxt " ;;
    *) pat="saic-$n --config $out/run/soak.pbtxt " ;;
  esac
  pid[$n]=$(pgrep -f -- "$pat" | head -1 || true)
  [[ -n ${pid[$n]} ]] || { echo "soak.sh: no $n process found"; exit 1; }
done
t0=$(date +%s.%N)
echo "soak.sh: $duration_s s at $lanes lanes on domain $domain, a sample every $interval_s s," \
  "warm-up $warmup_s s; load at start: $load_start"
echo "  pids: $(for n in "${names[@]}"; do printf '%s %s  ' "$n" "${pid[$n]}"; done)"

csv="$out/soak.csv"
{
  printf 't_s'
  for n in "${names[@]}"; do printf ',rss_kb_%s' "$n"; done
  for n in "${names[@]}"; do printf ',steps_per_s_%s' "$n"; done
  printf ',episode,load1\n'
} >"$csv"
k=0
while true; do
  k=$((k + 1))
  next=$(awk -v t0="$t0" -v k="$k" -v i="$interval_s" 'BEGIN { printf "%.3f", t0 + k * i }')
  now=$(date +%s.%N)
  wait_s=$(awk -v a="$next" -v b="$now" 'BEGIN { d = a - b; printf "%.3f", (d > 0 ? d : 0) }')
  sleep "$wait_s"
  t=$(awk -v a="$(date +%s.%N)" -v t0="$t0" 'BEGIN { printf "%.1f", a - t0 }')
  kill -0 "$run_pid" 2>/dev/null || { echo "soak.sh: the run ended at t = $t s:"; tail -n 3 "$out"/run/*.log; exit 1; }
  row=$t
  for n in "${names[@]}"; do
    rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/${pid[$n]}/status" 2>/dev/null || true)
    [[ -n $rss ]] || { echo "soak.sh: $n (pid ${pid[$n]}) is gone at t = $t s"; tail -n 3 "$out/run/$n.log"; exit 1; }
    row+=",$rss"
  done
  : >"$out/run/status.txt"
  if ((sample_status)); then
    "$ctl" --domain "$domain" status --seconds 1.5 >"$out/run/status.txt" 2>/dev/null || true
  fi
  for n in "${names[@]}"; do
    rate=$(awk -v n="$n" '$1 == n && $5 == "running" { print $9 }' "$out/run/status.txt")
    row+=",${rate:-}"
  done
  episode=$(awk '$1 == "environment" { print $8 }' "$out/run/status.txt")
  row+=",${episode:-},$(cut -d' ' -f1 /proc/loadavg)"
  echo "$row" >>"$csv"
  printf '  [%5.0f s] RSS MB: %s; environment %s steps/s, episode %s, load %s\n' "$t" \
    "$(echo "$row" | awk -F, '{ printf "%.1f %.1f %.1f %.1f %.1f", $2/1024, $3/1024, $4/1024, $5/1024, $6/1024 }')" \
    "$(echo "$row" | cut -d, -f7)" "${episode:-?}" "$(cut -d' ' -f1 /proc/loadavg)"
  (($(awk -v t="$t" -v d="$duration_s" -v i="$interval_s" 'BEGIN { print (t + i > d + 0.5) }'))) && break
done
load_end=$(uptime)
kill -TERM "$run_pid" 2>/dev/null || true
wait "$run_pid" 2>/dev/null || true
run_pid=""

# Drift after the warm-up: per column, the median m of the samples with t >= warm-up, and the
# largest |x - m| / m; also the change from the first to the last of those samples.
# The trend is the least-squares slope, as % of the median per 10 minutes (reported only).
drift() {  # drift COLUMN [CSV] -> "median maxdev% first last n trend%"
  local col=$1 file=${2:-$csv} pairs
  pairs=$(awk -F, -v c="$col" -v w="$warmup_s" 'NR > 1 && $1 >= w && $c != "" { print $1, $c }' "$file")
  [[ -n $pairs ]] || { echo "- - - - 0 -"; return; }
  local median
  median=$(cut -d' ' -f2 <<<"$pairs" | sort -g |
    awk '{ v[NR] = $1 } END { print ((NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }')
  awk -v m="$median" '{ d = ($2 - m) / m * 100; if (d < 0) d = -d; if (d > max) max = d
                        if (NR == 1) first = $2; last = $2
                        n++; st += $1; sx += $2; stt += $1 * $1; stx += $1 * $2 }
                      END { den = n * stt - st * st; slope = (den > 0) ? (n * stx - st * sx) / den : 0
                            printf "%s %.2f %s %s %d %.2f\n", m, max, first, last, n, slope * 600 / m * 100 }' <<<"$pairs"
}
# The environment's log: a line per window, "... N ticks/s over the last W s", stamped by spdlog
# ([YYYY-MM-DD HH:MM:SS.mmm]); t is the end of the window, from the line that starts the phase.
rate_csv="$out/rate.csv"
echo "t_s,ticks_per_s,window_s" >"$rate_csv"
awk '
  function secs(line,  a) { split(substr(line, 13, 12), a, ":"); return a[1] * 3600 + a[2] * 60 + a[3] }
  /environment: phase 0 \(/ && !z { z = secs($0); have = 1; next }
  have && /ticks\/s over the last/ {
    t = secs($0) - z; if (t < 0) t += 86400
    match($0, /[0-9.]+ ticks\/s over the last [0-9.]+ s/)
    split(substr($0, RSTART, RLENGTH), f, " ")
    printf "%.1f,%s,%s\n", t, f[1], f[6] }' "$out/run/environment.log" >>"$rate_csv"
fail=0
{
  echo "soak: $duration_s s, $lanes lanes, one decentralized phase (pac B = 1, 8x8, goal 1, epsilon 1), sampled every $interval_s s; drift = max |x - median| / median over the samples after the $warmup_s s warm-up; trend = least-squares slope x 10 min / median (reported, not checked)"
  echo "load at start: $load_start"
  echo "load at end:   $load_end"
  echo
  printf '%-12s %8s %8s %8s %7s %11s %5s   %8s %7s  %s\n' process "RSS MB" "first" "last" drift "trend/10min" "check" \
    "steps/s" drift "bound"
  c=0
  for n in "${names[@]}"; do
    c=$((c + 1))
    read -r rm rd rf rl _ rt < <(drift $((c + 1)))
    read -r sm sd _ _ _ _ < <(drift $((c + 6)))
    rss_ok=$(awk -v d="$rd" -v b="$rss_bound" 'BEGIN { print ((d <= b) ? "ok" : "FAIL") }')
    [[ $rss_ok == ok ]] || fail=1
    if [[ $sm == - ]]; then
      rate_txt="-" sd_txt="-" rate_ok="-"
    else
      rate_txt=$(printf '%.0f' "$sm") sd_txt=$(printf '%.1f%%' "$sd")
      rate_ok=$(awk -v d="$sd" -v b="$rate_bound" 'BEGIN { print ((d <= b) ? "ok" : "over") }')
      rate_ok="$rate_ok (reported)"  # the check is on the windows below
    fi
    printf '%-12s %8.1f %8.1f %8.1f %6.2f%% %10s%% %5s   %8s %7s  %s\n' "$n" "$(awk -v x="$rm" 'BEGIN { print x / 1024 }')" \
      "$(awk -v x="$rf" 'BEGIN { print x / 1024 }')" "$(awk -v x="$rl" 'BEGIN { print x / 1024 }')" \
      "$rd" "$rt" "$rss_ok" "$rate_txt" "$sd_txt" "$rate_ok"
  done
  echo
  echo "$(awk -F, -v w="$warmup_s" 'NR > 1 && $1 >= w { n++ } END { print n }' "$csv") samples after the warm-up;" \
    "environment: $(drift 7 | awk -v L="$lanes" '$1 == "-" { printf "rate not sampled"; next }
                                    { printf "median %.0f lockstep steps/s = %.0f lane-steps/s", $1, $1 * L }');" \
    "last episode $(tail -1 "$csv" | awk -F, '{ print ($(NF - 1) == "") ? "?" : $(NF - 1) }') of $episodes"
  read -r wm wd wf wl wn wt < <(drift 2 "$rate_csv")
  if [[ $wm == - ]]; then
    echo "environment's own windows: none logged after the warm-up"
    ((check_rate)) && fail=1
  else
    w_ok=$(awk -v d="$wd" -v b="$rate_bound" 'BEGIN { print ((d <= b) ? "ok" : "FAIL") }')
    if ((check_rate)); then [[ $w_ok == ok ]] || fail=1; else w_ok="${w_ok/FAIL/over} (not checked)"; fi
    printf 'environment, its own %s s windows back to back: median %.0f ticks/s (%.0f lane-steps/s), first %.0f, last %.0f, drift %.2f%%, trend %.2f%%/10min over %d windows: %s\n' \
      "$interval_s" "$wm" "$(awk -v x="$wm" -v L="$lanes" 'BEGIN { print x * L }')" "$wf" "$wl" "$wd" "$wt" "$wn" "$w_ok"
  fi
  echo "bounds: RSS +-$rss_bound % (every process); rate +-$rate_bound % (the environment's windows$( ((check_rate)) || echo ', not checked'))"
} >"$out/summary.txt"  # a group, not a pipeline: `fail` is set in this shell
cat "$out/summary.txt"

# The figure: RSS per process (top) and steps/s (bottom) against time, warm-up shaded.
if ((duration_s % 60 == 0)); then span="$((duration_s / 60)) min"; else span="$duration_s s"; fi
gnuplot <<GP
set terminal pngcairo size 1000,720 font "sans,11"
set output "$png"
set datafile separator ","
set multiplot layout $((sample_status ? 2 : 1)),1 title "soak: $lanes lanes, $span, a sample every $interval_s s (warm-up shaded)"
set grid
set key outside right
set lmargin 10
set xrange [0:$duration_s]
set object 1 rect from 0, graph 0 to $warmup_s, graph 1 fc rgb "#eeeeee" fs solid behind
set ylabel "RSS (MB)"
set yrange [0:*]
plot for [i=2:6] "$csv" using 1:(column(i) / 1024) with linespoints lw 2 pt (i + 3) ps 0.8 \
     title columnhead(i)[8:]
set xlabel "time since the phase started (s)"
$( ((sample_status)) || echo 'unset multiplot; exit')
set ylabel "lockstep steps/s (x $lanes = lane-steps/s)"
plot for [i=7:10] "$csv" using 1:(column(i)) with points pt (i - 2) ps 0.8 \
     title columnhead(i)[13:]." (1 s sample)", \
     "$rate_csv" using 1:2 with lines lw 3 lc rgb "black" title "environment ($interval_s s windows)"
unset multiplot
GP
echo "soak.sh: $csv, $out/summary.txt, $png"
exit $fail
