# CVODE reference integrator (issue 4): the stepper itself, the analytic
# Jacobian it relies on, and the cross-check against the fixed-step loop.
kneectl_add_gtest(cvode_tests
  jacobian_test.cpp
  cvode_stepper_test.cpp
  cross_check_test.cpp
)
target_link_libraries(cvode_tests PRIVATE kneectl_cvode)
