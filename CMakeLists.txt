cmake_minimum_required(VERSION 3.25)
project(kneectl VERSION 0.3.0
  DESCRIPTION "Real-time hybrid FES + motor knee controller with a PDT scheduler"
  LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Tests, apps and benchmarks only when kneectl is the top-level project, so
# add_subdirectory() users get the library alone (CLI11's habit).
# The header-only core and the C API (kneectl::c) need only Eigen; with
# KNEECTL_BUILD_APPS=OFF and KNEECTL_BUILD_TESTS=OFF nothing else is looked for.
option(KNEECTL_BUILD_TESTS "Build the unit and regression tests (GTest; most need the apps)" ${PROJECT_IS_TOP_LEVEL})
option(KNEECTL_BUILD_APPS "Build knee_sim and its libraries (yaml-cpp, SUNDIALS, CLI11)" ${PROJECT_IS_TOP_LEVEL})
option(KNEECTL_BUILD_BENCH "Build the Google Benchmark programs" OFF)
# C only for the tests' C programs: the libraries need just a C++ compiler.
if(KNEECTL_BUILD_TESTS)
  enable_language(C)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# ---- header-only core -------------------------------------------------------
add_library(kneectl_core INTERFACE)
add_library(kneectl::core ALIAS kneectl_core)
set_target_properties(kneectl_core PROPERTIES EXPORT_NAME core)
target_include_directories(kneectl_core INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(kneectl_core INTERFACE Eigen3::Eigen)
target_compile_features(kneectl_core INTERFACE cxx_std_20)
# A usage requirement, so it reaches every translation unit that includes the
# headers (ours, a consumer's, the C API): g++ contracts a*b+c into FMA in C++
# whatever -std says and clang 14 does within expressions (-ffp-contract=on),
# and which products fuse depends on inlining and -march. Off, results (answer
# files, switch ticks) are the same on machines and flags with and without
# FMA, and the same with g++ and clang. The firmware (a separate cross build)
# passes the same flag explicitly (firmware/CMakeLists.txt).
target_compile_options(kneectl_core INTERFACE
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang,AppleClang,IntelLLVM>:-ffp-contract=off>)

# Warnings for the project's own code (not exported to consumers). Never
# -Werror here: warnings become errors only through CMAKE_COMPILE_WARNING_AS_ERROR,
# which the presets (CI, developers) set; a plain `cmake -B build` does not, so
# a newer compiler's new warning cannot break a user's build.
add_library(kneectl_warnings INTERFACE)
target_compile_options(kneectl_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wshadow)

# ---- the C API (kneectl::c, kneectl::c_shared) and the apps -------------------
add_subdirectory(src)
if(KNEECTL_BUILD_APPS)
  add_subdirectory(apps)
endif()
# The Python module (python/, docs/python.md); the asan preset turns it off.
option(KNEECTL_PYTHON "Build the Python module kneectl (pybind11-dev, python3-dev)" ${KNEECTL_BUILD_APPS})
if(KNEECTL_BUILD_APPS AND KNEECTL_PYTHON)
  add_subdirectory(python)
endif()

include(cmake/install.cmake)

# ---- tests and benchmarks -----------------------------------------------------
if(KNEECTL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KNEECTL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
option(KNEECTL_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang; scripts/fuzz.sh)" OFF)
if(KNEECTL_BUILD_APPS AND (KNEECTL_BUILD_TESTS OR KNEECTL_BUILD_FUZZERS))
  add_subdirectory(fuzz)  # corpus replay ctests (label fuzz); the fuzzers with the option
endif()
