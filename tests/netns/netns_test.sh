#!/usr/bin/env bash
# The five processes on five hosts of their own: one network namespace each (saic-<pid>-<name>),
# joined by veth links to a bridge in a sixth namespace (the switch), unicast peers by address
# (10.77.<k>.1..5), multicast off, with packet loss on the links (nftables in the switch: this
# kernel has no netem) and a rate limit (tc tbf) on each agent's link. The result must be
# byte-identical to saic-lab train (and so to the loopback run, tests/dds equivalence).
#   netns_test.sh ROOT BUILD DOMAIN [LOSS_PERCENT (2)] [RATE (20mbit)]
# Needs root and `ip netns`; exits 77 (ctest's skip) where they are missing. Everything it makes
# is removed on exit, whatever happens.
set -euo pipefail
root=$1 build=$2 domain=$3 loss=${4:-2} rate=${5:-20mbit}
if [[ $(id -u) != 0 ]] || ! ip netns add "saic-probe-$$" 2>/dev/null; then
  echo "SKIP: needs root and ip netns"
  exit 77
fi
ip netns del "saic-probe-$$"
command -v nft >/dev/null || { echo "SKIP: nft (nftables) is not installed"; exit 77; }
work=$(mktemp -d -t saic-netns.XXXXXX)
tag=s$$
names=(environment channel agent1 agent2 coordinator)
sw=$tag-sw
net=10.77.$(($$ % 200 + 20))
pids=()
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  for n in "${names[@]}"; do ip netns del "$tag-$n" 2>/dev/null || true; done
  ip netns del "$sw" 2>/dev/null || true
  [[ $rc -eq 0 ]] || { echo "--- logs"; tail -n 5 "$work"/*.log 2>/dev/null || true; }
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() { echo "FAIL: $*"; exit 1; }

# 1. the switch: a bridge, loss on everything it forwards
ip netns add "$sw"
ip -n "$sw" link add br0 type bridge
ip -n "$sw" link set br0 up
ip -n "$sw" link set lo up
peers=""
for k in "${!names[@]}"; do
  n=${names[$k]} ns=$tag-${names[$k]} addr=$net.$((k + 1))
  ip netns add "$ns"
  ip link add "$tag-h$k" netns "$ns" type veth peer name "p$k" netns "$sw"
  ip -n "$ns" link set "$tag-h$k" name eth0
  ip -n "$ns" addr add "$addr/24" dev eth0
  ip -n "$ns" link set eth0 up
  ip -n "$ns" link set lo up
  ip -n "$sw" link set "p$k" master br0
  ip -n "$sw" link set "p$k" up
  peers+="<Peer address=\"$addr\"/>"
done
ip netns exec "$sw" nft -f - <<NFT
table bridge saic {
  chain forward {
    type filter hook forward priority 0; policy accept;
    numgen random mod 100 < $loss counter drop
  }
}
NFT
for k in 2 3; do  # the agents' links: a rate limit towards them
  tc -n "$sw" qdisc add dev "p$k" root tbf rate "$rate" burst 64kb latency 100ms
done

# 2. the DDS configuration of every host: its own interface, the five addresses as peers
cat >"$work/dds.xml" <<XML
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="eth0"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>3</MaxAutoParticipantIndex>
      <Peers>$peers</Peers>
    </Discovery>
    <Internal>
      <HeartbeatInterval min="2 ms" minsched="5 ms">20 ms</HeartbeatInterval>
      <NackDelay>1 ms</NackDelay>
    </Internal>
  </Domain>
</CycloneDDS>
XML
cat >"$work/small.pbtxt" <<'CFG'
format_version: 1
name: "small"
environment { grid: 4 goal: 6 }
training { episodes: 600 lanes: 4 }
centralized { alpha: 1.0 }
decentralized { alpha: 0.2 update: HYSTERETIC exploration: EPSILON_GREEDY }
CFG

# 3. one process per host
common=(--config "$work/small.pbtxt" --domain "$domain")
run_in() {  # run_in NAME CMD...
  local name=$1; shift
  ip netns exec "$tag-$name" env CYCLONEDDS_URI="file://$work/dds.xml" \
    timeout --kill-after=2 170 "$@" >"$work/$name.log" 2>&1 &
  pids+=($!)
}
t0=$(date +%s)
run_in environment "$build/environment/saic-environment" "${common[@]}" --timeout-s 60 --out "$work/out"
run_in channel "$build/channel/saic-channel" "${common[@]}" --timeout-s 60
run_in agent1 "$build/agents/saic-agent" --id 1 "${common[@]}" --out "$work/out" --timeout-s 60
run_in agent2 "$build/agents/saic-agent" --id 2 "${common[@]}" --out "$work/out" --timeout-s 60
run_in coordinator "$build/coordinator/saic-coordinator" "${common[@]}" --scheme pac --bits 1 \
  --seed 3 --out "$work/out" --timeout-s 60
coordinator=${pids[-1]}
rc=0
wait "$coordinator" || rc=$?
t1=$(date +%s)
((rc == 0)) || fail "the coordinator exited $rc"
dropped=$(ip netns exec "$sw" nft list table bridge saic | grep -oE 'packets [0-9]+' | head -1 | cut -d' ' -f2)
"$build/tools/lab/saic-lab" train --config "$work/small.pbtxt" --scheme pac --bits 1 --seed 3 \
  --out "$work/lab" >"$work/lab.log" 2>&1 || fail "saic-lab train"
for f in qtable_agent1.pb qtable_agent2.pb codebook_agent1.pb codebook_agent2.pb qtable_centralized.pb; do
  cmp "$work/lab/$f" "$work/out/$f" || fail "$f differs from saic-lab's"
done
echo "netns: 5 hosts on $net.0/24, ${loss}% loss ($dropped packets dropped by the switch), $rate to the agents: run $((t1 - t0)) s, Q-tables and codebooks identical to saic-lab's"
