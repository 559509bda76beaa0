#!/usr/bin/env bash
# The topic types state their extensibility explicitly: idlc, run without options, prints no
# warning (its implicit-extensibility warning is on by default; WARNINGS no-implicit-extensibility
# in idlc_generate would switch it off); and it yields a topic descriptor for every topic type.
# Usage: idl_test.sh IDLC IDL_FILE
set -euo pipefail
idlc=$1 idl=$2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
messages=$(cd "$out" && "$idlc" "$idl" 2>&1)
[[ -z $messages ]] || { echo "FAIL: idlc says: $messages"; exit 1; }
# The topic types are the IDL's structs that are not @nested (topics_test.cc covers every type).
structs() { sed 's://.*::' "$idl" | tr '\n' ' ' | grep -oE '(@[a-z]+ +)*struct +[A-Za-z_]+'; }
mapfile -t types < <(structs | grep -v '@nested' | awk '{print $NF}')
((${#types[@]} >= 12)) || { echo "FAIL: ${#types[@]} topic types read from $idl"; exit 1; }
for t in "${types[@]}"; do
  grep -q "extern const dds_topic_descriptor_t saic_msg_${t}_desc;" "$out/saic_topics.h" ||
    { echo "FAIL: no topic type $t"; exit 1; }
done
echo "ok: idlc compiles $(basename "$idl") without warnings; ${#types[@]} topic types"
