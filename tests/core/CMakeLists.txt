kneectl_add_gtest(core_tests
  plant_test.cpp
)
