#!/usr/bin/env bash
# (a) Two processes exchange N ObservationBatch samples of 64 lanes in partition agent1 on
# loopback; the reader checks count, order and every field.
# Usage: exchange_test.sh PEER_BINARY DOMAIN [SAMPLES]
source "$(dirname "$0")/lib.sh"
peer=$1 domain=$2 samples=${3:-500}

start reader 40 "$peer" --role reader --domain "$domain" --samples "$samples" --lanes 64 \
  --seconds 30
start writer 40 "$peer" --role writer --domain "$domain" --samples "$samples" --lanes 64
rc_writer=0 rc_reader=0
finish writer || rc_writer=$?
finish reader || rc_reader=$?
[[ $rc_writer == 0 ]] || fail "writer exited $rc_writer"
[[ $rc_reader == 0 ]] || fail "reader exited $rc_reader"
grep -q "received $samples of $samples samples (0 with wrong content, 0 out of order)" \
  "$workdir/reader.log" || fail "reader did not report all $samples samples intact"
echo "ok: $samples samples of 64 lanes exchanged on domain $domain"
