# Another vendor in a running system (label interop): saic_fastdds_peer, an eProsima Fast DDS 2.9
# participant whose types fastddsgen makes from idl/saic_topics.idl at build time, watches a
# small run and changes its budget, in a network namespace with loopback only
# (interop_test.sh). Without Fast DDS (libfastrtps-dev) or fastddsgen, or with SAIC_INTEROP off
# (the sanitizer build), the peer is not built and the test is skipped with a message (exit 77).
set(peer ${CMAKE_CURRENT_BINARY_DIR}/saic_fastdds_peer)
if(SAIC_INTEROP)
  find_package(fastrtps QUIET)
  find_program(SAIC_FASTDDSGEN fastddsgen)
endif()
if(SAIC_INTEROP AND fastrtps_FOUND AND SAIC_FASTDDSGEN)
  set(gen ${CMAKE_CURRENT_BINARY_DIR}/fastdds)
  set(gen_files ${gen}/saic_topics.cxx ${gen}/saic_topics.h ${gen}/saic_topicsPubSubTypes.cxx
                ${gen}/saic_topicsPubSubTypes.h)
  add_custom_command(
    OUTPUT ${gen_files}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}
    COMMAND ${SAIC_FASTDDSGEN} -replace -d ${gen} ${PROJECT_SOURCE_DIR}/idl/saic_topics.idl
    DEPENDS ${PROJECT_SOURCE_DIR}/idl/saic_topics.idl
    COMMENT "fastddsgen idl/saic_topics.idl"
    VERBATIM)
  # The generated code is eProsima's, compiled without our warnings (fastdds_types.cc wraps it).
  add_library(saic_fastdds_types STATIC fastdds_types.cc ${gen}/saic_topicsPubSubTypes.cxx
                                        ${gen}/saic_topics.h ${gen}/saic_topics.cxx)
  set_source_files_properties(${gen}/saic_topics.cxx PROPERTIES HEADER_FILE_ONLY ON)
  target_include_directories(saic_fastdds_types SYSTEM PUBLIC ${gen})
  target_compile_options(saic_fastdds_types PRIVATE -w)
  target_link_libraries(saic_fastdds_types PUBLIC fastrtps fastcdr)
  add_executable(saic_fastdds_peer fastdds_peer.cc)
  target_link_libraries(saic_fastdds_peer PRIVATE saic_fastdds_types)
  saic_set_warnings(saic_fastdds_peer)
elseif(SAIC_INTEROP)
  message(STATUS "saic: no Fast DDS (libfastrtps-dev) or fastddsgen: the interop test will skip")
endif()
add_test(NAME interop_fastdds
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/interop_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_INTEROP_FASTDDS}
                 ${SAIC_DOMAIN_INTEROP_CONTROL} ${peer})
set_tests_properties(interop_fastdds PROPERTIES TIMEOUT 150 LABELS "interop;dds" SKIP_RETURN_CODE 77)
