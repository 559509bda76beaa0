#!/usr/bin/env bash
# 10 % packet loss on loopback: the five processes (launch/run-local.sh) with tests/dds/lossy.xml,
# where Cyclone itself drops 100 per mille of every process's outgoing packets
# (Internal/Test/XmitLossiness) and repairs sooner (heartbeat 5 ms, NACK delay 1 ms). The same
# experiment runs first without loss (launch/dds/loopback.xml). Both runs must complete with
# Q-tables, codebooks and objective byte-identical to `saic-lab train`, so to each other. And the
# loss must have been real: every process's writers retransmitted (Cyclone's rexmit_bytes, which
# each process logs when the run ends) at least 10x more with loss than without and over 1000
# bytes (without loss a few hundred bytes go again around discovery).
#   loss_test.sh ROOT BUILD_DIR DOMAIN [EPISODES (1000)]
root=$1 build=$2 domain=$3 episodes=${4:-1000}
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"

cp "$root/tests/data/small.pbtxt" "$workdir/small.pbtxt"

"$build/tools/lab/saic-lab" train --config "$workdir/small.pbtxt" --scheme pac --bits 1 \
  --episodes "$episodes" --seed 3 --out "$workdir/lab" >"$workdir/lab.out" 2>&1 ||
  fail "saic-lab train: $(cat "$workdir/lab.out")"
lab=$(grep -o 'objective [0-9.]*' "$workdir/lab.out")

# retransmitted RUN PROCESS: the bytes the process's writers sent again, as it logged at the end
# (nothing if it did not log them).
retransmitted() {
  grep -oE 'DDS retransmitted [0-9]+ bytes' "$workdir/$1/$2.log" | tail -1 | grep -oE '[0-9]+' || true
}

declare -A secs
for run in clean lossy; do
  dds_config=$root/launch/dds/loopback.xml
  [[ $run == lossy ]] && dds_config=$here/lossy.xml
  t0=$(date +%s)
  start run 100 bash "$root/launch/run-local.sh" --build "$build" --config "$workdir/small.pbtxt" \
    --scheme pac --bits 1 --seed 3 --episodes "$episodes" --domain "$domain" --out "$workdir/$run" \
    --timeout-s 20 --dds-config "$dds_config"
  finish run || fail "the $run run failed: $(tail -n 3 "$workdir/$run"/*.log)"
  secs[$run]=$(($(date +%s) - t0))
  files=0
  for path in "$workdir/lab"/*.pb; do  # every Q-table and codebook saic-lab wrote
    f=$(basename "$path")
    [[ $f == result.pb ]] && continue
    cmp "$path" "$workdir/$run/$f" || fail "$run: $f differs from saic-lab's (or is missing)"
    files=$((files + 1))
  done
  ((files == 5)) || fail "compared $files files, expected 5 (two codebooks, three Q-tables)"
  dds=$(grep -o 'objective [0-9.]*' "$workdir/$run/coordinator.log" | tail -1)
  [[ -n $lab && $lab == "$dds" ]] || fail "$run: objective '$dds' over DDS vs '$lab' in-process"
done

# The loss was real: each process's writers had to send again what its readers NACKed.
report=""
for p in environment channel agent1 agent2 coordinator; do
  clean=$(retransmitted clean "$p") lossy=$(retransmitted lossy "$p")
  [[ -n $clean && -n $lossy ]] || fail "$p logged no retransmission count: $(tail -n 2 "$workdir"/*/"$p.log")"
  ((lossy > 1000 && lossy >= 10 * clean)) ||
    fail "$p retransmitted $lossy bytes with 10 % loss, $clean without: the loss did not take effect"
  report+=" $p $lossy ($clean);"
done
echo "$episodes episodes: without loss ${secs[clean]} s, with 10 % loss ${secs[lossy]} s; both runs' $files Q-table and codebook files and $lab identical to saic-lab's"
echo "retransmitted bytes with loss (without):$report"
