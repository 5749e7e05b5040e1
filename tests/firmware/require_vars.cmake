# kneectl_require_vars(SCRIPT var ...): the -Dvar= a cmake -P script needs;
# the first one missing ends it with one line naming it.
function(kneectl_require_vars script)
  foreach(var IN LISTS ARGN)
    if(NOT DEFINED ${var})
      message(FATAL_ERROR "${script}: -D${var}= is required")
    endif()
  endforeach()
endfunction()
