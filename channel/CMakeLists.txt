add_executable(saic-channel main.cc channel_node.cc)
target_link_libraries(saic-channel PRIVATE saic::node)
saic_set_warnings(saic-channel)
