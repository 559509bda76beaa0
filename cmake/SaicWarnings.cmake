# saic_set_warnings(target): turn warnings on for one target (spdlog's pattern).
function(saic_set_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
      -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual>
    $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra>)
  if(SAIC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
