#!/usr/bin/env bash
# DDS Security end to end (security/README.md): the five real processes over DDS on loopback,
# each with its own identity (security/make-identities.sh, launch/run-local.sh --secure).
# Usage: security_test.sh ROOT BUILD_DIR DOMAIN CASE
#   equivalence: secure runs of pac and saic end with Q-tables and codebooks byte-identical to
#                saic-lab train's and to a plain run's; saic-ctl works with the ctl identity and
#                sees nothing without one;
#   intruder:    during a secure run, (1) a participant without identity, (2) one with the
#                intruder's genuine certificate and no useful permissions, (3) one with that
#                certificate and permissions it signed itself (another permissions CA) write bad
#                samples and listen on the agents' topics: none of them reads a sample or is
#                matched, no process drops anything, the result is saic-lab's; positive control:
#                a listener with the ctl identity reads the same topics;
#   agents:      each agent's identity may create exactly its own endpoints: reading the other
#                agent's codes, observations or deliveries, writing deliveries, codebooks or the
#                other agent's codes or actions is refused (the channel is the only path), with
#                a third agent's identity too (make-identities.sh --agents 3).
# Exit 77 (skipped) only when Cyclone's security plugins or openssl are missing.
root=$1 build=$2 domain=$3 case_name=$4
source "$root/tests/dds/lib.sh"

# Debian keeps them in libddsc's private folder (/usr/lib/<arch>/libddsc0debian).
auth=$(find /usr/lib /usr/local/lib -name libdds_security_auth.so 2>/dev/null | head -1)
plugins=$(dirname "${auth:-/nonexistent/x}")
if [[ -z $auth || ! -e $plugins/libdds_security_ac.so || ! -e $plugins/libdds_security_crypto.so ]]; then
  echo "SKIP: Cyclone's DDS Security plugins (libdds_security_{auth,ac,crypto}.so) are not installed"
  exit 77
fi
command -v openssl >/dev/null || { echo "SKIP: openssl is not installed"; exit 77; }

peer="$build/tests/dds/saic_dds_peer"
ctl="$build/tools/ctl/saic-ctl"
ids=$workdir/ids
bash "$root/security/make-identities.sh" "$ids" --agents 3 >"$workdir/ids.log" || fail "make-identities.sh: $(cat "$workdir/ids.log")"
as() { local who=$1; shift; CYCLONEDDS_URI="file://$ids/$who.xml" "$@"; }  # as NAME CMD...
uri() { echo "CYCLONEDDS_URI=file://$ids/$1.xml"; }  # for start: start X S env "$(uri NAME)" CMD


cp "$root/tests/data/small.pbtxt" "$workdir/small.pbtxt"

case "$case_name" in
equivalence)
  for scheme in pac saic; do
    start secure 120 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
      --scheme $scheme --bits 1 --seed 3 --domain "$domain" --out "$workdir/secure_$scheme" \
      --timeout-s 30 --secure "$ids"
    finish secure || fail "the secure $scheme run failed: $(tail -n 3 "$workdir"/secure_$scheme/*.log)"
    "$build/tools/lab/saic-lab" train --config "$workdir/small.pbtxt" --scheme $scheme --bits 1 \
      --seed 3 --out "$workdir/lab_$scheme" >"$workdir/lab_$scheme.out" 2>&1 || fail "saic-lab train"
    same_files "$workdir/lab_$scheme" "$workdir/secure_$scheme" "secure $scheme"
    n=$compared
    lab=$(grep -o 'objective [0-9.]*' "$workdir/lab_$scheme.out")
    sec=$(grep -o 'objective [0-9.]*' "$workdir/secure_$scheme/coordinator.log" | tail -1)
    [[ -n $lab && $lab == "$sec" ]] || fail "$scheme: objective '$sec' secure vs '$lab' in-process"
    echo "$scheme: $n Q-table and codebook files identical to saic-lab's, $sec"
  done
  # The plain run of the same experiment: the same files as the secure one.
  start plain 120 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --scheme pac --bits 1 --seed 3 --domain "$domain" --out "$workdir/plain_pac" --timeout-s 30
  finish plain || fail "the plain run failed: $(tail -n 3 "$workdir"/plain_pac/*.log)"
  same_files "$workdir/plain_pac" "$workdir/secure_pac" "secure pac against plain"
  n=$compared
  echo "pac: $n files identical between the plain and the secure run"
  # saic-ctl: with the ctl identity it sees the secure processes; without one it sees nobody
  # (authentication) although they are there.
  start run 120 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --scheme pac --bits 1 --seed 3 --episodes 500000 --domain "$domain" --out "$workdir/long" \
    --timeout-s 30 --secure "$ids"
  await_log "$workdir/long/agent2.log" 'phase 0 is centralized' 120 "${pid[run]}" || fail "the run did not start: $(tail -n 3 "$workdir"/long/*.log)"
  as ctl "$ctl" --domain "$domain" status >"$workdir/status.txt" 2>&1 || fail "secure status: $(cat "$workdir/status.txt")"
  for p in environment channel agent1 agent2 coordinator; do
    grep -qE "^$p +.* (ready|running) " "$workdir/status.txt" || fail "status lacks $p: $(cat "$workdir/status.txt")"
  done
  rc=0
  "$ctl" --domain "$domain" status >"$workdir/plain_status.txt" 2>&1 || rc=$?
  ((rc != 0)) && grep -q 'no saic process' "$workdir/plain_status.txt" ||
    fail "saic-ctl without identity saw the secure run: $(cat "$workdir/plain_status.txt")"
  rc=0
  as intruder "$ctl" --domain "$domain" status >"$workdir/intruder_status.txt" 2>&1 || rc=$?
  ((rc != 0)) || fail "saic-ctl with the intruder's identity read the status: $(cat "$workdir/intruder_status.txt")"
  echo "saic-ctl: the ctl identity sees $(grep -cE '(ready|running)' "$workdir/status.txt") processes; none without identity; the intruder's is refused"
  ;;
intruder)
  # A rogue permissions CA and, signed by it, permissions that grant the intruder everything:
  # its own configuration accepts them, the genuine processes (which trust only the real
  # permissions CA) must not.
  forged=$workdir/forged
  mkdir -p "$forged"
  openssl ecparam -name prime256v1 -genkey -noout -out "$forged/ca_key.pem" 2>/dev/null
  openssl req -new -x509 -sha256 -days 2 -key "$forged/ca_key.pem" -subj "/C=ZZ/O=rogue/CN=rogue CA" \
    -out "$forged/ca.pem" 2>/dev/null
  cat >"$forged/permissions.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds><permissions><grant name="everything">
  <subject_name>C=ZZ,O=saic,CN=intruder</subject_name>
  <validity><not_before>$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)</not_before>
            <not_after>$(date -u -d '+1 day' +%Y-%m-%dT%H:%M:%S)</not_after></validity>
  <allow_rule><domains><id_range><min>0</min><max>230</max></id_range></domains>
    <publish><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></publish>
    <subscribe><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></subscribe>
  </allow_rule><default>DENY</default>
</grant></permissions></dds>
XML
  openssl smime -sign -text -in "$forged/permissions.xml" -out "$forged/permissions.p7s" \
    -signer "$forged/ca.pem" -inkey "$forged/ca_key.pem" 2>/dev/null
  openssl smime -sign -text -in "$ids/governance.xml" -out "$forged/governance.p7s" \
    -signer "$forged/ca.pem" -inkey "$forged/ca_key.pem" 2>/dev/null
  sed -e "s|file:$ids/permissions_ca.pem|file:$forged/ca.pem|" \
      -e "s|file:$ids/permissions.p7s|file:$forged/permissions.p7s|" \
      -e "s|file:$ids/governance.p7s|file:$forged/governance.p7s|" "$ids/intruder.xml" >"$ids/forged.xml"
  grep -q "$forged/permissions.p7s" "$ids/forged.xml" || fail "the forged configuration was not made"
  # The forged identity works on its own: it may create a writer of saic_code (local check).
  as forged "$peer" --role access --domain "$domain" --topic saic_code --agent 1 --access write \
    >"$workdir/forged_access.txt" || fail "the forged permissions do not even work locally: $(cat "$workdir/forged_access.txt")"

  # Run A: the intruders write all along. (Listeners come in run B: a plain listener would
  # legitimately hear the plain intruder, and the forged one the forged intruder.)
  start run 300 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --scheme pac --bits 1 --seed 3 --episodes 6000 --domain "$domain" --out "$workdir/dds" \
    --timeout-s 30 --secure "$ids"
  start intruder_plain 150 "$peer" --role intruder --domain "$domain" --seconds 100
  start intruder_cert 150 env "$(uri intruder)" "$peer" --role intruder --domain "$domain" --seconds 100
  start intruder_forged 150 env "$(uri forged)" "$peer" --role intruder --domain "$domain" --seconds 100
  # As long as the run may take: under ASan, beside other tests, phase 0 took over 60 s.
  await_log "$workdir/dds/agent2.log" 'phase 1 (' 300 "${pid[run]}" ||
    fail "the run did not reach phase 1: $(tail -n 3 "$workdir"/dds/*.log)"
  as ctl "$ctl" --domain "$domain" status >"$workdir/status.txt" 2>&1 || fail "status: $(cat "$workdir/status.txt")"
  finish run >/dev/null || fail "the secure run with intruders failed: $(tail -n 3 "$workdir"/dds/*.log)"
  for who in plain cert forged; do kill -TERM "${pid[intruder_$who]}" 2>/dev/null || true; done
  for who in plain cert forged; do finish intruder_$who >/dev/null || true; done
  for who in plain cert forged; do
    log=$workdir/intruder_$who.log
    grep -q 'at most 0 readers matched' "$log" || fail "intruder $who was matched: $(tail -n 3 "$log")"
  done
  grep -qE 'wrote [1-9][0-9]* bad samples, refused writers 0 of 8' "$workdir/intruder_plain.log" ||
    fail "the plain intruder did not write: $(tail -n 3 "$workdir/intruder_plain.log")"
  grep -q 'refused writers 8 of 8' "$workdir/intruder_cert.log" ||
    fail "the intruder's identity could create writers: $(tail -n 3 "$workdir/intruder_cert.log")"
  grep -qE 'wrote [1-9][0-9]* bad samples, refused writers 0 of 8' "$workdir/intruder_forged.log" ||
    fail "the forged intruder did not write: $(tail -n 3 "$workdir/intruder_forged.log")"
  # Nothing came through: no process dropped a sample, and the result is saic-lab's.
  grep -qE '^agent1 ' "$workdir/status.txt" || fail "no status: $(cat "$workdir/status.txt")"
  ! grep -q 'dropped' "$workdir/status.txt" || fail "drops in status: $(cat "$workdir/status.txt")"
  for p in environment channel agent1 agent2; do
    ! grep -q 'dropped' "$workdir/dds/$p.log" || fail "$p dropped samples: $(grep dropped "$workdir/dds/$p.log" | head -3)"
  done
  "$build/tools/lab/saic-lab" train --config "$workdir/small.pbtxt" --scheme pac --bits 1 \
    --episodes 6000 --seed 3 --out "$workdir/lab" >"$workdir/lab.out" 2>&1 || fail "saic-lab train"
  same_files "$workdir/lab" "$workdir/dds" "secure run"
  n=$compared
  echo "run A: intruders wrote $(grep -oE 'wrote [0-9]+' "$workdir/intruder_plain.log" | grep -oE '[0-9]+') (plain)," \
       "$(grep -oE 'wrote [0-9]+' "$workdir/intruder_forged.log" | grep -oE '[0-9]+') (forged), 0 (intruder's identity: refused) bad samples;" \
       "none matched a reader, nothing dropped, $n files equal saic-lab's"

  # Run B: listeners on the agents' traffic during phase 1 (the agents talk through the
  # channel), 3 s each, side by side.
  start run 300 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --scheme pac --bits 1 --seed 3 --episodes 6000 --domain "$domain" --out "$workdir/dds_b" \
    --timeout-s 30 --secure "$ids"
  topics=saic_code,saic_delivered,saic_observation,saic_action
  await_log "$workdir/dds_b/agent2.log" 'phase 1 (' 300 "${pid[run]}" ||
    fail "run B did not reach phase 1: $(tail -n 3 "$workdir"/dds_b/*.log)"
  start listen_plain 30 "$peer" --role listen --domain "$domain" --agent 0 --topics $topics --seconds 3
  start listen_cert 30 env "$(uri intruder)" "$peer" --role listen --domain "$domain" --agent 0 --topics $topics --seconds 3
  start listen_forged 30 env "$(uri forged)" "$peer" --role listen --domain "$domain" --agent 0 --topics $topics --seconds 3
  start listen_ctl 30 env "$(uri ctl)" "$peer" --role listen --domain "$domain" --agent 0 --topics $topics --seconds 3
  for who in plain cert forged ctl; do
    finish listen_$who >/dev/null || fail "listener $who failed: $(cat "$workdir/listen_$who.log")"
  done
  finish run >/dev/null || fail "run B failed: $(tail -n 3 "$workdir"/dds_b/*.log)"
  same_files "$workdir/lab" "$workdir/dds_b" "secure run (b)"
  total() { grep -oE "total samples [0-9]+" "$workdir/listen_$1.log" | grep -oE '[0-9]+$'; }
  matched() { grep -oE "writers matched [0-9]+" "$workdir/listen_$1.log" | grep -oE '[0-9]+$'; }
  # positive control: the ctl identity reads the agents' traffic
  (($(total ctl) > 0 && $(matched ctl) > 0)) || fail "the ctl listener read nothing: $(cat "$workdir/listen_ctl.log")"
  for who in plain cert forged; do
    [[ $(total $who) == 0 && $(matched $who) == 0 ]] ||
      fail "listener $who read $(total $who) samples from $(matched $who) writers: $(cat "$workdir/listen_$who.log")"
  done
  grep -q 'readers refused 4 of 4' "$workdir/listen_cert.log" ||
    fail "the intruder's identity could create readers: $(cat "$workdir/listen_cert.log")"
  echo "run B: the ctl listener read $(total ctl) samples from $(matched ctl) writers; the plain," \
       "intruder's and forged listeners 0 samples from 0 writers; the result is saic-lab's again"
  ;;
agents)
  # check WHO ACCESS TOPIC AGENT EXPECT: EXPECT allowed or refused (agent 0: default partition).
  checks=0
  check() {
    local rc=0
    as "$1" "$peer" --role access --domain "$domain" --access "$2" --topic "$3" --agent "$4" \
      >"$workdir/access.txt" 2>&1 || rc=$?
    case "$5:$rc" in
      allowed:0 | refused:3) ;;
      *) fail "$1 $2 $3 (agent $4): expected $5, got exit $rc: $(cat "$workdir/access.txt")" ;;
    esac
    checks=$((checks + 1))
  }
  for i in 1 2; do
    j=$((3 - i))
    a=agent$i
    # what agent i needs (positive controls: the refusals are not a broken setup)
    check $a write saic_code $i allowed
    check $a write saic_action $i allowed
    check $a write saic_qtable $i allowed
    check $a read saic_observation $i allowed
    check $a read saic_delivered $i allowed
    check $a read saic_codebook $i allowed
    check $a read saic_phase_control 0 allowed
    check $a write saic_process_status 0 allowed
    check $a read saic_process_status 0 allowed  # the start handshake (saic/dds/pin.h)
    # around the channel: the other agent's codes, or deliveries of its own making
    check $a read saic_code $j refused
    check $a read saic_code $i refused
    check $a write saic_delivered $i refused
    check $a write saic_delivered $j refused
    check $a write saic_code $j refused
    check $a read saic_delivered $j refused
    check $a read saic_observation $j refused
    check $a write saic_action $j refused
    # the coordinator's and ctl's topics
    check $a write saic_codebook $i refused
    check $a write saic_phase_control 0 refused
    check $a write saic_channel_settings 0 refused
  done
  # a third agent (make-identities.sh --agents 3): its own partition, and no other's
  check agent3 write saic_code 3 allowed
  check agent3 read saic_delivered 3 allowed
  check agent3 read saic_observation 1 refused
  check agent3 read saic_delivered 2 refused
  check agent1 read saic_delivered 3 refused
  check agent2 write saic_code 3 refused
  check channel write saic_delivered 3 allowed
  check coordinator write saic_action 3 allowed
  # only the channel writes deliveries, only the coordinator codebooks and phase control, only
  # ctl the channel settings
  check channel write saic_delivered 1 allowed
  check coordinator write saic_delivered 1 refused
  check environment write saic_delivered 2 refused
  check ctl write saic_delivered 2 refused
  check coordinator write saic_codebook 2 allowed
  check channel write saic_codebook 2 refused
  check coordinator write saic_phase_control 0 allowed
  check environment write saic_phase_control 0 refused
  check ctl write saic_channel_settings 0 allowed
  check coordinator write saic_channel_settings 0 refused
  check coordinator read saic_observation 2 allowed
  check coordinator write saic_action 1 allowed
  check coordinator write saic_process_status 0 allowed
  check intruder read saic_process_status 0 refused
  # saic-web: reads what it shows, writes the channel settings and nothing else
  check web write saic_channel_settings 0 allowed
  for t in saic_process_status saic_progress saic_result saic_channel_stats; do
    check web read $t 0 allowed
  done
  check web read saic_codebook 1 allowed
  check web read saic_codebook 2 allowed
  check web write saic_phase_control 0 refused
  check web write saic_process_status 0 refused
  check web write saic_codebook 1 refused
  check web read saic_observation 1 refused
  check web read saic_delivered 2 refused
  check web read saic_qtable 1 refused
  # the agents' identities also cannot see each other's codes at run time: a reader of agent 2's
  # codes made with agent 1's identity is refused before it exists (above), so there is nothing
  # to match.
  echo "agents: $checks endpoint checks as expected (each agent only its own partition; deliveries only by the channel)"
  ;;
*)
  fail "unknown case $case_name"
  ;;
esac
