# The product image (no semihosting) with a tick that hangs: runs it under
# QEMU for a few seconds with the exception log (-d int) and checks, from
# the log, that the watchdog's NMI came, that its second expiry reset the
# board, and that after the reset no tick ran again (the fault latch keeps
# the outputs off). The image never ends by itself: QEMU is stopped by the
# timeout, which is expected.
#   cmake -DQEMU=… -DELF=… -DLOG=… -DICOUNT_SHIFT=7 [-DSECONDS=5] -P watchdog_reset.cmake
include(${CMAKE_CURRENT_LIST_DIR}/require_vars.cmake)
kneectl_require_vars(watchdog_reset.cmake QEMU ELF LOG ICOUNT_SHIFT)
if(NOT DEFINED SECONDS)
  set(SECONDS 5)
endif()
file(REMOVE "${LOG}")
execute_process(
  COMMAND "${QEMU}" -M mps2-an386 -nographic -monitor none -serial none
          -icount "shift=${ICOUNT_SHIFT},align=off,sleep=off" -kernel "${ELF}" -d int -D "${LOG}"
  RESULT_VARIABLE status TIMEOUT ${SECONDS} OUTPUT_QUIET ERROR_QUIET)
if(NOT EXISTS "${LOG}")
  message(FATAL_ERROR "no QEMU log (status ${status})")
endif()
file(READ "${LOG}" log)
string(REGEX MATCHALL "Loaded reset SP 0x2[0-9a-f]+ PC" resets "${log}")
list(LENGTH resets n_resets)
string(REGEX MATCHALL "taking pending nonsecure exception 15\n" systicks "${log}")
list(LENGTH systicks n_systicks)
string(FIND "${log}" "Loaded reset SP 0x2" first_reset)
string(FIND "${log}" "Loaded reset SP 0x2" last_reset REVERSE)
string(SUBSTRING "${log}" ${first_reset} -1 first_run)
string(FIND "${first_run}" "taking pending nonsecure exception 2\n" nmi)
string(SUBSTRING "${log}" ${last_reset} -1 after_reset)
string(FIND "${after_reset}" "exception 15\n" tick_after_reset)
message("QEMU status \"${status}\"; ${n_resets} resets from the vector table, ${n_systicks} SysTick exceptions")
if(n_resets LESS 2)
  message(FATAL_ERROR "the watchdog did not reset the board")
endif()
if(nmi EQUAL -1)
  message(FATAL_ERROR "no NMI (watchdog interrupt) before the reset")
endif()
if(NOT tick_after_reset EQUAL -1)
  message(FATAL_ERROR "a tick ran after the watchdog's reset: the fault latch did not hold")
endif()
if(n_resets GREATER 2)
  message(FATAL_ERROR "more than one watchdog reset: the watchdog ran again after the restart")
endif()
message("watchdog NMI, then reset on its second expiry; after the reset the firmware stayed safe (no tick)")
