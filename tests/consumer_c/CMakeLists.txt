# A downstream C-only project (no C++ enabled, no Eigen): find_package(kneectl
# COMPONENTS c) and the C API, static and shared. Built by
# tests/package_test.cmake, not by the main build.
cmake_minimum_required(VERSION 3.25)
project(kneectl_consumer_c LANGUAGES C)
find_package(kneectl 0.3 REQUIRED COMPONENTS c)
add_executable(consumer_c_static main.c)
target_link_libraries(consumer_c_static PRIVATE kneectl::c)
add_executable(consumer_c_shared main.c)
target_link_libraries(consumer_c_shared PRIVATE kneectl::c_shared)
set_target_properties(consumer_c_static consumer_c_shared PROPERTIES
  C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
