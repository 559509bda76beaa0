# saic_core: the environment, channel model, learners, quantizers, exact evaluation and the
# experiment pipeline. No transport in it.
add_library(saic_core STATIC
  src/ceilings.cc
  src/channel_model.cc
  src/codebook.cc
  src/environment.cc
  src/evaluation.cc
  src/experiment.cc
  src/joint.cc
  src/learner.cc
  src/plan.cc
  src/quantizer.cc)
add_library(saic::core ALIAS saic_core)
target_include_directories(saic_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(saic_core PUBLIC Eigen3::Eigen)
saic_set_warnings(saic_core)

# saic_files: configs, codebooks, Q-tables and results as protobuf files.
add_library(saic_files STATIC src/files.cc src/checkpoint.cc)
add_library(saic::files ALIAS saic_files)
target_link_libraries(saic_files PUBLIC saic_core saic_proto)
saic_set_warnings(saic_files)
