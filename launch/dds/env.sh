# Source this file: it points Cyclone DDS tools (ddsperf, your own programs) at the project's
# loopback configuration, so they obey the network rule (no multicast, unicast peer 127.0.0.1).
#   source launch/dds/env.sh; ddsperf -i 150 pong & ddsperf -i 150 -D 10 ping; kill $!
# The saic processes do not need it: they embed the same file (dds/README.md).
_saic_dds_dir=$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)
export CYCLONEDDS_URI="file://${_saic_dds_dir}/loopback.xml"
unset _saic_dds_dir
