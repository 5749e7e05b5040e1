find_package(GTest REQUIRED)
include(GoogleTest)

# One gtest executable per area; gtest_discover_tests makes each TEST a ctest test.
function(kneectl_add_gtest name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE kneectl::core kneectl_warnings GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(core)
