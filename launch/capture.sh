#!/usr/bin/env bash
# Captures a run's DDS traffic on loopback into a pcap that Wireshark/tshark decode as RTPS:
#   launch/capture.sh --pcap FILE [run-local.sh options...]
# It captures only the UDP ports of the run's domain (7400 + 250 * domain, 250 ports), runs
# launch/run-local.sh with the other options, then lists the topic names seen in the capture.
# Read it with: tshark -r FILE -Y 'rtps.param.topicName == "saic_observation"'
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
pcap="" domain=7 args=()
while (($#)); do
  case $1 in
    --pcap) pcap=$2; shift 2 ;;
    --domain) domain=$2; args+=(--domain "$2"); shift 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
[[ -n $pcap ]] || { echo "capture.sh: --pcap FILE is required" >&2; exit 2; }
command -v tshark >/dev/null || { echo "capture.sh: tshark is not installed (tools/setup.sh)" >&2; exit 2; }
[[ " ${args[*]} " == *" --domain "* ]] || args+=(--domain "$domain")
lo=$((7400 + 250 * domain))
hi=$((lo + 249))
tshark -q -i lo -f "udp portrange $lo-$hi" -w "$pcap" 2>"$pcap.tshark.log" &
cap=$!
trap 'kill "$cap" 2>/dev/null || true' EXIT
# tshark is capturing once it says so
for _ in $(seq 1 50); do grep -q 'Capturing on' "$pcap.tshark.log" 2>/dev/null && break; sleep 0.1; done
rc=0
"$root/launch/run-local.sh" "${args[@]}" || rc=$?
sleep 0.5
kill -INT "$cap" 2>/dev/null || true
wait "$cap" 2>/dev/null || true
trap - EXIT
echo "capture.sh: $(tshark -r "$pcap" 2>/dev/null | wc -l) packets in $pcap; topics seen:"
tshark -r "$pcap" -Y rtps -T fields -e rtps.param.topicName 2>/dev/null | tr ',' '\n' |
  grep -v '^$' | sort -u | sed 's/^/  /'
exit $rc
