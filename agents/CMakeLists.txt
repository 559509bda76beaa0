add_executable(saic-agent main.cc agent_node.cc)
target_link_libraries(saic-agent PRIVATE saic::node)
saic_set_warnings(saic-agent)
