# src/ by layer, each folder above the header-only core in include/kneectl/:
#   capi/    the C API and the parameter block (the only part firmware builds too)
#   config/  the YAML schema, the loader and the Scenario it builds
#   sim/     the run pipeline: integrators, metrics, CSV, fault injection,
#            sweeps, tuning and identification
#   device/  stimulator drivers (ScienceMode4) behind StimulatorDevice
# The C API (always built: a C++ compiler and Eigen are all it needs), then the
# libraries behind knee_sim that need third-party code (yaml-cpp, SUNDIALS) or
# do I/O, only with KNEECTL_BUILD_APPS; the header-only core in include/ must
# not depend on them.

# ---- kneectl_c: the C API (include/kneectl/kneectl.h), Scalar = float --------
# One source, three builds: the static library kneectl::c (libkneectl.a), the
# shared library kneectl::c_shared (libkneectl.so.<SOVERSION>), and the
# firmware's cross-compiled copy (firmware/CMakeLists.txt). A C program links
# either without Eigen: the core comes in at build time only (BUILD_INTERFACE),
# which also brings -ffp-contract=off.
# 0.x releases may break the ABI at each minor version (the package's version
# file says SameMinorVersion), so the SONAME carries major.minor.
set(KNEECTL_C_SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# capi/params_blob.cpp: the patient parameter block (include/kneectl/params_blob.h).
add_library(kneectl_c STATIC capi/kneectl_c.cpp capi/params_blob.cpp)
add_library(kneectl_c_shared SHARED capi/kneectl_c.cpp capi/params_blob.cpp)
# Only the kneectl_* functions are exported from the shared library; Eigen and
# libstdc++ template instances stay local (kneectl.h carries no visibility
# macros, so a version script rather than -fvisibility=hidden).
set(KNEECTL_C_VERSION_SCRIPT ${PROJECT_SOURCE_DIR}/cmake/kneectl_c.map)
target_link_options(kneectl_c_shared PRIVATE -Wl,--version-script=${KNEECTL_C_VERSION_SCRIPT})
set_target_properties(kneectl_c_shared PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${KNEECTL_C_SOVERSION}
  LINK_DEPENDS ${KNEECTL_C_VERSION_SCRIPT})
foreach(_kneectl_c IN ITEMS kneectl_c kneectl_c_shared)
  target_include_directories(${_kneectl_c} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${_kneectl_c} PRIVATE $<BUILD_INTERFACE:kneectl_core> $<BUILD_INTERFACE:kneectl_warnings>)
  set_target_properties(${_kneectl_c} PROPERTIES OUTPUT_NAME kneectl)
endforeach()
# The C++ inside libkneectl.a needs the C++ runtime when a C compiler links it:
# what the C++ compiler links implicitly and the C compiler does not (stdc++
# and m with g++ and clang on Debian; those two when C is not enabled). A C++
# link adds them itself. The same list is kneectl.pc's Libs.private
# (cmake/install.cmake).
set(KNEECTL_C_RUNTIME_LIBS "")
if(CMAKE_C_COMPILER_LOADED)
  set(KNEECTL_C_RUNTIME_LIBS ${CMAKE_CXX_IMPLICIT_LINK_LIBRARIES})
  list(REMOVE_ITEM KNEECTL_C_RUNTIME_LIBS ${CMAKE_C_IMPLICIT_LINK_LIBRARIES})
  list(REMOVE_DUPLICATES KNEECTL_C_RUNTIME_LIBS)
endif()
if(NOT KNEECTL_C_RUNTIME_LIBS)
  set(KNEECTL_C_RUNTIME_LIBS stdc++ m)
endif()
set(KNEECTL_C_RUNTIME_LIBS ${KNEECTL_C_RUNTIME_LIBS} PARENT_SCOPE)
target_link_libraries(kneectl_c INTERFACE "$<$<NOT:$<LINK_LANGUAGE:CXX>>:${KNEECTL_C_RUNTIME_LIBS}>")
set_target_properties(kneectl_c PROPERTIES EXPORT_NAME c)
set_target_properties(kneectl_c_shared PROPERTIES EXPORT_NAME c_shared)
add_library(kneectl::c ALIAS kneectl_c)
add_library(kneectl::c_shared ALIAS kneectl_c_shared)

if(NOT KNEECTL_BUILD_APPS)
  return()
endif()

# ---- kneectl_cvode: SUNDIALS CVODE reference integrator (spec §6) -------------
# Debian's libsundials-dev ships a CMake package config (SUNDIALS::<lib>
# aliases of the shared libraries); fall back to plain find_library where it
# does not (hand-built SUNDIALS without the config files).
find_package(SUNDIALS CONFIG QUIET)
if(SUNDIALS_FOUND AND TARGET SUNDIALS::cvode AND TARGET SUNDIALS::nvecserial
   AND TARGET SUNDIALS::sunmatrixdense AND TARGET SUNDIALS::sunlinsoldense)
  set(KNEECTL_SUNDIALS_LIBRARIES
    SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
  message(STATUS "kneectl_cvode: SUNDIALS ${SUNDIALS_VERSION} (CMake config)")
else()
  find_path(KNEECTL_SUNDIALS_INCLUDE_DIR cvode/cvode.h REQUIRED)
  set(KNEECTL_SUNDIALS_LIBRARIES "")
  foreach(_kneectl_sundials_lib IN ITEMS sundials_cvode sundials_nvecserial sundials_sunmatrixdense
                                         sundials_sunlinsoldense sundials_core)
    find_library(KNEECTL_${_kneectl_sundials_lib}_LIBRARY ${_kneectl_sundials_lib})
    if(KNEECTL_${_kneectl_sundials_lib}_LIBRARY)
      list(APPEND KNEECTL_SUNDIALS_LIBRARIES ${KNEECTL_${_kneectl_sundials_lib}_LIBRARY})
    elseif(NOT _kneectl_sundials_lib STREQUAL "sundials_core")  # sundials_core exists from 7.0 on
      message(FATAL_ERROR "kneectl_cvode: lib${_kneectl_sundials_lib} not found (install libsundials-dev)")
    endif()
  endforeach()
  message(STATUS "kneectl_cvode: SUNDIALS via find_library: ${KNEECTL_SUNDIALS_LIBRARIES}")
endif()

add_library(kneectl_cvode STATIC sim/cvode_stepper.cpp sim/cvode_stepper.hpp sim/sundials_compat.hpp)
add_library(kneectl::cvode ALIAS kneectl_cvode)
target_include_directories(kneectl_cvode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
if(KNEECTL_SUNDIALS_INCLUDE_DIR)
  target_include_directories(kneectl_cvode SYSTEM PRIVATE ${KNEECTL_SUNDIALS_INCLUDE_DIR})
endif()
target_link_libraries(kneectl_cvode
  PUBLIC kneectl::core
  PRIVATE ${KNEECTL_SUNDIALS_LIBRARIES} kneectl_warnings)

find_package(yaml-cpp 0.7 REQUIRED)

# kneectl_sim: config loading, CSV writing and run metrics shared by knee_sim,
# the benchmarks and the regression tests.
add_library(kneectl_sim STATIC
  config/scenario_config.cpp
  config/config_loader.cpp
  config/config_schema.cpp
  config/config_reference.cpp
  config/config_yaml_walk.cpp
  sim/csv_writer.cpp
  sim/fault_injection.cpp
  sim/run_metrics.cpp
  capi/params_export.cpp)
add_library(kneectl::sim ALIAS kneectl_sim)
target_include_directories(kneectl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kneectl_sim PUBLIC kneectl::core PRIVATE yaml-cpp kneectl_warnings)
# The run pipeline (sim/run_scenario.cpp) picks RK4 or CVODE, so the sim library
# carries the CVODE stepper; config/text_format.cpp: number text and file reading.
target_sources(kneectl_sim PRIVATE sim/run_scenario.cpp config/text_format.cpp)
# The batched simulator (issue 23, docs/performance.md): xsimd kernels for the
# x86-64 baseline (SSE2) and, on x86-64, AVX2 picked at run time. The AVX2 file
# alone gets -mavx2 (no FMA: the lanes round as the baseline's).
find_package(xsimd 8 REQUIRED)
target_sources(kneectl_sim PRIVATE sim/batch_runner.cpp sim/batch_dispatch.cpp sim/batch_kernel_sse2.cpp)
# Its headers only: Debian's xsimd target also names xtl, which nothing here uses.
target_include_directories(kneectl_sim SYSTEM PRIVATE $<TARGET_PROPERTY:xsimd,INTERFACE_INCLUDE_DIRECTORIES>)
# Optimised builds only: unoptimised, the compiler emits xsimd's scalar
# helpers out of line, and AVX2 copies of those could stand in for the
# baseline's (tests/cli/batch_avx2_symbols.cmake checks the object).
string(TOUPPER "${CMAKE_BUILD_TYPE}" _kneectl_build_type)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND _kneectl_build_type MATCHES "^(RELEASE|RELWITHDEBINFO|MINSIZEREL)$")
  set_property(GLOBAL PROPERTY KNEECTL_AVX2_KERNEL ON)
  target_sources(kneectl_sim PRIVATE sim/batch_kernel_avx2.cpp)
  set_source_files_properties(sim/batch_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
  target_compile_definitions(kneectl_sim PRIVATE KNEECTL_HAVE_AVX2_KERNEL=1)
endif()
target_link_libraries(kneectl_sim PUBLIC kneectl_cvode)
target_compile_definitions(kneectl_sim PRIVATE KNEECTL_HAVE_CVODE=1)

# kneectl_sweep: sweep files, seeded draws and the in-process runner behind
# knee_sweep and the Python module (docs/sweep.md).
find_package(Threads REQUIRED)
add_library(kneectl_sweep STATIC sim/sweep.cpp sim/sweep_file.cpp sim/sweep.hpp)
add_library(kneectl::sweep ALIAS kneectl_sweep)
target_link_libraries(kneectl_sweep PUBLIC kneectl::sim Threads::Threads PRIVATE yaml-cpp kneectl_warnings)
if(TARGET kneectl_cvode)
  target_link_libraries(kneectl_sweep PRIVATE kneectl_cvode)
  target_compile_definitions(kneectl_sweep PRIVATE KNEECTL_HAVE_CVODE=1)
endif()

# capi/params_export.cpp (knee_sim --export-params) validates through the C API.
target_link_libraries(kneectl_sim PUBLIC kneectl::c)

# ---- kneectl_device: the ScienceMode4 stimulator driver (issue 22) -----------
# Host side, POSIX (termios): knee_rt's --stimulator sciencemode4:DEVICE, the
# fake P24's tests and the reply-parser fuzzer (docs/stimulator.md).
add_library(kneectl_device STATIC
  device/sciencemode4.cpp
  device/serial_port.cpp
  device/sciencemode4_driver.cpp)
add_library(kneectl::device ALIAS kneectl_device)
target_include_directories(kneectl_device PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kneectl_device PUBLIC kneectl::core PRIVATE kneectl_warnings)
