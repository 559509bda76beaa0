# Tests of the DDS layer: gtest unit tests of saic::dds, and multi-process tests on loopback
# (shell scripts driving saic_dds_peer). Each test has its own domain id, from the table in
# tests/domains.cmake (SAIC_DOMAIN_<NAME>), so that ctest -j never lets two of them hear each
# other.
include(GoogleTest)

add_executable(saic_dds_layer_test dds_layer_test.cc)
target_link_libraries(saic_dds_layer_test PRIVATE saic::dds GTest::gtest_main)
# The peer plays a process that is killed (DdsMatch).
target_compile_definitions(saic_dds_layer_test PRIVATE SAIC_DDS_PEER="$<TARGET_FILE:saic_dds_peer>")
# Its domains, one per test that creates a participant: SAIC_DOMAIN_LAYER_<NAME>.
get_property(domain_names GLOBAL PROPERTY SAIC_TEST_DOMAIN_NAMES)
foreach(name IN LISTS domain_names)
  if(name MATCHES "^LAYER_")
    target_compile_definitions(saic_dds_layer_test PRIVATE SAIC_DOMAIN_${name}=${SAIC_DOMAIN_${name}})
  endif()
endforeach()
add_dependencies(saic_dds_layer_test saic_dds_peer)
saic_set_warnings(saic_dds_layer_test)
gtest_discover_tests(saic_dds_layer_test TEST_PREFIX "dds_layer." NO_PRETTY_VALUES
                     DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 60 LABELS dds ENVIRONMENT "CYCLONEDDS_URI=")

# The wire-sample validators (saic/dds/validate.h): pure functions, no DDS entity and no domain,
# so a plain gtest without the dds label (ctest -E dds still runs it).
add_executable(saic_validate_test validate_test.cc)
target_link_libraries(saic_validate_test PRIVATE saic::validate GTest::gtest_main)
saic_set_warnings(saic_validate_test)
gtest_discover_tests(saic_validate_test TEST_PREFIX "validate." NO_PRETTY_VALUES
                     DISCOVERY_TIMEOUT 60)

# The processes' table (saic/dds/processes.h): no DDS entity either.
add_executable(saic_processes_test processes_test.cc)
target_link_libraries(saic_processes_test PRIVATE saic::node GTest::gtest_main)
saic_set_warnings(saic_processes_test)
gtest_discover_tests(saic_processes_test TEST_PREFIX "processes." DISCOVERY_TIMEOUT 60)

# Writers pinned (saic/dds/pin.h): three participants of one process on a domain of its own.
add_executable(saic_pin_test pin_test.cc)
target_link_libraries(saic_pin_test PRIVATE saic::node GTest::gtest_main)
target_compile_definitions(saic_pin_test PRIVATE SAIC_DOMAIN_LAYER_PIN=${SAIC_DOMAIN_LAYER_PIN})
saic_set_warnings(saic_pin_test)
gtest_discover_tests(saic_pin_test TEST_PREFIX "dds_layer." NO_PRETTY_VALUES DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 60 LABELS dds ENVIRONMENT "CYCLONEDDS_URI=")

add_executable(saic_dds_peer dds_peer.cc flood.cc)
target_link_libraries(saic_dds_peer PRIVATE saic::dds CLI11::CLI11)
saic_set_warnings(saic_dds_peer)

set(peer $<TARGET_FILE:saic_dds_peer>)
add_test(NAME dds_exchange
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/exchange_test.sh ${peer} ${SAIC_DOMAIN_EXCHANGE} 500)
add_test(NAME dds_late_joiner
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/late_joiner_test.sh ${peer} ${SAIC_DOMAIN_LATE_JOINER})
add_test(NAME dds_multicast_off
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/multicast_off_test.sh ${peer} ${SAIC_DOMAIN_MULTICAST_OFF})
find_program(SAIC_IDLC idlc REQUIRED)
add_test(NAME dds_idl_explicit_extensibility
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/idl_test.sh ${SAIC_IDLC}
                 ${PROJECT_SOURCE_DIR}/idl/saic_topics.idl)
set_tests_properties(dds_exchange dds_late_joiner dds_multicast_off dds_idl_explicit_extensibility
                     PROPERTIES TIMEOUT 60 LABELS dds)

# The exit codes of the five binaries (saic/dds/process_main.h): bad input 2, absent peers 3,
# SIGTERM 130 (on a domain of its own, where no peer ever is).
add_test(NAME dds_exit_codes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/exit_codes_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_EXIT_CODES})
set_tests_properties(dds_exit_codes PROPERTIES TIMEOUT 180 LABELS dds)

# The five processes end to end (launch/run-local.sh, system_test.sh), each case on its own
# domain (SAIC_DOMAIN_SYSTEM_<CASE>); the ctl case also gets an empty one.
set(system_cases equivalence agents killed ctl pcap rate switch late pipeline intruder progress)
set(system_names equivalence agents killed_agent ctl pcap rate_change rate_switch late_agent
                 pipeline intruder progress)
foreach(case name IN ZIP_LISTS system_cases system_names)
  string(TOUPPER ${case} key)
  set(extra)
  if(case STREQUAL ctl)
    set(extra ${SAIC_DOMAIN_SYSTEM_CTL_EMPTY})
  endif()
  add_test(NAME dds_system_${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/system_test.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_SYSTEM_${key}} ${case} ${extra})
  set_tests_properties(dds_system_${name} PROPERTIES TIMEOUT 240 LABELS dds)
endforeach()

# Chaos: >= 20 seeded kill -9s of every process during a resumable run; the result equals
# saic-lab's and the uninterrupted run's.
add_test(NAME dds_system_chaos
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/chaos_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_CHAOS} 20 1)
set_tests_properties(dds_system_chaos PROPERTIES TIMEOUT 600 LABELS dds
                                                  RESOURCE_LOCK saic_heavy_dds)

# Durable files: a short resumable run under strace; every checkpoint, run state and result file
# is fsynced before its rename and its folder after; with SAIC_BENCH_NO_FSYNC=1 the check fails.
add_test(NAME dds_durable_files
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/durable_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_DURABLE})
set_tests_properties(dds_durable_files PROPERTIES TIMEOUT 240 LABELS dds)

# Greedy execution resumed after a kill -9 of the environment: greedy_execution_returns.csv and
# the result files equal the uninterrupted run's; no checkpoint grows with its phase's episodes.
add_test(NAME dds_resume_greedy
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/resume_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_RESUME_GREEDY})
set_tests_properties(dds_resume_greedy PROPERTIES TIMEOUT 600 LABELS dds)

# Writers pinned: a foreign participant floods every topic for 30 s after the start handshake;
# the run ends as saic-lab's and no process's RSS grows by more than 10 % (flood_test.sh). Run
# alone: beside dds_soak_short (ctest -j2) the flood ran at 24 k samples/s instead of 40 k and
# the coordinator's RSS grew by 11.9 % (alone: 5.4 % and 5.8 %), its readers' queues filling
# while the cores were shared.
add_test(NAME dds_flood
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/flood_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_FLOOD} ${SAIC_SANITIZE})
set_tests_properties(dds_flood PROPERTIES TIMEOUT 240 LABELS dds RUN_SERIAL TRUE)

# 10 % packet loss on loopback (Cyclone's XmitLossiness, tests/dds/lossy.xml): the five
# processes' result is byte-identical to saic-lab's, and every process retransmitted.
add_test(NAME dds_loss10
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/loss_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_LOSS})
set_tests_properties(dds_loss10 PROPERTIES TIMEOUT 150 LABELS dds)

# The soak's short version (bench/soak.sh; the 30-minute one is docs/soak.md): 80 s at 64
# lanes, a sample every 5 s from /proc; after a 30 s warm-up no process's RSS may move more
# than 5 % from its median, every process must stay up and the phase go on. The per-lane-step
# trends are reported, not judged (--rss-only): over 80 s on a machine that runs other tests
# beside it they follow the load (docs/soak.md, "The short version in ctest").
add_test(NAME dds_soak_short
         COMMAND bash ${PROJECT_SOURCE_DIR}/bench/soak.sh --seconds 80 --interval-s 5
                 --warmup-s 30 --rss-only --domain ${SAIC_DOMAIN_SOAK_SHORT}
                 --build ${PROJECT_BINARY_DIR}
                 --out ${CMAKE_CURRENT_BINARY_DIR}/soak_short)
set_tests_properties(dds_soak_short PROPERTIES TIMEOUT 200 LABELS dds)
