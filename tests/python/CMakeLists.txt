# The Python module (python/, docs/python.md) under Debian's /usr/bin/python3.
set(_kneectl_py_env
  PYTHONPATH=${KNEECTL_PYTHON_MODULE_DIR}
  KNEE_SIM=$<TARGET_FILE:knee_sim>
  KNEE_SWEEP=$<TARGET_FILE:knee_sweep>
  KNEECTL_SOURCE_DIR=${PROJECT_SOURCE_DIR}
  WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work)
if(TARGET knee_fit)  # kneectl.fit against knee_fit (issue 21)
  list(APPEND _kneectl_py_env KNEE_FIT=$<TARGET_FILE:knee_fit>)
endif()
add_test(NAME python_module COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_kneectl.py -v)
set_tests_properties(python_module PROPERTIES LABELS python ENVIRONMENT "${_kneectl_py_env}")
add_test(NAME python_compare_strategies_example
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/examples/python/compare_strategies.py
    --out ${CMAKE_CURRENT_BINARY_DIR}/compare_strategies.png)
set_tests_properties(python_compare_strategies_example PROPERTIES LABELS python
  ENVIRONMENT "${_kneectl_py_env}" PASS_REGULAR_EXPRESSION "wrote .*compare_strategies.png")
