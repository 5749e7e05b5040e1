# The ScienceMode4 driver (issue 22): the codec, the driver against the fake
# P24 over a pty in process, and knee_rt end to end against the fake
# (docs/stimulator.md). Each test runs a few seconds at most.
kneectl_add_gtest(device_tests sciencemode4_test.cpp driver_test.cpp fake_p24.cpp)
target_link_libraries(device_tests PRIVATE kneectl::device Threads::Threads)

if(TARGET knee_rt AND TARGET knee_sim)
  kneectl_add_gtest(knee_rt_device_tests knee_rt_device_test.cpp fake_p24.cpp ../cli/process.cpp)
  target_link_libraries(knee_rt_device_tests PRIVATE kneectl::device Threads::Threads)
  add_dependencies(knee_rt_device_tests knee_rt knee_sim)
  target_compile_definitions(knee_rt_device_tests PRIVATE
    KNEE_RT_PATH="$<TARGET_FILE:knee_rt>" KNEE_SIM_PATH="$<TARGET_FILE:knee_sim>"
    KNEECTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DEVICE_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
  target_include_directories(knee_rt_device_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/cli)
endif()
