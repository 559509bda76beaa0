# saic_proto: the on-disk formats (configs, codebooks, Q-tables, results).
# The DDS topic types (IDL) join this folder with the distributed system.
add_library(saic_proto STATIC config.proto artifacts.proto checkpoint.proto)
add_library(saic::proto ALIAS saic_proto)
protobuf_generate(TARGET saic_proto LANGUAGE cpp)
target_include_directories(saic_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(saic_proto PUBLIC protobuf::libprotobuf)
