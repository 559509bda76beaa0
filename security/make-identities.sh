#!/usr/bin/env bash
# Makes a throwaway DDS Security setup for one machine's saic run, with openssl, in OUTDIR:
#   identity_ca.pem / permissions_ca.pem      the two CAs' certificates (their keys: *_ca_key.pem)
#   NAME_key.pem, NAME_cert.pem               one identity per participant (ECDSA P-256, signed
#                                             by the identity CA): environment channel agent1
#                                             .. agentK coordinator ctl web, and intruder (for the
#                                             tests: a genuine certificate with no useful
#                                             permissions)
#   governance.p7s, permissions.p7s           security/*.xml.in filled in and S/MIME-signed by
#                                             the permissions CA (the .xml beside them)
#   NAME.xml                                  the Cyclone configuration of NAME: the project's
#                                             launch/dds/loopback.xml (multicast off, unicast
#                                             peer) plus its <Security> element
# Usage: security/make-identities.sh OUTDIR [--agents K] [--days N]
#                                           [--data-protection ENCRYPT|SIGN|NONE]
#                                           [--metadata-protection ENCRYPT|SIGN|NONE]
# --agents K (2..4, default 2): a team of K agents; agent i may write and read its own
# partition agent<i> only, as with two.
# Run a process with CYCLONEDDS_URI=file://OUTDIR/NAME.xml (launch/run-local.sh --secure OUTDIR
# does it for the five; saic-ctl needs CYCLONEDDS_URI=file://OUTDIR/ctl.xml). The keys are
# unencrypted files readable by the user only: OUTDIR is for one run or test, not for keeping.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
usage() { sed -n '2,20p' "$0"; }
out="" days=30 data=ENCRYPT metadata=SIGN agents=2
while (($#)); do
  case $1 in
    --days) days=$2; shift 2 ;;
    --agents) agents=$2; shift 2 ;;
    --data-protection) data=$2; shift 2 ;;
    --metadata-protection) metadata=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "make-identities.sh: unknown option $1" >&2; exit 2 ;;
    *) [[ -z $out ]] || { echo "make-identities.sh: one OUTDIR only" >&2; exit 2; }; out=$1; shift ;;
  esac
done
[[ -n $out ]] || { usage >&2; exit 2; }
for k in "$data" "$metadata"; do
  [[ $k =~ ^(ENCRYPT|SIGN|NONE)$ ]] || { echo "make-identities.sh: protection kind $k?" >&2; exit 2; }
done
[[ $agents =~ ^[2-4]$ ]] || { echo "make-identities.sh: --agents must be 2..4, got $agents" >&2; exit 2; }
command -v openssl >/dev/null || { echo "make-identities.sh: openssl is missing (tools/setup.sh)" >&2; exit 2; }

mkdir -p "$out"
out=$(cd "$out" && pwd)
umask 077
subject="C=ZZ,O=saic"                       # Cyclone wants it without spaces
agent_names=() agent_partitions=""
for ((i = 1; i <= agents; i++)); do
  agent_names+=("agent$i") agent_partitions+="<partition>agent$i</partition>"
done
names=(environment channel "${agent_names[@]}" coordinator ctl web intruder)
ossl() { openssl "$@" 2>"$out/openssl.err" || { cat "$out/openssl.err" >&2; exit 1; }; }

# 1. the two CAs, self-signed
for ca in identity permissions; do
  ossl ecparam -name prime256v1 -genkey -noout -out "$out/${ca}_ca_key.pem"
  ossl req -new -x509 -sha256 -days "$days" -key "$out/${ca}_ca_key.pem" \
    -subj "/C=ZZ/O=saic/CN=saic ${ca} CA" -out "$out/${ca}_ca.pem"
done
# 2. one identity per participant, signed by the identity CA
for n in "${names[@]}"; do
  ossl ecparam -name prime256v1 -genkey -noout -out "$out/${n}_key.pem"
  ossl req -new -sha256 -key "$out/${n}_key.pem" -subj "/C=ZZ/O=saic/CN=$n" -out "$out/$n.csr"
  ossl x509 -req -sha256 -days "$days" -in "$out/$n.csr" -CA "$out/identity_ca.pem" \
    -CAkey "$out/identity_ca_key.pem" -CAcreateserial -out "$out/${n}_cert.pem"
  rm -f "$out/$n.csr"
done
# 3. governance and permissions from the templates, signed by the permissions CA (a day of
#    slack before now, for clocks that differ a little)
not_before=$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
sed -e "s/@DATA_PROTECTION@/$data/g" -e "s/@METADATA_PROTECTION@/$metadata/g" \
  "$root/security/governance.xml.in" >"$out/governance.xml"
# (the agent grant once per agent, every agent partition where the template lists them)
awk -v k="$agents" '
  /@AGENT_GRANT_BEGIN@/ { grant = 1; block = ""; next }
  /@AGENT_GRANT_END@/ {
    for (i = 1; i <= k; i++) { b = block; gsub(/@ID@/, i, b); printf "%s", b }
    grant = 0; next
  }
  grant { block = block $0 "\n"; next }
  { gsub(/@ID@/, "1..K"); print }' "$root/security/permissions.xml.in" |
  sed -e "s/@SUBJECT@/$subject/g" -e "s/@NOT_BEFORE@/$not_before/g" -e "s/@NOT_AFTER@/$not_after/g" \
    -e "s|@AGENT_PARTITIONS@|$agent_partitions|g" >"$out/permissions.xml"
for doc in governance permissions; do
  ossl smime -sign -text -in "$out/$doc.xml" -out "$out/$doc.p7s" \
    -signer "$out/permissions_ca.pem" -inkey "$out/permissions_ca_key.pem"
done
# 4. one Cyclone configuration per participant: the loopback settings plus its Security element
for n in "${names[@]}"; do
  sed -e "s|@DIR@|$out|g" -e "s|@NAME@|$n|g" "$root/security/participant.xml.in" >"$out/$n.security"
  awk -v block="$out/$n.security" '
    /<\/Domain>/ { while ((getline line < block) > 0) print line; done = 1 }
    { print }
    END { if (!done) exit 1 }' "$root/launch/dds/loopback.xml" >"$out/$n.xml" ||
    { echo "make-identities.sh: no </Domain> in launch/dds/loopback.xml" >&2; exit 1; }
  rm -f "$out/$n.security"
done
rm -f "$out/openssl.err" "$out"/*.srl
echo "make-identities.sh: $out: CAs, ${#names[*]} identities (${names[*]}), governance" \
     "(data $data, metadata $metadata), permissions, one NAME.xml each"
