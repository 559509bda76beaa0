# Tests of the types in idl/: every message of the .proto files through protobuf (binary, JSON,
# text).
include(GoogleTest)

add_executable(saic_proto_test proto_test.cc)
target_link_libraries(saic_proto_test PRIVATE saic::proto GTest::gtest_main)
target_compile_definitions(saic_proto_test PRIVATE SAIC_IDL_DIR="${PROJECT_SOURCE_DIR}/idl")
saic_set_warnings(saic_proto_test)
gtest_discover_tests(saic_proto_test TEST_PREFIX "idl." NO_PRETTY_VALUES DISCOVERY_TIMEOUT 60)

