add_executable(saic-environment main.cc environment_node.cc)
target_link_libraries(saic-environment PRIVATE saic::node)
saic_set_warnings(saic-environment)
