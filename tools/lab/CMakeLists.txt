# saic-lab: the paper's experiments in-process (no DDS), exactly evaluated.
add_library(saic_lab_lib STATIC lab.cc evaluate.cc plot.cc)
target_include_directories(saic_lab_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(saic_lab_lib PUBLIC saic::core saic::files spdlog::spdlog Threads::Threads)
saic_set_warnings(saic_lab_lib)

add_executable(saic-lab main.cc)
target_link_libraries(saic-lab PRIVATE saic_lab_lib CLI11::CLI11)
saic_set_warnings(saic-lab)
