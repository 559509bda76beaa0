# saic-web (web/): its parts without a domain (gtest), and the system test: a small real run with
# saic-web beside it (web_test.py). Label web.
include(GoogleTest)
add_executable(saic_web_test web_test.cc)
target_link_libraries(saic_web_test PRIVATE saic::web GTest::gtest_main)
saic_set_warnings(saic_web_test)
gtest_discover_tests(saic_web_test TEST_PREFIX "web." NO_PRETTY_VALUES DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS web)
