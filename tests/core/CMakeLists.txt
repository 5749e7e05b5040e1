kneectl_add_gtest(core_tests
  closed_loop_test.cpp
  observer_test.cpp
  pid_test.cpp
  plant_test.cpp
  rk4_test.cpp
  scheduler_test.cpp
)
