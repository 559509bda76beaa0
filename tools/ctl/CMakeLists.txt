# saic-ctl: inspection of a running system over DDS.
add_executable(saic-ctl main.cc)
target_link_libraries(saic-ctl PRIVATE saic::node CLI11::CLI11)
saic_set_warnings(saic-ctl)
