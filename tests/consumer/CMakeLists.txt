# A downstream project: finds an installed kneectl with find_package and
# runs a few controller ticks. Built by tests/package_test.cmake, not by the
# main build.
cmake_minimum_required(VERSION 3.25)
project(kneectl_consumer LANGUAGES CXX)
find_package(kneectl 0.3 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE kneectl::core)
