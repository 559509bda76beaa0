#!/usr/bin/env bash
# (c) The default configuration really is loopback-only. Two probe processes, CYCLONEDDS_URI
# unset (so the embedded launch/dds/loopback.xml applies), discover each other and each checks:
#   - its UDP sockets: none on a multicast address or on Cyclone's multicast ports
#     7400+250*D and 7401+250*D, and one on a unicast discovery port (positive control);
#   - /proc/net/igmp: no new membership of the default SPDP multicast group while it runs;
#   - Cyclone's own capture of every packet it sent and received: none to 224.0.0.0/4 or to the
#     multicast ports, and some sent to 127.0.0.0/8 (positive control).
# With Cyclone's defaults (or AllowMulticast=true) every one of these checks fails. Negative
# controls: a third probe binds a decoy socket to 127.0.0.1 on the multicast discovery port
# (no traffic) and must fail the socket check; the pcap reader has a unit test with a synthetic
# multicast packet (dds_layer.DdsPcap.*).
# Usage: multicast_off_test.sh PEER_BINARY DOMAIN
source "$(dirname "$0")/lib.sh"
peer=$1 domain=$2

for p in probe1 probe2; do
  start $p 30 "$peer" --role probe --domain "$domain" --peers 1 --seconds 15 \
    --pcap "$workdir/$p.pcap"
done
rc1=0 rc2=0
finish probe1 || rc1=$?
finish probe2 || rc2=$?
[[ $rc1 == 0 && $rc2 == 0 ]] || fail "a probe found multicast or no loopback traffic ($rc1, $rc2)"
grep -q "embedded loopback.xml" "$workdir/probe1.log" || fail "probe did not use loopback.xml"
# negative control, after the probes (it needs the multicast port of the same domain)
start decoy 30 "$peer" --role probe --domain "$domain" --peers 0 --seconds 2 --decoy
rc3=0
finish decoy || rc3=$?
[[ $rc3 == 1 ]] || fail "the decoy probe should have failed its socket check (exit $rc3)"
grep -q "FAIL: no socket on a multicast address or on the multicast ports" "$workdir/decoy.log" ||
  fail "the decoy probe did not fail on the socket check"
echo "ok: no multicast socket, membership or packet; discovery over 127.0.0.1"
