# Cross toolchain for the kneectl firmware: GNU Arm Embedded (Debian's
# gcc-arm-none-eabi 12.2 + newlib), bare metal Cortex-M4F with the hard-float
# ABI. Only these flags reach the target: host flags (sanitizers, -march=…)
# never do, because the sub-build is configured in a separate CMake tree and
# firmware/CMakeLists.txt refuses a CMAKE_CXX_FLAGS carrying -fsanitize.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(KNEECTL_ARM_PREFIX arm-none-eabi- CACHE STRING "Prefix of the cross tools")
set(CMAKE_C_COMPILER ${KNEECTL_ARM_PREFIX}gcc)
set(CMAKE_CXX_COMPILER ${KNEECTL_ARM_PREFIX}g++)
set(CMAKE_SIZE ${KNEECTL_ARM_PREFIX}size)

# A bare-metal compiler cannot link a test program without our startup code.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(KNEECTL_ARM_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")
set(CMAKE_C_FLAGS_INIT "${KNEECTL_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections")
# -fno-threadsafe-statics: single-threaded target, no __cxa_guard_* needed.
set(CMAKE_CXX_FLAGS_INIT
    "${KNEECTL_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics")
# Our own startup code (firmware/src/startup.cpp) replaces crt0; no libgloss
# spec is used, so nothing provides _sbrk and any heap use fails to link.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${KNEECTL_ARM_CPU_FLAGS} -nostartfiles -Wl,--gc-sections")

# Search the cross environment for libraries, never the host's.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
