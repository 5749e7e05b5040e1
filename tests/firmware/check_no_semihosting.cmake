# A product firmware must not contain a semihosting call: `bkpt 0xab` halts a
# Cortex-M without a debugger attached (or faults it). Disassembles ELF with
# arm-none-eabi-objdump and fails on any bkpt instruction.
#   cmake -DOBJDUMP=… -DELF=… -P check_no_semihosting.cmake
foreach(var OBJDUMP ELF)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_no_semihosting.cmake: -D${var}= is required")
  endif()
endforeach()
execute_process(COMMAND "${OBJDUMP}" -d "${ELF}" OUTPUT_VARIABLE asm RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${OBJDUMP} failed: ${err}")
endif()
string(REGEX MATCHALL "[^\n]*\tbkpt[^\n]*" hits "${asm}")
string(REGEX MATCHALL "\n[ ]+[0-9a-f]+:\t" insns "${asm}")
list(LENGTH insns n)
if(n LESS 100)
  message(FATAL_ERROR "${ELF}: only ${n} instructions disassembled; is this the right objdump?")
endif()
if(hits)
  message(FATAL_ERROR "${ELF}: semihosting/breakpoint instructions found:\n${hits}")
endif()
message("${ELF}: ${n} instructions, no bkpt")
