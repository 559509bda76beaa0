#!/usr/bin/env bash
# (b) Late joiner: a writer publishes Codebook versions 1..3 (and 1..2 of a second instance)
# with the LateJoiner recipe before any reader exists; a reader started afterwards receives
# exactly the latest of each; a reader in another agent's partition receives nothing; the
# writer then stops cleanly on SIGTERM (the WaitSet's shutdown guard).
# Usage: late_joiner_test.sh PEER_BINARY DOMAIN
source "$(dirname "$0")/lib.sh"
peer=$1 domain=$2

start writer 40 "$peer" --role codebook-writer --domain "$domain" --agent 1 --versions 3 \
  --ready "$workdir/ready" --seconds 35
for _ in $(seq 150); do [[ -e $workdir/ready ]] && break; sleep 0.1; done
[[ -e $workdir/ready ]] || { finish writer || true; fail "writer did not publish within 15 s"; }

start latest 25 "$peer" --role codebook-reader --domain "$domain" --agent 1 --expect latest
start other 25 "$peer" --role codebook-reader --domain "$domain" --agent 2 --expect none
rc_latest=0 rc_other=0 rc_writer=0
finish latest || rc_latest=$?
finish other || rc_other=$?
kill -TERM "${pid[writer]}"
finish writer || rc_writer=$?
[[ $rc_latest == 0 ]] || fail "late joiner did not get exactly the latest versions ($rc_latest)"
[[ $rc_other == 0 ]] || fail "a reader in partition agent2 saw agent1's codebooks (exit $rc_other)"
[[ $rc_writer == 0 ]] || fail "writer did not stop cleanly on SIGTERM (exit $rc_writer)"
grep -q "stopped by signal" "$workdir/writer.log" || fail "writer did not report the signal"
echo "ok: late joiner got versions 3 and 2; partition agent2 got nothing; clean SIGTERM stop"
