# Tests of the types in idl/: every message of the .proto files through protobuf (binary, JSON,
# text), and every type of saic_topics.idl through Cyclone DDS (its domains: tests/domains.cmake).
include(GoogleTest)

add_executable(saic_proto_test proto_test.cc)
target_link_libraries(saic_proto_test PRIVATE saic::proto GTest::gtest_main)
target_compile_definitions(saic_proto_test PRIVATE SAIC_IDL_DIR="${PROJECT_SOURCE_DIR}/idl")
saic_set_warnings(saic_proto_test)
gtest_discover_tests(saic_proto_test TEST_PREFIX "idl." NO_PRETTY_VALUES DISCOVERY_TIMEOUT 60)

if(SAIC_BUILD_DDS)
  add_executable(saic_topics_test topics_test.cc)
  target_link_libraries(saic_topics_test PRIVATE saic::dds saic::core GTest::gtest_main)
  target_compile_definitions(saic_topics_test PRIVATE
    SAIC_TOPICS_IDL="${PROJECT_SOURCE_DIR}/idl/saic_topics.idl"
    SAIC_DOMAIN_IDL_TOPICS=${SAIC_DOMAIN_IDL_TOPICS} SAIC_DOMAIN_IDL_ENUMS=${SAIC_DOMAIN_IDL_ENUMS})
  saic_set_warnings(saic_topics_test)
  # The participants take the embedded loopback configuration (CYCLONEDDS_URI empty).
  gtest_discover_tests(saic_topics_test TEST_PREFIX "idl." NO_PRETTY_VALUES DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 60 LABELS dds ENVIRONMENT "CYCLONEDDS_URI=")
endif()
