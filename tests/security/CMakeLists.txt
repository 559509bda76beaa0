# DDS Security end to end (security_test.sh, security/README.md), each case on its own domain
# (SAIC_DOMAIN_SECURITY_<CASE>, tests/domains.cmake). Skipped (exit 77) where Cyclone's
# security plugins or openssl are missing.
set(security_cases equivalence intruder agents)
foreach(case IN LISTS security_cases)
  string(TOUPPER ${case} key)
  add_test(NAME dds_security_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_SECURITY_${key}} ${case})
  set_tests_properties(dds_security_${case} PROPERTIES TIMEOUT 480 LABELS dds SKIP_RETURN_CODE 77)
endforeach()
# The secure run with three intruders and the chaos test (tests/dds) never run together: under
# ASan, side by side on 2 cores, the secure run's readers were still unmatched 255 s after the
# handshake (fresh-ci, sanitize stage). Each may still run beside the light tests.
set_tests_properties(dds_security_intruder PROPERTIES RESOURCE_LOCK saic_heavy_dds)
