# cmake -DNAME=N -DID=D -P tests/domains_check.cmake: the table of tests/domains.cmake, then one
# more entry, as a new test would add it (the tests below show a taken id refused).
include(${CMAKE_CURRENT_LIST_DIR}/domains.cmake)
saic_test_domain(${NAME} ${ID})
message(STATUS "domain ${ID} is free: ${NAME} may have it")
