# Instructions per tick on the emulated Cortex-M4F, from what fw_rt* printed
# under QEMU -icount shift=N (run_qemu.cmake -DICOUNT_SHIFT=N). With icount
# every instruction advances virtual time by exactly 2^N ns, and the firmware
# times each part with CMSDK timer 0 (25 MHz, 40 ns a count), so
#   instructions = counts × 40 / 2^N
# (N = 7: 0.3125 instruction per count, so the count pins the instruction
# number down exactly; the measurement's own two counter reads are already
# subtracted by the firmware). Deterministic: the same ELF gives the same
# counts on every run and machine.
#   cmake -DOUTPUTS="a.txt;b.txt" -DICOUNT_SHIFT=7 -DBOUNDS="ctrl=1200;isr=1500;sup=200" -DTARGET=5000 -P icount_report.cmake
# Each bound applies to the worst tick of rt_<name>_max_counts (the first
# output that has it); every worst tick must also be within TARGET.
include(${CMAKE_CURRENT_LIST_DIR}/require_vars.cmake)
kneectl_require_vars(icount_report.cmake OUTPUTS ICOUNT_SHIFT BOUNDS TARGET)
set(text "")
foreach(f IN LISTS OUTPUTS)
  if(NOT EXISTS "${f}")
    message(FATAL_ERROR "icount_report.cmake: ${f} does not exist (did its QEMU run pass?)")
  endif()
  file(READ "${f}" t)
  string(APPEND text "${t}\n")
endforeach()
math(EXPR scale "1 << ${ICOUNT_SHIFT}")
set(failed FALSE)
set(names ctrl sup isr)
foreach(name IN LISTS names)
  if(NOT text MATCHES "rt_${name}_max_counts ([0-9]+)")
    continue()
  endif()
  set(max_counts ${CMAKE_MATCH_1})
  string(REGEX MATCH "rt_${name}_sum_counts ([0-9]+)" _ "${text}")
  set(sum_counts ${CMAKE_MATCH_1})
  string(REGEX MATCH "rt_${name}_max_tick ([0-9]+)" _ "${text}")
  set(max_tick ${CMAKE_MATCH_1})
  string(REGEX MATCH "rt_ticks ([0-9]+)" _ "${text}")
  set(ticks ${CMAKE_MATCH_1})
  math(EXPR max_x100 "(${max_counts} * 4000 + ${scale} / 2) / ${scale}")
  math(EXPR mean_x100 "(${sum_counts} * 4000 / ${ticks} + ${scale} / 2) / ${scale}")
  math(EXPR max_int "${max_x100} / 100")
  math(EXPR max_frac "${max_x100} % 100")
  math(EXPR mean_int "${mean_x100} / 100")
  math(EXPR mean_frac "${mean_x100} % 100")
  if(max_frac LESS 10)
    set(max_frac "0${max_frac}")
  endif()
  if(mean_frac LESS 10)
    set(mean_frac "0${mean_frac}")
  endif()
  set(bound "")
  foreach(b IN LISTS BOUNDS)
    if(b MATCHES "^${name}=([0-9]+)$")
      set(bound ${CMAKE_MATCH_1})
    endif()
  endforeach()
  message("${name}: worst tick ${max_int}.${max_frac} instructions (tick ${max_tick}), "
          "mean ${mean_int}.${mean_frac} over ${ticks} ticks; bound ${bound}, target ${TARGET}")
  if(max_x100 GREATER "${TARGET}00")
    message(SEND_ERROR "${name}: worst tick over the ${TARGET}-instruction target")
    set(failed TRUE)
  endif()
  if(NOT bound STREQUAL "" AND max_x100 GREATER "${bound}00")
    message(SEND_ERROR "${name}: worst tick over its bound ${bound}")
    set(failed TRUE)
  endif()
endforeach()
if(failed)
  message(FATAL_ERROR "instruction bounds exceeded")
endif()
