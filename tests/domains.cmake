# The DDS domain ids of the tests, in one table. Each test that joins a domain has its own, so
# that ctest -j never lets two of them hear each other (ports 7400 + 250 * domain, domains
# 0..230). The scripts get their id as an argument and the gtests as a compile definition
# (SAIC_DOMAIN_<NAME>), never as a literal of their own; saic_test_domain() refuses at configure
# time an id that is taken already, so a new test cannot silently share one.
#
# saic_test_domain(NAME ID): SAIC_DOMAIN_<NAME> = ID, from here on in every tests/ directory.
macro(saic_test_domain name id)
  get_property(_saic_ids GLOBAL PROPERTY SAIC_TEST_DOMAIN_IDS)
  get_property(_saic_names GLOBAL PROPERTY SAIC_TEST_DOMAIN_NAMES)
  list(FIND _saic_ids ${id} _saic_at)
  if(NOT _saic_at EQUAL -1)
    list(GET _saic_names ${_saic_at} _saic_other)
    message(FATAL_ERROR "tests/domains.cmake: domain ${id} of ${name} is ${_saic_other}'s already")
  endif()
  if(DEFINED SAIC_DOMAIN_${name})
    message(FATAL_ERROR "tests/domains.cmake: ${name} has a domain already")
  endif()
  if(id LESS 0 OR id GREATER 230)
    message(FATAL_ERROR "tests/domains.cmake: domain ${id} of ${name} is outside 0..230")
  endif()
  set_property(GLOBAL APPEND PROPERTY SAIC_TEST_DOMAIN_IDS ${id})
  set_property(GLOBAL APPEND PROPERTY SAIC_TEST_DOMAIN_NAMES ${name})
  set(SAIC_DOMAIN_${name} ${id})
endmacro()

# Not a test's: the default of launch/run-local.sh, launch/pipeline.sh and docker/compose.yaml
# (runs by hand), and of bench/soak.sh.
saic_test_domain(LAUNCH_DEFAULT 7)
saic_test_domain(SOAK_DEFAULT 157)

# tests/dds: the DDS layer with saic_dds_peer
saic_test_domain(EXCHANGE 111)
saic_test_domain(LATE_JOINER 112)
saic_test_domain(MULTICAST_OFF 113)
# tests/dds/dds_layer_test.cc, one per test that creates a participant
saic_test_domain(LAYER_PIN 114)
saic_test_domain(FLOOD 115)
saic_test_domain(LAYER_MATCH 118)
saic_test_domain(LAYER_WAITSET 119)
saic_test_domain(LAYER_SIZING 120)
saic_test_domain(LAYER_ERRORS 121)
saic_test_domain(LAYER_TOPIC_NAME 122)
saic_test_domain(LAYER_QOS 123)
saic_test_domain(LAYER_BOUND 124)
saic_test_domain(LAYER_CONFIG_MISMATCH 125)
saic_test_domain(LAYER_PARTITIONS 126)
saic_test_domain(LAYER_ROUND_TRIP 127)
saic_test_domain(LAYER_SIGNAL 128)
saic_test_domain(LAYER_BAD_CONFIG 129)
# tests/dds/system_test.sh, one per case (the ctl case also checks an empty domain)
saic_test_domain(SYSTEM_INTRUDER 130)
saic_test_domain(SYSTEM_EQUIVALENCE 131)
saic_test_domain(SYSTEM_KILLED 132)
saic_test_domain(SYSTEM_CTL 133)
saic_test_domain(SYSTEM_CTL_EMPTY 134)
saic_test_domain(SYSTEM_PCAP 135)
saic_test_domain(SYSTEM_RATE 136)
saic_test_domain(SYSTEM_SWITCH 137)
saic_test_domain(SYSTEM_LATE 138)
saic_test_domain(SYSTEM_PIPELINE 139)
saic_test_domain(SYSTEM_PROGRESS 143)
saic_test_domain(SYSTEM_AGENTS 144)
saic_test_domain(EXIT_CODES 140)
# tests/idl: every topic type, every enum through Cyclone
saic_test_domain(IDL_TOPICS 141)
saic_test_domain(IDL_ENUMS 142)
# tests/security
saic_test_domain(SECURITY_EQUIVALENCE 150)
saic_test_domain(SECURITY_INTRUDER 151)
saic_test_domain(SECURITY_AGENTS 152)
# tests/dds: loss, the short soak, chaos
saic_test_domain(LOSS 155)
saic_test_domain(SOAK_SHORT 156)
saic_test_domain(CHAOS 160)
# tests/dds/durable_test.sh: fsyncs and renames traced
saic_test_domain(DURABLE 161)
# tests/dds/resume_test.sh: greedy execution resumed, checkpoint sizes
saic_test_domain(RESUME_GREEDY 196)
# tests/netns (hosts in network namespaces) and tests/docker (containers): networks of their
# own, yet ids of their own too, so that one table holds for every test
saic_test_domain(NETNS_LOSS2 170)
saic_test_domain(NETNS_LOSS10 171)
saic_test_domain(DOCKER_IMAGE 172)
saic_test_domain(DOCKER_EQUIVALENCE 173)
saic_test_domain(DOCKER_RATE 174)
saic_test_domain(DOCKER_DISCONNECT 175)
saic_test_domain(DOCKER_KILL 176)
saic_test_domain(DOCKER_WEB 183)
saic_test_domain(DOCKER_TEAM 145)
# tests/web: saic-web beside a small run (the API, the two setters, 20 streams), the browser
saic_test_domain(WEB_SYSTEM 180)
saic_test_domain(WEB_BROWSER 181)
# Not a test's: bench/web_overhead.sh (CPU per lane-step with and without the page)
saic_test_domain(WEB_OVERHEAD 182)
# tests/interop: a Fast DDS participant in a small run (the namespace is its own, the id too)
saic_test_domain(INTEROP_FASTDDS 210)
saic_test_domain(INTEROP_CONTROL 211)  # its negative control: Fast DDS's defaults, multicast
