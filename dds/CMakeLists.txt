# The DDS layer: the topic types (idl/saic_topics.idl) and saic_dds, the RAII layer over the
# Cyclone DDS C API. See README.md.

# saic_dds_types: the C code idlc generates from the IDL, compiled once. idlc_generate makes an
# INTERFACE library whose sources would be compiled again by every target linking it, so its
# generated files become the sources of this one static library instead. No WARNINGS option:
# idlc's implicit-extensibility warning stays on (every type says @final or @appendable).
idlc_generate(TARGET saic_dds_idl FILES ${PROJECT_SOURCE_DIR}/idl/saic_topics.idl)
get_target_property(saic_dds_idl_sources saic_dds_idl INTERFACE_SOURCES)
add_library(saic_dds_types STATIC ${saic_dds_idl_sources})
add_library(saic::dds_types ALIAS saic_dds_types)
add_dependencies(saic_dds_types saic_dds_idl_generate)
target_include_directories(saic_dds_types PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(saic_dds_types PUBLIC CycloneDDS::ddsc)
saic_set_warnings(saic_dds_types)

# The loopback configuration, embedded at build time (include/saic/dds/config.h).
set(SAIC_DDS_LOOPBACK_XML_PATH ${PROJECT_SOURCE_DIR}/launch/dds/loopback.xml)
file(READ ${SAIC_DDS_LOOPBACK_XML_PATH} SAIC_DDS_LOOPBACK_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SAIC_DDS_LOOPBACK_XML_PATH})
configure_file(src/loopback_config.cc.in ${CMAKE_CURRENT_BINARY_DIR}/loopback_config.cc @ONLY)

add_library(saic_dds STATIC
  src/config.cc
  src/discovery.cc
  src/entity.cc
  src/error.cc
  src/inbox.cc
  src/qos.cc
  src/statistics.cc
  src/waitset.cc
  ${CMAKE_CURRENT_BINARY_DIR}/loopback_config.cc)
add_library(saic::dds ALIAS saic_dds)
target_include_directories(saic_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(saic_dds PUBLIC saic_dds_types CycloneDDS::ddsc Threads::Threads
                               PRIVATE spdlog::spdlog)
saic_set_warnings(saic_dds)

# saic_validate: the checks of every received sample (saic/dds/validate.h), the first part of
# the protocol: pure functions over the topic types and the core's scheme table.
add_library(saic_validate STATIC src/validate.cc)
add_library(saic::validate ALIAS saic_validate)
target_link_libraries(saic_validate PUBLIC saic_dds saic::core)
saic_set_warnings(saic_validate)

# saic_node: what the saic processes share (phases, inboxes, wire conversions), over the core.
add_library(saic_node STATIC src/node.cc src/pin.cc src/process_main.cc src/processes.cc)
add_library(saic::node ALIAS saic_node)
target_link_libraries(saic_node PUBLIC saic_dds saic_validate saic::core saic::files spdlog::spdlog CLI11::CLI11)
saic_set_warnings(saic_node)
