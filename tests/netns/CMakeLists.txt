# Five hosts in network namespaces joined by a bridge, unicast peers by address, loss on the
# links (nftables) and a rate limit (tc tbf): the result is byte-identical to saic-lab's.
# Needs root and `ip netns`; skipped (exit 77) where they are missing.
# Domains: SAIC_DOMAIN_NETNS_LOSS<loss> (tests/domains.cmake).
foreach(loss 2 10)
  add_test(NAME netns_loss${loss}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_test.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR} ${SAIC_DOMAIN_NETNS_LOSS${loss}} ${loss})
  set_tests_properties(netns_loss${loss} PROPERTIES TIMEOUT 300 LABELS "netns" SKIP_RETURN_CODE 77)
endforeach()
