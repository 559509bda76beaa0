#!/usr/bin/env bash
# The topic types state their extensibility explicitly: idlc, run without options, prints no
# warning (its implicit-extensibility warning is on by default; WARNINGS no-implicit-extensibility
# in idlc_generate would switch it off).
# Usage: idl_test.sh IDLC IDL_FILE
set -euo pipefail
idlc=$1 idl=$2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
messages=$(cd "$out" && "$idlc" "$idl" 2>&1)
[[ -z $messages ]] || { echo "FAIL: idlc says: $messages"; exit 1; }
for t in ObservationBatch CodeBatch DeliveredBatch ActionBatch StepResultBatch PhaseControl \
         Codebook ChannelSettings ChannelStats ProcessStatus; do
  grep -q "extern const dds_topic_descriptor_t saic_msg_${t}_desc;" "$out/saic_topics.h" ||
    { echo "FAIL: no topic type $t"; exit 1; }
done
echo "ok: idlc compiles $(basename "$idl") without warnings; 10 topic types"
