# GoogleTest suite of the core library: one executable per area, each test discovered by ctest.
include(GoogleTest)
include(${CMAKE_CURRENT_SOURCE_DIR}/domains.cmake)  # every DDS test's domain id
# The table refuses an id that is taken (and takes a free one).
add_test(NAME domains_refuse_a_taken_id
         COMMAND ${CMAKE_COMMAND} -DNAME=NEW_TEST -DID=${SAIC_DOMAIN_EXCHANGE}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/domains_check.cmake)
set_tests_properties(domains_refuse_a_taken_id PROPERTIES
                     PASS_REGULAR_EXPRESSION "domain ${SAIC_DOMAIN_EXCHANGE} of NEW_TEST is EXCHANGE's already")
add_test(NAME domains_take_a_free_id
         COMMAND ${CMAKE_COMMAND} -DNAME=NEW_TEST -DID=200
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/domains_check.cmake)

function(saic_core_test name)
  add_executable(${name} core/${name}.cc)
  target_link_libraries(${name} PRIVATE saic::core GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  saic_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

saic_core_test(environment_test)
saic_core_test(optimum_test)
saic_core_test(evaluation_test)
saic_core_test(quantizer_test)
saic_core_test(channel_model_test)
saic_core_test(learner_test)
saic_core_test(learning_test)
saic_core_test(codebook_test)
saic_core_test(impairments_test)
saic_core_test(checkpoint_test)
target_link_libraries(checkpoint_test PRIVATE saic::files)
add_subdirectory(lab)
if(SAIC_BUILD_DDS)
  add_subdirectory(dds)
  add_subdirectory(security)
  add_subdirectory(netns)
endif()
add_subdirectory(docker)  # the container tests, opt-in: -DSAIC_DOCKER_TESTS=ON (tools/docker-test.sh)
