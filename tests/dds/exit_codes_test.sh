#!/usr/bin/env bash
# The exit codes every saic DDS process shares (saic/dds/process_main.h): each of the five
# binaries exits 0 on --help, 2 on a bad option, a bad option value (CLI11's own codes, such as
# 105, become 2) and, where it reads one, a config file that does not parse; 3 when it waits for
# peers that are not there, with --timeout-s 1, within a few seconds; 130 on SIGTERM during that
# wait. Nobody else is on DOMAIN. Usage: exit_codes_test.sh ROOT BUILD_DIR DOMAIN
root=$1 build=$2 domain=$3
source "$(dirname "$0")/lib.sh"

cp "$root/tests/data/small.pbtxt" "$workdir/small.pbtxt"
printf 'environment { grid: 4 goal: 6 }\ntraining { episodes: -1 ' >"$workdir/bad.pbtxt"
env=$build/environment/saic-environment channel=$build/channel/saic-channel
agent=$build/agents/saic-agent coordinator=$build/coordinator/saic-coordinator
ctl=$build/tools/ctl/saic-ctl
# The four processes of a run as "name|command line without --config".
procs=("environment|$env --domain $domain"
       "channel|$channel --domain $domain"
       "agent|$agent --id 1 --out $workdir/out --domain $domain"
       "coordinator|$coordinator --out $workdir/out --domain $domain")
checks=0

# expect CODE WHAT CMD...: runs CMD (at most 20 s) and checks its exit code.
expect() {
  local code=$1 what=$2 rc=0
  shift 2
  timeout --kill-after=2 20 "$@" >"$workdir/out.log" 2>&1 || rc=$?
  ((rc == code)) || fail "$what: exit $rc, expected $code: $(tail -n 3 "$workdir/out.log")"
  checks=$((checks + 1))
}

for p in "${procs[@]}"; do
  name=${p%%|*}
  read -ra cmd <<<"${p#*|}"
  expect 0 "$name --help" "${cmd[@]}" --help
  expect 2 "$name with an unknown option" "${cmd[@]}" --config "$workdir/small.pbtxt" --no-such-option
  expect 2 "$name with --timeout-s 0" "${cmd[@]}" --config "$workdir/small.pbtxt" --timeout-s 0
  expect 2 "$name without --config" "${cmd[@]}"
  expect 2 "$name with a missing config file" "${cmd[@]}" --config "$workdir/none.pbtxt"
  expect 2 "$name with a config that does not parse" "${cmd[@]}" --config "$workdir/bad.pbtxt"
  t0=$SECONDS
  expect 3 "$name waiting for absent peers" "${cmd[@]}" --config "$workdir/small.pbtxt" --timeout-s 1
  ((SECONDS - t0 <= 5)) || fail "$name took $((SECONDS - t0)) s to give up with --timeout-s 1"
  # (the first wait of every process is the start handshake, which names the processes missing)
  grep -q 'start handshake: no status within 1000 ms from ' "$workdir/out.log" || fail "$name did not say what it waited for: $(cat "$workdir/out.log")"
  # SIGTERM while it waits for its peers: 130, at once.
  start "$name" 20 "${cmd[@]}" --config "$workdir/small.pbtxt" --timeout-s 30
  sleep 1
  kill -TERM "${pid[$name]}"
  rc=0
  wait "${pid[$name]}" || rc=$?
  ((rc == 130)) || fail "$name on SIGTERM: exit $rc, expected 130: $(tail -n 3 "$workdir/$name.log")"
  checks=$((checks + 1))
done
# Two participants claiming one process of the run end the start handshake: the environment
# beside two channels exits 3 at once, naming both; so does each channel, naming the other (a
# claimant that found its double stays a second, so that every process sees both).
start channel_a 20 "$channel" --domain "$domain" --config "$workdir/small.pbtxt" --timeout-s 5
start channel_b 20 "$channel" --domain "$domain" --config "$workdir/small.pbtxt" --timeout-s 5
start environment 20 "$env" --domain "$domain" --config "$workdir/small.pbtxt" --timeout-s 15
t0=$SECONDS
rc=0
wait "${pid[environment]}" || rc=$?
((rc == 3)) || fail "the environment beside two channels: exit $rc, expected 3: $(tail -n 3 "$workdir/environment.log")"
((SECONDS - t0 <= 4)) || fail "the environment took $((SECONDS - t0)) s to refuse two channels"
for p in channel_a channel_b; do
  rc=0
  wait "${pid[$p]}" || rc=$?
  ((rc == 3)) || fail "$p beside another channel: exit $rc, expected 3: $(tail -n 3 "$workdir/$p.log")"
  checks=$((checks + 1))
done
claim='two participants claim one process of the run: channel:'
named=$(cat "$workdir"/channel_?.log | grep -o "$claim this process and participant [0-9a-f]* (pid [0-9]*)" | grep -o '[0-9]*)$' | tr -d ')' | sort -u)
[[ $(wc -w <<<"$named") == 2 ]] || fail "the channels did not name each other: $(tail -n 2 "$workdir"/channel_?.log)"
both=$(grep "$claim" "$workdir/environment.log" | grep -o '(pid [0-9]*)' | sort -u | wc -l)
((both == 2)) || fail "the environment did not name two channels: $(tail -n 2 "$workdir/environment.log")"
for p in $named; do  # whom a channel named is one of the two the environment named
  grep "$claim" "$workdir/environment.log" | grep -q "(pid $p)" || fail "pid $p is not one the environment named"
done
checks=$((checks + 1))
expect 2 "saic-coordinator with an unknown scheme" "$coordinator" --out "$workdir/out" \
  --domain "$domain" --config "$workdir/small.pbtxt" --scheme nosuch
expect 2 "saic-coordinator with a rate set for a scheme without B" "$coordinator" --out "$workdir/out" \
  --domain "$domain" --config "$workdir/small.pbtxt" --scheme nocomm --rate-set 1 2

# saic-ctl: bad input, and a channel or a process that is not there.
expect 0 "saic-ctl --help" "$ctl" --help
expect 2 "saic-ctl with an unknown option" "$ctl" --no-such-option status
expect 2 "saic-ctl without a command" "$ctl" --domain "$domain"
expect 2 "saic-ctl with --domain 999" "$ctl" --domain 999 status
expect 2 "saic-ctl channel set --bits 31" "$ctl" --domain "$domain" channel set --bits 31
expect 2 "saic-ctl echo of an unknown topic" "$ctl" --domain "$domain" echo no_such_topic --seconds 1
t0=$SECONDS
expect 3 "saic-ctl channel set without a channel" "$ctl" --domain "$domain" --timeout-s 1 channel set --bits 1
((SECONDS - t0 <= 5)) || fail "saic-ctl channel set took $((SECONDS - t0)) s to give up"
expect 3 "saic-ctl channel show without a channel" "$ctl" --domain "$domain" --timeout-s 1 channel show --seconds 1
expect 3 "saic-ctl status without a process" "$ctl" --domain "$domain" status --seconds 1
start ctl 20 "$ctl" --domain "$domain" --timeout-s 30 channel set --bits 1
sleep 1
kill -TERM "${pid[ctl]}"
rc=0
wait "${pid[ctl]}" || rc=$?
((rc == 130)) || fail "saic-ctl on SIGTERM: exit $rc, expected 130"
checks=$((checks + 1))
echo "exit codes: $checks checks (0 --help, 2 bad input, 3 absent peers with --timeout-s 1 and two participants as one process, 130 SIGTERM)"
