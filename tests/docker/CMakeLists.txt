# The processes in containers (docker/, tests/docker/docker_test.sh), label docker. Opt-in:
# registered only with -DSAIC_DOCKER_TESTS=ON (tools/docker-test.sh sets it and runs them) and
# the DDS processes built. A test skips (exit 77) where `docker info` or Compose fails.
# They run one at a time (RUN_SERIAL: containers and the DDS tests' timing on 2 cores), each in
# its own Compose project, removed at the end; docker_image builds the cached base (the first
# time: debootstrap, a few minutes) and the image of this build's binaries, which the others
# need (fixture).
option(SAIC_DOCKER_TESTS "Register the container tests (ctest -L docker; needs root and Docker)" OFF)
if(NOT SAIC_DOCKER_TESTS OR NOT SAIC_BUILD_DDS)
  return()
endif()

set(docker_cases image equivalence team rate disconnect kill web)
set(docker_timeouts 900 240 240 300 240 480 240)
list(LENGTH docker_cases n)
math(EXPR last "${n} - 1")
foreach(k RANGE ${last})
  list(GET docker_cases ${k} case)
  list(GET docker_timeouts ${k} timeout)
  string(TOUPPER ${case} key)
  add_test(NAME docker_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docker_test.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR} ${case} ${SAIC_DOMAIN_DOCKER_${key}})
  set_tests_properties(docker_${case} PROPERTIES LABELS docker TIMEOUT ${timeout}
                       SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
  if(case STREQUAL image)
    set_tests_properties(docker_${case} PROPERTIES FIXTURES_SETUP saic_docker_image)
  else()
    set_tests_properties(docker_${case} PROPERTIES FIXTURES_REQUIRED saic_docker_image)
  endif()
endforeach()
