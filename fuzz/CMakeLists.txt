# libFuzzer targets (SAIC_FUZZ=ON, clang only; tools/fuzz.sh configures, builds and runs them).
# The top-level CMakeLists.txt instruments the whole build for them (coverage, ASan, UBSan with
# no recovery); each target here links libFuzzer's main. One target per parser:
#   saic_fuzz_config                the text-format config parser (ParseConfig)
#   saic_fuzz_{codebook,qtable,result}_file   the protobuf file readers (ReadMessage, ...)
#   saic_fuzz_{checkpoint,run_state}_file     the checkpoint readers (CheckpointStore, Restore)
#   saic_fuzz_wire_<topic>          the wire-sample validator of each topic type
# Seed corpora: fuzz/corpus/<name>/, <name> being the target's name without saic_fuzz_.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SAIC_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

set(SAIC_FUZZ_TARGETS)
function(saic_add_fuzzer name source)
  add_executable(saic_fuzz_${name} ${source})
  target_link_options(saic_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(saic_fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(saic_fuzz_${name} PRIVATE ${ARGN})
  saic_set_warnings(saic_fuzz_${name})
  set(SAIC_FUZZ_TARGETS ${SAIC_FUZZ_TARGETS} saic_fuzz_${name} PARENT_SCOPE)
endfunction()

saic_add_fuzzer(config config_fuzz.cc saic::files)

foreach(kind Codebook QTable Result)
  string(TOLOWER ${kind} name)
  saic_add_fuzzer(${name}_file file_fuzz.cc saic::files)
  target_compile_definitions(saic_fuzz_${name}_file PRIVATE SAIC_FILE_KIND=${kind})
endforeach()

foreach(kind Checkpoint RunState)
  string(REGEX REPLACE "([a-z])([A-Z])" "\\1_\\2" name ${kind})
  string(TOLOWER ${name} name)
  saic_add_fuzzer(${name}_file checkpoint_fuzz.cc saic::files)
  target_compile_definitions(saic_fuzz_${name}_file PRIVATE SAIC_CHECKPOINT_KIND=${kind})
endforeach()

if(SAIC_BUILD_DDS)
  set(topics observations codes delivered actions step_results phase_control codebook
             channel_settings channel_stats process_status phase_summary qtable progress result)
  set(functions Observations Codes Delivered Actions StepResults PhaseControl Codebook
                ChannelSettings ChannelStats ProcessStatus PhaseSummary QTable Progress Result)
  foreach(topic function IN ZIP_LISTS topics functions)
    saic_add_fuzzer(wire_${topic} wire_fuzz.cc saic::validate)
    target_compile_definitions(saic_fuzz_wire_${topic} PRIVATE SAIC_WIRE_TOPIC=Fuzz${function})
  endforeach()

  # Writes the wire seeds in wire_codec.h's format: saic_fuzz_seeds fuzz/corpus
  add_executable(saic_fuzz_seeds make_seeds.cc)
  target_include_directories(saic_fuzz_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(saic_fuzz_seeds PRIVATE saic::validate saic::files)
  saic_set_warnings(saic_fuzz_seeds)
endif()

add_custom_target(saic_fuzz DEPENDS ${SAIC_FUZZ_TARGETS})
