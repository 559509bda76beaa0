#!/usr/bin/env bash
# Installs every Debian (bookworm) package saic needs. Idempotent: when all are present it only
# checks and returns in well under a second. Needs root (or sudo) only when something is missing.
set -euo pipefail

packages=(
  # toolchain and build
  g++ cmake ninja-build pkg-config
  # libraries (README, "Dependencies")
  libeigen3-dev libprotobuf-dev protobuf-compiler libspdlog-dev libfmt-dev libcli11-dev
  cyclonedds-dev cyclonedds-tools
  # DDS Security: the CAs, identities and signed governance/permissions (security/make-identities.sh;
  # the security plugins themselves come with libddsc0debian, pulled in by cyclonedds-dev)
  openssl
  # tests, benchmarks, figures, traffic captures (tshark decodes RTPS)
  libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox tshark clang libclang-rt-14-dev
  # the formatting check (tools/format.sh --check): the clang-format of the project's clang
  clang-format
  # the multi-host test: network namespaces, loss (nftables) and rate limits (tc)
  iproute2 nftables
  # the durable-files test (tests/dds/durable_test.sh): the fsyncs and renames, traced
  strace
  # saic-web (web/): its HTTP library and the page's charts; the browser test (tests/web/)
  libcpp-httplib-dev libjs-chart.js python3 chromium chromium-driver python3-selenium
  # the interop test (tests/interop/): another vendor's participant, built from idl/ with
  # eProsima Fast DDS 2.9 and its IDL compiler (fastddsgen, a Java program: it pulls in a Java
  # runtime where none is installed), and tcpdump, whose capture shows that it multicasts nothing
  libfastrtps-dev fastddsgen tcpdump
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
sudo=()
if [[ $(id -u) -ne 0 ]]; then sudo=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
