# DDS Security end to end (security_test.sh, security/README.md), each case on its own domain:
# 150 equivalence, 151 intruder, 152 agents (153, 154 free).
# Skipped (exit 77) where Cyclone's security plugins or openssl are missing.
set(security_cases equivalence intruder agents)
set(security_domains 150 151 152)
foreach(k RANGE 2)
  list(GET security_cases ${k} case)
  list(GET security_domains ${k} domain)
  add_test(NAME dds_security_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR} ${domain} ${case})
  set_tests_properties(dds_security_${case} PROPERTIES TIMEOUT 480 LABELS dds SKIP_RETURN_CODE 77)
endforeach()
