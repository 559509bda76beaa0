add_subdirectory(lab)
if(SAIC_BUILD_DDS)
  add_subdirectory(ctl)
endif()
