# Project-wide warning set; SYNET_WERROR (on in CI) makes them errors.
function(synet_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
    -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual -Wimplicit-fallthrough)
  if(SYNET_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
