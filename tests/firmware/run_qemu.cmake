# Runs one firmware ELF on QEMU mps2-an386 with semihosting, writes what the
# firmware printed to OUTPUT, echoes it, reports the wall time and checks the
# exit status (carried by semihosting SYS_EXIT / SYS_EXIT_EXTENDED).
#   cmake -DQEMU=… -DELF=… -DOUTPUT=… [-DEXPECT_STATUS=0] [-DTIMEOUT=…] -P run_qemu.cmake
# Issue 14 additions:
#   -DICOUNT_SHIFT=N    run with -icount shift=N,align=off,sleep=off (each
#                       instruction is 2^N ns of virtual time; idle time is
#                       skipped, so 100 s of 10 ms ticks take seconds)
#   -DPARAMS_BLOB=file  load file into the parameter sector (0x003FF000)
#   -DEXPECT_TEXTS=a|b  each of these texts must appear in the output
include(${CMAKE_CURRENT_LIST_DIR}/require_vars.cmake)
kneectl_require_vars(run_qemu.cmake QEMU ELF OUTPUT)
if(NOT DEFINED EXPECT_STATUS)
  set(EXPECT_STATUS 0)
endif()
if(NOT DEFINED TIMEOUT)
  set(TIMEOUT 240)
endif()
if(NOT EXISTS "${ELF}")
  message(FATAL_ERROR "run_qemu.cmake: ${ELF} does not exist (was the firmware built?)")
endif()
file(REMOVE "${OUTPUT}")
set(extra_args "")
if(DEFINED ICOUNT_SHIFT)
  list(APPEND extra_args -icount "shift=${ICOUNT_SHIFT},align=off,sleep=off")
endif()
# -DPARAMS_BLOB=file into the parameter sector; issue 24's -DBENCH_BLOB=file,
# the bench's patient record (kneectl_fw/bench_patient.hpp), 2048 B into it.
foreach(load IN ITEMS PARAMS_BLOB@0x003FF000 BENCH_BLOB@0x003FF800)
  string(REPLACE "@" ";" parts "${load}")
  list(GET parts 0 var)
  list(GET parts 1 address)
  if(DEFINED ${var})
    if(NOT EXISTS "${${var}}")
      message(FATAL_ERROR "run_qemu.cmake: ${${var}} does not exist")
    endif()
    list(APPEND extra_args -device "loader,file=${${var}},addr=${address}")
  endif()
endforeach()

# Semihosting output goes to a file chardev: with -nographic QEMU would
# otherwise write it to the controlling terminal, not to our stdout.
string(TIMESTAMP t0 "%s%f" UTC)
execute_process(
  COMMAND "${QEMU}" -M mps2-an386 -nographic -monitor none -serial none
          -chardev "file,id=semihost,path=${OUTPUT}"
          -semihosting-config enable=on,target=native,chardev=semihost
          -kernel "${ELF}" ${extra_args}
  RESULT_VARIABLE status
  OUTPUT_VARIABLE qemu_stdout
  ERROR_VARIABLE qemu_stderr
  TIMEOUT ${TIMEOUT})
string(TIMESTAMP t1 "%s%f" UTC)
math(EXPR elapsed_ms "(${t1} - ${t0}) / 1000")

set(printed "")
if(EXISTS "${OUTPUT}")
  file(READ "${OUTPUT}" printed)
endif()
message("---- ${ELF} printed:\n${printed}---- end (QEMU wall time ${elapsed_ms} ms, exit status ${status})")
if(qemu_stdout OR qemu_stderr)
  message("QEMU stdout/stderr:\n${qemu_stdout}${qemu_stderr}")
endif()
if(NOT "${status}" STREQUAL "${EXPECT_STATUS}")
  message(FATAL_ERROR "firmware exit status ${status}, expected ${EXPECT_STATUS}")
endif()
if(DEFINED EXPECT_TEXTS)
  string(REPLACE "|" ";" texts "${EXPECT_TEXTS}")
  foreach(text IN LISTS texts)
    string(FIND "${printed}" "${text}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "firmware output lacks \"${text}\"")
    endif()
  endforeach()
endif()
