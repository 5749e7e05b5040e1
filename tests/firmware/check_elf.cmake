# Checks final firmware ELFs with arm-none-eabi-nm:
#  * no heap: no malloc family, no _sbrk/_sbrk_r, no operator new/new[]
#    (_Znwj, _Znaj and their nothrow/aligned overloads), no
#    __cxa_allocate_exception;
#  * float-clean: no double-precision helpers (__aeabi_d*, __aeabi_f2d,
#    __aeabi_l2d, …) and no double libm entry points (sin, exp, …), i.e. no
#    double arithmetic reached the Cortex-M4F, which has a single-precision FPU.
#   cmake -DNM=… -DELFS="a.elf;b.elf" -P check_elf.cmake
foreach(var NM ELFS)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_elf.cmake: -D${var}= is required")
  endif()
endforeach()
set(heap_regex "^(malloc|free|calloc|realloc|memalign|aligned_alloc|posix_memalign|_malloc_r|_free_r|_calloc_r|_realloc_r|_sbrk|_sbrk_r|_Znwj.*|_Znaj.*|__cxa_allocate_exception)$")
set(double_regex "^(__aeabi_d[a-z0-9]+|__aeabi_[fil]2d|__aeabi_ul2d|__aeabi_ui2d|__aeabi_cd[a-z]+|sin|cos|tan|exp|log|pow|sqrt|fabs|floor|ceil|round|fmod)$")
set(failed FALSE)
foreach(elf IN LISTS ELFS)
  if(NOT EXISTS "${elf}")
    message(FATAL_ERROR "check_elf.cmake: ${elf} does not exist")
  endif()
  execute_process(COMMAND "${NM}" "${elf}" RESULT_VARIABLE rc OUTPUT_VARIABLE symbols ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${NM} ${elf} failed: ${err}")
  endif()
  string(REPLACE "\n" ";" lines "${symbols}")
  set(count 0)
  foreach(line IN LISTS lines)
    # "<addr> <type> <name>" or "         U <name>"
    if(NOT line MATCHES "([A-Za-z]) ([^ ]+)$")
      continue()
    endif()
    math(EXPR count "${count} + 1")
    set(name "${CMAKE_MATCH_2}")
    if(name MATCHES "${heap_regex}")
      message(SEND_ERROR "${elf}: heap symbol ${name}")
      set(failed TRUE)
    elseif(name MATCHES "${double_regex}")
      message(SEND_ERROR "${elf}: double-precision symbol ${name}")
      set(failed TRUE)
    endif()
  endforeach()
  if(count LESS 10)
    message(FATAL_ERROR "${elf}: only ${count} symbols read; is this the right nm?")
  endif()
  message("${elf}: ${count} symbols, none of heap or double precision")
endforeach()
if(failed)
  message(FATAL_ERROR "forbidden symbols found")
endif()
