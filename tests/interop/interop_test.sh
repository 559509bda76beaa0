#!/usr/bin/env bash
# Another vendor's participant in a running saic system: saic_fastdds_peer (eProsima Fast DDS
# 2.9, its types from idl/ through fastddsgen) watches a small run and changes its budget.
#   interop_test.sh ROOT BUILD DOMAIN CONTROL_DOMAIN PEER
# The whole test runs in a network namespace of its own with only loopback up (and a multicast
# route through lo, so that a multicast send is captured instead of failing), so nothing can
# leave the machine whatever a setting says. It checks:
#   1. the peer receives samples of every topic type (the 14 of idl/saic_topics.idl), and what
#      it decodes of the durable ones is what saic-ctl prints, line for line: the phase
#      control, results, phase summaries, Q-tables and every process's status (saic-ctl echo),
#      the codebooks' headers and codes (against saic-ctl's maps), the settings in effect
#      (saic-ctl channel show), the progress' phase, kind, scheme and width; each phase's final
#      step result has its phase summary's ticks and episodes;
#   2. the peer's ChannelSettings (the version after the one in effect, a request id of its
#      own) is applied by the channel, which names the request (its log, ChannelStats); both
#      agents encode with B = 1 from the next tick (their logs), saic-ctl status shows width 1
#      and channel show the new version, and the watching peer sees codes and deliveries of
#      1 bit under budget 1 and none of 2 bits under it;
#   3. a capture of everything on lo but unicast from loopback to loopback holds the test's own
#      multicast probe and nothing else, a capture of the peer's fixed ports shows its traffic
#      on loopback, and (the negative control, before, on CONTROL_DOMAIN) the peer with Fast
#      DDS's defaults is seen multicasting.
# Skipped (77) where the namespace, tcpdump or the peer (Fast DDS packages) is missing.
set -euo pipefail
root=$1 build=$2 domain=$3 control=$4 peer=$5

if [[ -z ${SAIC_INTEROP_IN_NETNS:-} ]]; then
  [[ -x $peer ]] || { echo "SKIP: $peer was not built (no libfastrtps-dev or fastddsgen, or SAIC_INTEROP=OFF)"; exit 77; }
  command -v tcpdump >/dev/null || { echo "SKIP: tcpdump is not installed"; exit 77; }
  command -v unshare >/dev/null || { echo "SKIP: unshare is missing"; exit 77; }
  ns=(unshare --net)
  [[ $(id -u) == 0 ]] || ns=(unshare --map-root-user --net)
  "${ns[@]}" true 2>/dev/null || { echo "SKIP: cannot make a network namespace (${ns[*]})"; exit 77; }
  SAIC_INTEROP_IN_NETNS=1 exec "${ns[@]}" bash "$0" "$@"
fi

# --- inside the namespace: loopback only ---------------------------------------------------
ip link set lo up
# A route for multicast through lo: a multicast send then goes out (and into the capture)
# instead of failing with "network unreachable", so the capture could show one.
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
links=$(ip -o link show | awk -F': ' '{ print $2 }' | tr '\n' ' ')
[[ $links == "lo " ]] || { echo "FAIL: the namespace has links '$links', not lo alone"; exit 1; }

source "$root/tests/dds/lib.sh"  # start, finish, await_log, fail, the cleanup trap
ctl="$build/tools/ctl/saic-ctl"
t_start=$SECONDS

# 1. The negative control, on a domain and in a network namespace of its own (so that the
# kernel's IGMP reports of its group memberships stay out of the test's capture): the peer with
# Fast DDS's defaults multicasts its discovery, and a capture shows it.
defaults=$(unshare --net bash -c '
  set -eu
  ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo
  tcpdump -i lo -n -U -w "$1/control.pcap" "ip and dst net 224.0.0.0/4" >"$1/tcpdump_control.log" 2>&1 &
  t=$!
  for _ in $(seq 100); do grep -q "listening on lo" "$1/tcpdump_control.log" && break; sleep 0.1; done
  "$2" watch --fastdds-defaults --domain "$3" --seconds 1.5 >"$1/control.log" 2>&1 || true
  sleep 0.3
  kill -INT $t && wait $t || true
  tcpdump -r "$1/control.pcap" -n 2>/dev/null | grep -c "> 239.255.0.1.$((7400 + 250 * $3)): UDP" || true
' control "$workdir" "$peer" "$control")
((${defaults:-0} > 0)) || fail "negative control: Fast DDS's defaults sent no multicast the capture saw"

# 2. The captures, before anything of the test talks (root in this namespace): every packet on
# lo but unicast from loopback to loopback (so any multicast or broadcast, whatever its
# addresses), and the first packets to the peer's ports (its traffic runs on loopback).
base=$((7400 + 250 * domain))
tcpdump -i lo -n -U -w "$workdir/other.pcap" \
  'not ((ip and src net 127.0.0.0/8 and dst net 127.0.0.0/8) or (ip6 and src host ::1 and dst host ::1))' \
  >"$workdir/tcpdump.log" 2>&1 &
children+=($!)
tcpdump_pid=$!
tcpdump -i lo -n -U -c 200 -w "$workdir/peer.pcap" "udp and (dst port $((base + 70)) or dst port $((base + 71)))" \
  >"$workdir/tcpdump_peer.log" 2>&1 &
children+=($!)
for f in tcpdump tcpdump_peer; do
  await_log "$workdir/$f.log" 'listening on lo' 10 || fail "tcpdump did not start: $(cat "$workdir/$f.log")"
done
# The control probe: one multicast datagram of our own (discard port 9), which the capture
# must show.
echo saic-interop-probe >/dev/udp/239.255.0.1/9 || fail "the multicast control probe could not be sent"
# 3. A small run: pac, B = 1 and 2, then a long greedy execution (ended by the test).
cp "$root/tests/data/small.pbtxt" "$workdir/small.pbtxt"
start run 90 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
  --scheme pac --bits 2 --rate-set "1 2" --episodes 4000 --greedy-episodes 3000000 --seed 3 \
  --domain "$domain" --out "$workdir/dds" --timeout-s 20
# The peer, from the start: the per-step topics are volatile, and each phase's final step
# result comes once.
start watch 90 "$peer" watch --domain "$domain" --seconds 80
await_log "$workdir/dds/agent1.log" 'greedy execution, trained B: 1 2' 60 "${pid[run]}" ||
  fail "no greedy execution: $(tail -n 3 "$workdir"/dds/*.log)"
sleep 1.5  # a status report of the phase (about once a second)

# 4. What saic-ctl reads of every durable topic, while the peer keeps watching.
"$ctl" --domain "$domain" echo saic_phase_control --count 1 >"$workdir/ctl_phase.txt" || fail "echo phase control"
"$ctl" --domain "$domain" echo saic_result --count 0 --seconds 1.5 >"$workdir/ctl_result.txt" || fail "echo result"
"$ctl" --domain "$domain" echo saic_phase_summary --count 0 --seconds 1.5 >"$workdir/ctl_summary.txt" || fail "echo summary"
"$ctl" --domain "$domain" echo saic_process_status --count 0 --seconds 1.5 >"$workdir/ctl_status.txt" || fail "echo status"
"$ctl" --domain "$domain" channel show >"$workdir/ctl_stats.txt" || fail "channel show"
"$ctl" --domain "$domain" echo saic_progress --count 1 >"$workdir/ctl_progress.txt" || fail "echo progress"
for a in 1 2; do
  "$ctl" --domain "$domain" echo saic_codebook --agent $a --count 0 --seconds 1.5 >"$workdir/ctl_codebook$a.txt" ||
    fail "echo codebook $a"
  "$ctl" --domain "$domain" echo saic_qtable --agent $a --count 0 --seconds 1.5 >"$workdir/ctl_qtable$a.txt" ||
    fail "echo qtable $a"
done

# 5. The peer changes the budget to 1 (written once the channel's reader and the watching
# peer's matched): applied, named, followed by both agents.
"$peer" set --domain "$domain" --bits 1 --readers 2 --timeout-s 10 >"$workdir/set.txt" 2>&1 ||
  fail "the peer's channel settings were not applied: $(cat "$workdir/set.txt")"
cat "$workdir/set.txt"
tick=$(grep -oE 'applied from tick [0-9]+' "$workdir/set.txt" | grep -oE '[0-9]+$')
request=$(grep -oE 'request [0-9]+' "$workdir/set.txt" | head -1 | grep -oE '[0-9]+$')
version=$(grep -oE 'wrote version [0-9]+' "$workdir/set.txt" | grep -oE '[0-9]+$')
[[ -n $tick && -n $request && -n $version ]] || fail "set printed no tick, request or version"
for a in 1 2; do
  await_log "$workdir/dds/agent$a.log" "B = 1 from tick $((tick + 1)) " 10 ||
    fail "agent $a did not switch to B = 1 at tick $((tick + 1)): $(grep 'B = ' "$workdir/dds/agent$a.log")"
done
grep -qF "settings version $version (request $(printf '%x' "$request")) from tick $tick:" "$workdir/dds/channel.log" ||
  fail "the channel's log does not name request $request: $(grep 'settings version' "$workdir/dds/channel.log" | tail -n 3)"
sleep 1.5
"$ctl" --domain "$domain" status >"$workdir/status1.txt" || fail "status"
widths=$(awk 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "bits") c = i }
              $1 ~ /^agent[12]$/ { printf "%s=%s ", $1, $c }' "$workdir/status1.txt")
[[ $widths == "agent1=1 agent2=1 " ]] || fail "status widths '$widths', expected 1: $(cat "$workdir/status1.txt")"
"$ctl" --domain "$domain" channel show >"$workdir/show.txt" || fail "channel show"
grep -qE "settings version $version \(from tick $tick\): budget 1 bits" "$workdir/show.txt" ||
  fail "channel show: $(head -n 1 "$workdir/show.txt")"
sleep 0.5  # codes and deliveries of 1 bit reach the peer

# 6. The peer's account, then the run's end.
kill -INT "${pid[watch]}"
finish watch >/dev/null || fail "the peer's watch failed: $(tail -n 5 "$workdir/watch.log")"
kill -INT "${pid[run]}" 2>/dev/null || true
wait "${pid[run]}" 2>/dev/null || true
w=$workdir/watch.log
has() { grep -qxF -- "$1" "$w"; }

# 6a. Every topic type came.
for t in observation code delivered action step_result phase_control codebook channel_settings \
         channel_stats process_status phase_summary qtable progress result; do
  n=$(awk -v t="saic_$t" '$1 == "summary" && $2 == "count" && $3 == t { print $4 }' "$w")
  ((${n:-0} > 0)) || fail "the peer received no saic_$t sample: $(grep '^summary' "$w")"
done
# 6b. The durable ones decode as saic-ctl decodes them (every line saic-ctl printed).
checked=0
for f in ctl_phase ctl_result ctl_summary ctl_qtable1 ctl_qtable2; do
  [[ -s $workdir/$f.txt ]] || fail "saic-ctl printed nothing in $f"
  while IFS= read -r line; do
    has "$line" || fail "the peer never decoded saic-ctl's '$line'"
    checked=$((checked + 1))
  done <"$workdir/$f.txt"
done
# Status: each process's line as saic-ctl printed it last before the change.
for p in environment channel agent1 agent2 coordinator; do
  line=$(grep "^process_status $p " "$workdir/ctl_status.txt" | tail -n 1)
  [[ -n $line ]] || fail "saic-ctl saw no status of $p"
  has "$line" || fail "the peer never decoded saic-ctl's '$line'"
  checked=$((checked + 1))
done
# The channel's settings in effect before the change, then the peer's own request applied.
settings=$(grep -oE '^channel run [0-9]+ phase [0-9]+ ' "$workdir/ctl_stats.txt")
in_effect=$(grep -oE 'settings version .*, flip [^ ]+' "$workdir/ctl_stats.txt" | head -n 1)
grep -F -- "$in_effect" "$w" | grep -q "^$settings" || fail "the peer never saw '$settings...$in_effect'"
grep -qE "^channel run .* settings version $version \(from tick $tick\): budget 1 bits, .* request $request$" "$w" ||
  fail "the peer did not see its own request $request applied"
grep -qE "^channel_settings run 0 version $version budget 1 .* request $request$" "$w" ||
  fail "the peer did not read back its own channel settings"
# Progress: saic-ctl's sample's phase, kind, scheme and width among the peer's.
progress=$(grep -oE '^progress run [0-9]+ phase [0-9]+ kind [a-z_]+ scheme [a-z_]+ bits [0-9]+' "$workdir/ctl_progress.txt")
[[ -n $progress ]] || fail "saic-ctl printed no progress"
grep -q "^$progress " "$w" || fail "the peer saw no '$progress ...'"
checked=$((checked + 3))
# Codebooks: saic-ctl's header lines, and the codes of its maps equal to the peer's.
python3 - "$w" "$workdir/ctl_codebook1.txt" "$workdir/ctl_codebook2.txt" <<'PY' || fail "codebooks differ"
import re, sys
peer = {}
for line in open(sys.argv[1]):
    m = re.match(r"codebook_codes agent (\d+) scheme (\d+) bits (\d+):(.*)", line)
    if m:
        peer[m.group(1, 2, 3)] = m.group(4).split()
seen = 0
for path in sys.argv[2:]:
    lines = open(path).read().splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"codebook run \d+ agent (\d+) scheme (\d+) bits (\d+) version \d+ grid (\d+)", line)
        if not m:
            continue
        if line not in open(sys.argv[1]).read().splitlines():
            sys.exit(f"the peer never decoded saic-ctl's '{line}'")
        key, n = m.group(1, 2, 3), int(m.group(4))
        # the map: rows from y = n-1 down to 0, "y | c c c ...", G at the goal
        cells = {}
        for row in lines[i + 1 : i + 1 + n]:
            y, codes = row.split("|")
            for x, c in enumerate(codes.split()):
                cells[x + n * (int(y) - 1)] = c
        codes = peer.get(key)
        if codes is None or len(codes) != n * n:
            sys.exit(f"the peer has no codebook {key} of {n * n} codes: {codes}")
        bad = [c for c in range(n * n) if cells[c] != "G" and cells[c] != codes[c]]
        if bad:
            sys.exit(f"codebook {key}: cells {bad} differ: saic-ctl {cells}, peer {codes}")
        seen += 1
if seen < 4:
    sys.exit(f"only {seen} codebooks compared (expected 2 widths x 2 agents)")
print(f"{seen} codebooks: headers and codes as saic-ctl reads them")
PY
# Each phase's final step result counts the ticks and episodes of its phase summary (3 phases:
# centralized, pac with B = 1 and with B = 2).
phases=0
while read -r phase ticks episodes; do
  grep -qE "^step_result run 1 phase $phase tick $ticks episodes_finished $episodes lanes 0$" "$w" ||
    fail "no final step result of phase $phase at tick $ticks with $episodes episodes: $(grep '^step_result' "$w")"
  checked=$((checked + 1)) phases=$((phases + 1))
done < <(sed -nE 's/^phase summary run 1 phase ([0-9]+): ([0-9]+) ticks, [0-9]+ lane-steps, ([0-9]+) episodes.*/\1 \2 \3/p' \
  "$workdir/ctl_summary.txt")
((phases == 3)) || fail "$phases phase summaries from saic-ctl, expected 3: $(cat "$workdir/ctl_summary.txt")"
# 6c. The peer's per-step samples: the run's, and after the change of 1 bit under budget 1.
greedy=$(grep -oE '^phase_control run 1 phase [0-9]+ kind greedy_execution' "$workdir/ctl_phase.txt" | awk '{ print $5 }')
[[ -n $greedy ]] || fail "saic-ctl's phase control is not greedy execution: $(cat "$workdir/ctl_phase.txt")"
for t in observation code action; do
  grep -qE "^$t run 1 agent [12] phase $greedy tick [0-9]+: \[lane 0 " "$w" || fail "the peer decoded no $t of phase $greedy"
done
for a in 1 2; do
  grep -qE "^summary code agent $a bits 1 lanes [1-9]" "$w" || fail "the peer saw no 1-bit code from agent $a"
  grep -qE "^summary code agent $a bits 2 lanes [1-9]" "$w" || fail "the peer saw no 2-bit code from agent $a"
  grep -qE "^summary delivered agent $a budget 1 bits 1 lanes [1-9]" "$w" ||
    fail "the peer saw no 1-bit delivery under budget 1 to agent $a"
  grep -qE "^summary delivered agent $a budget 2 bits 2 lanes [1-9]" "$w" ||
    fail "the peer saw no 2-bit delivery under budget 2 to agent $a"
  ! grep -qE "^summary delivered agent $a budget 1 bits 2 " "$w" || fail "a 2-bit delivery under budget 1"
done

# 7. The capture: our probe, no other multicast, and the peer's traffic.
sleep 0.5
kill -INT "$tcpdump_pid"
wait "$tcpdump_pid" 2>/dev/null || true
mapfile -t other < <(tcpdump -r "$workdir/other.pcap" -n 2>/dev/null)
((${#other[@]} >= 1)) || fail "the capture lacks the control probe: it would not show multicast"
for p in "${other[@]}"; do
  [[ $p == *" > 239.255.0.1.9: UDP"* ]] || fail "a packet that is not unicast on loopback: $p"
done
((${#other[@]} == 1)) || fail "${#other[@]} multicast packets: ${other[*]}"
# (Fast DDS sends from sockets of its own; saic's processes send to the peer's fixed ports.)
fast=$(tcpdump -r "$workdir/peer.pcap" -n 2>/dev/null | grep -c ' > 127.0.0.1.' || true)
((fast > 0)) || fail "no packet to the peer's ports $((base + 70)), $((base + 71)) on loopback"
echo "interop: $checked lines and 4 codebooks as saic-ctl decodes them, every topic type read," \
  "budget 1 applied from tick $tick (request $request) and followed by both agents;" \
  "capture: nothing but loopback unicast and the control probe, $fast packets to the peer seen" \
  "(Fast DDS's defaults: $defaults multicast packets in 1.5 s);" \
  "$((SECONDS - t_start)) s"
