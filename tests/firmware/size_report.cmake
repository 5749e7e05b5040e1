# Flash and RAM of the controller alone: arm-none-eabi-size of the C API
# object and of fw_ctrl_only.elf (start-up + C API + controller, no plant),
# checked against a budget. Issue 6 set 16 KiB; issue 10 (safety supervisor,
# PID anti-windup, C API v1) aimed at 20 KiB and measured 21.4 KiB; issue 12's
# blend hand-over and feed-forward add 1.1 KiB (22.3 KiB); the hysteresis
# scheduler and issue 15's estimator entry points in the C API bring it to
# 23,560 B, and kneectl_options (PID options, blend, hysteresis, model, with
# their field-path checks) to 25,024 B, and issue 13's table reference and
# exact tick time to 25,880 B (the estimator is left out of the firmware:
# KNEECTL_FATIGUE_ESTIMATOR=0). The budget is 26 KiB: a ratchet against
# unnoticed growth, not issue 10's target, which is missed (see the
# issue notes; the C API's field-name table is the first thing to shrink).
# RAM holds the 1 KiB C API storage.
#   cmake -DSIZE=… -DELF=… -DOBJECT=… -DFLASH_BUDGET=… -DRAM_BUDGET=… [-DLABEL=…] -P size_report.cmake
if(NOT DEFINED LABEL)
  set(LABEL "controller-only firmware")
endif()
include(${CMAKE_CURRENT_LIST_DIR}/require_vars.cmake)
kneectl_require_vars(size_report.cmake SIZE ELF OBJECT FLASH_BUDGET RAM_BUDGET)
execute_process(COMMAND "${SIZE}" "${OBJECT}" "${ELF}" OUTPUT_VARIABLE berkeley RESULT_VARIABLE rc1)
execute_process(COMMAND "${SIZE}" -A "${ELF}" OUTPUT_VARIABLE sysv RESULT_VARIABLE rc2)
if(NOT rc1 EQUAL 0 OR NOT rc2 EQUAL 0)
  message(FATAL_ERROR "${SIZE} failed")
endif()
message("${berkeley}\n${sysv}")

# Flash: everything loaded from the image. RAM: .data + .bss, the stack
# (a NOLOAD .stack section sized by the linker script) reported apart.
set(flash 0)
set(ram 0)
set(stack 0)
string(REPLACE "\n" ";" lines "${sysv}")
foreach(line IN LISTS lines)
  if(NOT line MATCHES "^(\\.[A-Za-z0-9_.]+) +([0-9]+) +([0-9]+)")
    continue()
  endif()
  set(section "${CMAKE_MATCH_1}")
  set(bytes "${CMAKE_MATCH_2}")
  if(section MATCHES "^\\.(text|rodata|ARM\\.exidx|ARM\\.extab|preinit_array|init_array)$")
    math(EXPR flash "${flash} + ${bytes}")
  elseif(section STREQUAL ".data")
    math(EXPR flash "${flash} + ${bytes}")
    math(EXPR ram "${ram} + ${bytes}")
  elseif(section STREQUAL ".bss")
    math(EXPR ram "${ram} + ${bytes}")
  elseif(section STREQUAL ".stack")
    set(stack ${bytes})
  endif()
endforeach()
message("${LABEL}: flash ${flash} B (budget ${FLASH_BUDGET}), "
        "static RAM ${ram} B (budget ${RAM_BUDGET}), stack reserve ${stack} B")
if(flash EQUAL 0)
  message(FATAL_ERROR "no flash sections parsed")
endif()
if(flash GREATER FLASH_BUDGET)
  message(FATAL_ERROR "flash ${flash} B over budget ${FLASH_BUDGET} B")
endif()
if(ram GREATER RAM_BUDGET)
  message(FATAL_ERROR "static RAM ${ram} B over budget ${RAM_BUDGET} B")
endif()
