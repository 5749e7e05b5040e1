# kneectl firmware: the header-only core with Scalar = float on a Cortex-M4F
# (QEMU mps2-an386), no heap, no exceptions, no RTTI. A project of its own,
# configured with the cross toolchain:
#   cmake -S firmware -B build/firmware --toolchain firmware/arm-none-eabi.cmake
# The top-level build does this through ExternalProject (tests/firmware).
cmake_minimum_required(VERSION 3.25)
project(kneectl_firmware LANGUAGES C CXX)

if(NOT CMAKE_CROSSCOMPILING OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  message(FATAL_ERROR "kneectl firmware: configure with --toolchain ${CMAKE_CURRENT_SOURCE_DIR}/arm-none-eabi.cmake")
endif()
# Host flags must never reach the target (e.g. the asan preset's sanitizers).
foreach(var CMAKE_C_FLAGS CMAKE_CXX_FLAGS CMAKE_EXE_LINKER_FLAGS)
  if(${var} MATCHES "-fsanitize")
    message(FATAL_ERROR "kneectl firmware: ${var} carries host flags (${${var}})")
  endif()
endforeach()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)  # as the host: no FP contraction into FMA
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

get_filename_component(kneectl_default_root "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
set(KNEECTL_ROOT "${kneectl_default_root}" CACHE PATH "kneectl source tree (include/, src/)")

# Eigen is header-only and architecture independent: the host's headers serve.
find_path(KNEECTL_EIGEN_INCLUDE_DIR Eigen/Core
  HINTS /usr/include/eigen3 /usr/local/include/eigen3 PATH_SUFFIXES eigen3
  NO_CMAKE_FIND_ROOT_PATH)
if(NOT KNEECTL_EIGEN_INCLUDE_DIR)
  message(FATAL_ERROR "kneectl firmware: Eigen 3 headers not found; set KNEECTL_EIGEN_INCLUDE_DIR")
endif()

# The core headers, for target code. Eigen as a system directory (its own
# headers are not ours to warn about). EIGEN_NO_DEBUG: no eigen_assert (it
# would pull in assert → abort → printf); EIGEN_DONT_VECTORIZE: Cortex-M has
# no SIMD Eigen knows, say so rather than rely on detection;
# EIGEN_NO_MALLOC: any Eigen heap path would be a hard error (we only use
# fixed-size objects, so there is none).
add_library(fw_core INTERFACE)
target_include_directories(fw_core INTERFACE ${KNEECTL_ROOT}/include ${CMAKE_CURRENT_SOURCE_DIR}/include
                                             ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(fw_core SYSTEM INTERFACE ${KNEECTL_EIGEN_INCLUDE_DIR})
target_compile_definitions(fw_core INTERFACE EIGEN_NO_DEBUG EIGEN_DONT_VECTORIZE EIGEN_NO_MALLOC)
# The fatigue estimator (issue 15) is built in (issue 24): its firmware-grade
# form keeps the controller-only image within 28 KiB of flash and 2 KiB of
# static RAM and the supervised tick within 5,000 instructions (the budgets
# of tests/firmware; docs/firmware.md gives the figures).
# -DKNEECTL_FW_ESTIMATOR=OFF leaves it out (its state, model and code).
option(KNEECTL_FW_ESTIMATOR "firmware: build the fatigue estimator in" ON)
target_compile_definitions(fw_core INTERFACE KNEECTL_FATIGUE_ESTIMATOR=$<BOOL:${KNEECTL_FW_ESTIMATOR}>)
# The estimator the firmware holds is its firmware-grade form
# (fatigue_estimator_fast.hpp: P's upper triangle, the Jacobian's non-zeros,
# one 10 ms RK4 step of the mean per tick, fast_math.hpp's exp/sin/cos without errno); the host keeps
# the reference form, which tests/core/fast_estimator_test.cpp holds it to.
target_compile_definitions(fw_core INTERFACE KNEECTL_FAST_ESTIMATOR=1)
# The pulse limits and the current slew limit (issue 22) are left out too, to
# stay within the flash budget: the C API's stimulation config is always the
# default, which no cap up to 130 mA can make break a limit (static_assert in
# src/capi/kneectl_c.cpp). The take-over on a stimulator fault is in.
target_compile_definitions(fw_core INTERFACE KNEECTL_STIMULATION_LIMITS=0)
# The C paths of kneectl_options' fields ("options.model.mass_kg") are left
# out (kneectl_fields.hpp): about 3 KB of strings no firmware shows anyone.
# An option's validation error names its bare member instead. Issue 24 made
# the firmware start through kneectl_init_with_options() (the parameter block
# carries the options), which this pays for.
target_compile_definitions(fw_core INTERFACE KNEECTL_C_OPTION_PATHS=0)
# The controller storage this configuration needs (the host's is 4 KiB):
# HybridController<float> is 1,024 B with the fast estimator (1,280 B with
# the reference form's state and model), 768 B without any;
# src/capi/kneectl_c.cpp static_asserts it.
# KNEECTL_STORAGE_BUILT_FROM_SOURCE: every file of the image, the C API
# included, sees the same size (kneectl.h).
if(KNEECTL_FW_ESTIMATOR)
  target_compile_definitions(fw_core INTERFACE KNEECTL_CONTROLLER_STORAGE_BYTES=1024 KNEECTL_STORAGE_BUILT_FROM_SOURCE)
else()
  target_compile_definitions(fw_core INTERFACE KNEECTL_CONTROLLER_STORAGE_BYTES=768 KNEECTL_STORAGE_BUILT_FROM_SOURCE)
endif()
# KNEECTL_FW_OPT, -Os by default (after the Release -O3, so it wins): for size. At -O3 the
# controller-only image with the estimator is 35,376 B (the budget 28,672 B):
# -O3 unrolls and inlines the estimator's RK4 stages and the cold
# configuration code (validate(), the observer's constructor) several times
# over. -Os: 27,432 B, and the supervised tick with the estimator 4,371
# instructions (4,875 at -O3), the observer's 1,456 (1,062). -O2: 31,780 B,
# 4,215 and 1,242 instructions.
set(KNEECTL_FW_OPT -Os CACHE STRING "firmware: the optimisation flag (docs/firmware.md's figures are -Os)")
# -ffp-contract=off: the flag the host's kneectl::core carries as a usage
# requirement (top-level CMakeLists.txt), given explicitly here because this
# cross build does not use that target. g++ fuses a*b+c into VFMA by default
# in every -std mode (the ISO-mode "off" default is C only), and which products
# fuse depends on inlining, so figures would change with unrelated edits. Off,
# the target rounds each operation as the host's float build does.
# No -Werror here: warnings are errors when CMAKE_COMPILE_WARNING_AS_ERROR is
# on, which the top-level build passes down from its presets.
# -fno-math-errno: sqrt (σ of μ̂) becomes the FPU's VSQRT alone; with errno
# it calls newlib's sqrtf for a negative argument, which links errno and its
# 1 KB reentrancy structure (the estimator takes sqrt of max(P, 0) only).
# Results are the same: VSQRT is IEEE's correctly rounded square root.
target_compile_options(fw_core INTERFACE ${KNEECTL_FW_OPT} -ffp-contract=off -fno-math-errno
  -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Wdouble-promotion)

set(KNEECTL_FW_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld)

# The C API, compiled from the same source file as the host library.
# A static library so its object has a fixed path (libfw_kneectl_c.a) for
# arm-none-eabi-size.
add_library(fw_kneectl_c STATIC ${KNEECTL_ROOT}/src/capi/kneectl_c.cpp)
target_link_libraries(fw_kneectl_c PUBLIC fw_core)

# The patient parameter block (params_blob.h) and its CRC-32, same source as the host.
add_library(fw_params_blob STATIC ${KNEECTL_ROOT}/src/capi/params_blob.cpp)
target_link_libraries(fw_params_blob PUBLIC fw_core)

# Start-up: the test build's (semihosting: console and exit status) and the
# product build's (no semihosting instruction anywhere).
add_library(fw_startup OBJECT src/startup.cpp)
target_link_libraries(fw_startup PUBLIC fw_core)
target_compile_definitions(fw_startup PRIVATE KNEECTL_FW_SEMIHOSTING)
add_library(fw_startup_product OBJECT src/startup.cpp)
target_link_libraries(fw_startup_product PUBLIC fw_core)

function(kneectl_fw_executable name)
  cmake_parse_arguments(PARSE_ARGV 1 fw "PRODUCT" "" "")
  if(fw_PRODUCT)
    add_executable(${name} ${fw_UNPARSED_ARGUMENTS} $<TARGET_OBJECTS:fw_startup_product>)
  else()
    add_executable(${name} ${fw_UNPARSED_ARGUMENTS} $<TARGET_OBJECTS:fw_startup>)
    target_compile_definitions(${name} PRIVATE KNEECTL_FW_SEMIHOSTING)
  endif()
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${KNEECTL_FW_LINKER_SCRIPT})
  target_link_libraries(${name} PRIVATE fw_core fw_kneectl_c fw_params_blob)
  target_link_options(${name} PRIVATE -T${KNEECTL_FW_LINKER_SCRIPT}
                      -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map -Wl,--print-memory-usage)
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${name}> VERBATIM)
endfunction()

# The whole paper closed loop (plant + controller), float.
kneectl_fw_executable(fw src/paper_main.cpp src/hal_none.cpp)
# The controller alone behind the C API, for the flash/RAM figures.
kneectl_fw_executable(fw_ctrl_only src/ctrl_only_main.cpp src/hal_none.cpp)

# The firmware as firmware (issue 14, docs/firmware.md): SysTick tick, HAL,
# watchdog, parameter block. fw_rt: test build, parameters from the flash
# sector. fw_rt_default: the same with kneectl_default_params() (no blob
# needed). fw_rt_cost: plus the supervisor measured on its own.
# fw_rt_hang / fw_rt_stall / fw_rt_fault: a tick that hangs, overruns or
# faults on purpose.
# fw_rt_product: no semihosting, ticks forever.
set(KNEECTL_FW_RT_SOURCES src/rt_main.cpp src/rt_tick.cpp src/hal_mps2_sim.cpp)
kneectl_fw_executable(fw_rt ${KNEECTL_FW_RT_SOURCES})
kneectl_fw_executable(fw_rt_default ${KNEECTL_FW_RT_SOURCES})
target_compile_definitions(fw_rt_default PRIVATE KNEECTL_FW_DEFAULT_PARAMS)
kneectl_fw_executable(fw_rt_cost ${KNEECTL_FW_RT_SOURCES} src/supervisor_probe.cpp)
target_compile_definitions(fw_rt_cost PRIVATE KNEECTL_FW_DEFAULT_PARAMS KNEECTL_FW_MEASURE_SUPERVISOR)
if(KNEECTL_FW_ESTIMATOR)
  # fw_rt_cost with μ̂ from the fatigue estimator: its cost on the target
  # (docs/model.md section 11; run it as tests/firmware's firmware_rt_cost_qemu runs fw_rt_cost).
  kneectl_fw_executable(fw_rt_cost_estimator ${KNEECTL_FW_RT_SOURCES} src/supervisor_probe.cpp)
  target_compile_definitions(fw_rt_cost_estimator PRIVATE KNEECTL_FW_DEFAULT_PARAMS KNEECTL_FW_MEASURE_SUPERVISOR
                                                          KNEECTL_FW_ESTIMATOR_TICK)
endif()
if(KNEECTL_FW_ESTIMATOR)
  # The estimator's parts timed one by one (docs/firmware.md section 11).
  kneectl_fw_executable(fw_estimator_parts src/estimator_parts_main.cpp src/hal_none.cpp)
endif()
kneectl_fw_executable(fw_rt_hang ${KNEECTL_FW_RT_SOURCES})
target_compile_definitions(fw_rt_hang PRIVATE KNEECTL_FW_DEFAULT_PARAMS KNEECTL_FW_HANG_AT_TICK=500)
kneectl_fw_executable(fw_rt_fault ${KNEECTL_FW_RT_SOURCES})
target_compile_definitions(fw_rt_fault PRIVATE KNEECTL_FW_DEFAULT_PARAMS KNEECTL_FW_FAULT_AT_TICK=500)
kneectl_fw_executable(fw_rt_stall ${KNEECTL_FW_RT_SOURCES})
target_compile_definitions(fw_rt_stall PRIVATE KNEECTL_FW_DEFAULT_PARAMS KNEECTL_FW_STALL_AT_TICK=500)
# fw_rt_bench: fw_rt with the bench's patient from a record after the block
# (kneectl_fw/bench_patient.hpp; issue 24's tired_patient reproduction), and
# the samples the host float run is compared with.
kneectl_fw_executable(fw_rt_bench ${KNEECTL_FW_RT_SOURCES})
target_compile_definitions(fw_rt_bench PRIVATE KNEECTL_FW_BENCH_PATIENT)
kneectl_fw_executable(fw_rt_product PRODUCT ${KNEECTL_FW_RT_SOURCES})
# The product image with a tick that hangs at tick 50: watchdog NMI, outputs
# off, reset on the second expiry, then it stays safe (the fault latch).
kneectl_fw_executable(fw_rt_product_hang PRODUCT ${KNEECTL_FW_RT_SOURCES})
target_compile_definitions(fw_rt_product_hang PRIVATE KNEECTL_FW_DEFAULT_PARAMS KNEECTL_FW_HANG_AT_TICK=50)

# Every public header compiles for the target on its own: one TU per header.
file(GLOB KNEECTL_PUBLIC_HEADERS CONFIGURE_DEPENDS
  ${KNEECTL_ROOT}/include/kneectl/*.hpp ${KNEECTL_ROOT}/include/kneectl/*.h)
set(header_tus)
foreach(header IN LISTS KNEECTL_PUBLIC_HEADERS)
  get_filename_component(header_name ${header} NAME)
  string(MAKE_C_IDENTIFIER ${header_name} tu_name)
  set(tu ${CMAKE_CURRENT_BINARY_DIR}/header_tus/${tu_name}.cpp)
  file(CONFIGURE OUTPUT ${tu} CONTENT "#include \"kneectl/${header_name}\"\n")
  list(APPEND header_tus ${tu})
  if(header_name MATCHES "\\.h$")  # C headers compile as C11 as well
    set(tu ${CMAKE_CURRENT_BINARY_DIR}/header_tus/${tu_name}.c)
    file(CONFIGURE OUTPUT ${tu} CONTENT "#include \"kneectl/${header_name}\"\n")
    list(APPEND header_tus ${tu})
  endif()
endforeach()
add_library(fw_header_check OBJECT ${header_tus})
target_link_libraries(fw_header_check PRIVATE fw_core)

# Exits with status 7: the exit path itself under test.
kneectl_fw_executable(fw_exit_status src/exit_status_main.cpp src/hal_none.cpp)
