add_executable(saic-coordinator main.cc coordinator_node.cc)
target_link_libraries(saic-coordinator PRIVATE saic::node)
saic_set_warnings(saic-coordinator)
